"""Motor commands (taga_mj.model.neural.motor): eq. 29 (rhythmic), eq. 30 (impedance), eq. 9, and
the muscles' action on the joints (eq. 15, Fig. 4B)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.neural.motor import (MUSCLES, impedance_torques, joint_matrix, joint_torques,
                                        muscle_torques, rhythmic_torques)
from taga_mj.model.neural.rhythm import NEURONS
from taga_mj.config.packing import pack_group
from taga_mj.model.neural.sensory import ContactSignals

M = MUSCLES.index
N = NEURONS.index
J = B.JOINTS.index

#: Fig. 4B: the paper's numbering of the muscles.
PAPER_MUSCLE = {
    1: "rectus_abdominis", 2: "erector_spinae", 3: "iliopsoas_r", 5: "iliopsoas_l",
    4: "gluteus_maximus_r", 6: "gluteus_maximus_l", 7: "rectus_femoris_r",
    9: "rectus_femoris_l", 8: "hamstrings_r", 10: "hamstrings_l",
    11: "biceps_femoris_short_r", 13: "biceps_femoris_short_l", 12: "vastus_r", 14: "vastus_l",
    15: "tibialis_anterior_r", 17: "tibialis_anterior_l", 16: "soleus_r", 18: "soleus_l",
    19: "gastrocnemius_r", 20: "gastrocnemius_l",
}

# Anatomy (Fig. 4B): each muscle's joints and its action there (+1 extensor, -1 flexor),
# the second joint of a double-joint muscle in the ratio of eq. 15.
ANATOMY = {
    "rectus_abdominis": {"trunk": -1},
    "erector_spinae": {"trunk": +1},
    "iliopsoas": {"hip": -1},
    "gluteus_maximus": {"hip": +1},
    "rectus_femoris": {"hip": -1, "knee": ("eps1", +1)},
    "hamstrings": {"hip": +1, "knee": ("eps2", -1)},
    "biceps_femoris_short": {"knee": -1},
    "vastus": {"knee": +1},
    "tibialis_anterior": {"ankle": -1},
    "soleus": {"ankle": +1},
    "gastrocnemius": {"ankle": +1, "knee": ("eps3", -1)},
}


def test_muscle_names_in_paper_order():
    assert len(MUSCLES) == 20 == len(set(MUSCLES))
    assert all(MUSCLES[i - 1] == name for i, name in PAPER_MUSCLE.items())


def test_each_muscle_acts_on_its_joints_with_its_anatomical_sign(cfg):
    C = joint_matrix(cfg.muscle)
    assert C.shape == (7, 20)
    for muscle in MUSCLES:
        base, _, side = muscle.rpartition("_")
        if side not in ("r", "l"):
            base, side = muscle, ""
        expected = np.zeros(7)
        for joint, action in ANATOMY[base].items():
            coef = action if isinstance(action, int) else action[1] * getattr(cfg.muscle, action[0])
            expected[J(joint + (f"_{side}" if side else ""))] = coef
        T_m = np.zeros(20)
        T_m[M(muscle)] = 1.0
        T_a = np.full(7, np.nan)
        joint_torques(C, T_m, T_a)
        assert np.array_equal(T_a, expected), muscle
    # the ratios printed in J(a): eps1 = 1.0, eps2 = 0.5, eps3 = 1.0 (reading epsilons)
    assert C[J("knee_r"), M("hamstrings_r")] == -0.5
    # reading second_Ta5: the ankles are rows 6 and 7 and the left ankle exists
    assert C[J("ankle_l"), M("soleus_l")] == 1.0


def test_extensors_extend_the_joint(cfg):
    """Through eq. 10 (JOINT_TORQUE_MAP) a single extensor muscle turns the distal
    segment of its joint the anatomical way: trunk back (theta_1 down relative to the
    pelvis), thigh back, shank forward (knee straightens), toe down."""
    C = joint_matrix(cfg.muscle)
    inv_I = 1.0 / B.Geometry.from_params(cfg.body).inertia
    extension = {  # muscle: (segment, sign of its relative angular acceleration vs its parent)
        "erector_spinae": (B.HAT, B.PELVIS, -1),
        "gluteus_maximus_r": (B.THIGH_R, B.PELVIS, +1),
        "vastus_l": (B.SHANK_L, B.THIGH_L, -1),
        "soleus_r": (B.FOOT_R, B.SHANK_R, +1),
    }
    for muscle, (seg, parent, sign) in extension.items():
        T_m = np.zeros(20)
        T_m[M(muscle)] = 1.0
        T_a = np.full(7, np.nan)
        joint_torques(C, T_m, T_a)
        acc = inv_I * (B.JOINT_TORQUE_MAP @ T_a)  # torques alone, no constraints
        assert np.sign(acc[seg] - acc[parent]) == sign, muscle


def _contacts(ron: float, lon: float) -> ContactSignals:
    return ContactSignals(ron, 1 - ron, lon, 1 - lon, 0.0, 0.0)


@pytest.mark.parametrize("right_on", [1.0, 0.0])
def test_rhythmic_torques_eq29_hand_case(cfg, right_on):
    """Right limb, eq. 29 with reading right_contact: stance coefficients while the right foot is on
    the ground, whatever the left foot does (here the opposite)."""
    p = cfg.rhythmic
    rng = np.random.default_rng(29)
    fu = np.maximum(rng.normal(1.0, 1.0, 14), 0.05)
    fu_of = {n: fu[N(n)] for n in NEURONS}
    s_rst, s_lst = 0.3, 0.6
    T = np.full(20, np.nan)
    rhythmic_torques(fu, _contacts(right_on, 1 - right_on), s_rst, s_lst, pack_group(p), T)
    on = right_on == 1.0
    expected = {
        "rectus_abdominis": p.p1 * fu_of["trunk_flex"],
        "erector_spinae": p.p2 * fu_of["trunk_ext"],
        "iliopsoas_r": (p.p3 if on else p.p4) * fu_of["hip_flex_r"],
        "gluteus_maximus_r": (p.p5 if on else p.p6) * fu_of["hip_ext_r"],
        "rectus_femoris_r": (p.p7 if on else p.p8) * fu_of["hip_flex_r"],
        "hamstrings_r": (p.p9 if on else p.p10) * fu_of["hip_ext_r"],
        "biceps_femoris_short_r": s_lst * p.p11 * fu_of["knee_flex_r"],
        "vastus_r": (p.p12 if on else p.p13) * fu_of["knee_ext_r"],
        "tibialis_anterior_r": (p.p14 if on else p.p15) * fu_of["ankle_flex_r"],
        "soleus_r": (p.p16 if on else p.p17) * fu_of["ankle_ext_r"],
        "gastrocnemius_r": (p.p18 if on else 0.0) * fu_of["ankle_ext_r"],
        # the left limb in the opposite contact state
        "iliopsoas_l": (p.p4 if on else p.p3) * fu_of["hip_flex_l"],
        "biceps_femoris_short_l": s_rst * p.p11 * fu_of["knee_flex_l"],
        "gastrocnemius_l": (0.0 if on else p.p18) * fu_of["ankle_ext_l"],
    }
    for muscle, e in expected.items():
        assert T[M(muscle)] == pytest.approx(e), muscle


def test_impedance_torques_eq30_hand_case(cfg):
    p = cfg.impedance
    ip = pack_group(p)
    th = np.array([1.75, 1.60, 1.2, 1.9, 1.5, 2.1, 1.0, 0.9])
    dth = np.array([0.4, -0.3, 1.0, -1.0, 2.0, -0.5, -3.0, 1.5])
    c = _contacts(1.0, 0.25)
    s_rst, s_lst = 0.8, 0.2
    T = np.full(20, np.nan)
    impedance_torques(th, dth, c, s_rst, s_lst, ip, T)
    ref = 0.55 * math.pi
    expected = {
        # trunk: theta_1 > theta_2 and thetadot_1 > thetadot_2 -> the extensor resists
        "rectus_abdominis": 0.0,
        "erector_spinae": p.pi1 * (1.75 - 1.60) + p.pi2 * (0.4 + 0.3),
        # hips hold the pelvis at 0.55 pi through the feet on the ground
        "iliopsoas_r": p.pi3 * (ref - 1.60) + p.pi4 * 0.3,
        "gluteus_maximus_r": 0.0,
        "iliopsoas_l": 0.25 * (p.pi3 * (ref - 1.60) + p.pi4 * 0.3),
        "gluteus_maximus_l": 0.0,
        # knees: extensors against flexion (theta_5 > theta_3) in that limb's half cycle
        "vastus_r": s_rst * (p.pi5 * (1.5 - 1.2) + p.pi6 * (2.0 - 1.0)),
        "vastus_l": s_lst * (p.pi5 * (2.1 - 1.9) + p.pi6 * 0.5),
        # ankles: viscosity only
        "tibialis_anterior_r": 0.0,
        "soleus_r": s_rst * p.pi7 * (2.0 + 3.0),
        "tibialis_anterior_l": s_lst * p.pi7 * (1.5 + 0.5),
        "soleus_l": 0.0,
    }
    for muscle, e in expected.items():
        assert T[M(muscle)] == pytest.approx(e), muscle
    for muscle in ("rectus_femoris_r", "hamstrings_l", "biceps_femoris_short_r",
                   "biceps_femoris_short_l", "gastrocnemius_r", "gastrocnemius_l"):
        assert T[M(muscle)] == 0.0
    # the other sign of every deviation switches the antagonists
    T = np.full(20, np.nan)
    impedance_torques(np.array([1.5, 1.8, 1.2, 1.1, 1.0, 1.0, 1.0, 0.9]), np.array([-0.4, 0.3, 0.0, 0.0, -2.0, 0.0, 1.0, 0.0]), c, 1.0, 0.0, ip, T)
    assert T[M("rectus_abdominis")] == pytest.approx(p.pi1 * 0.3 + p.pi2 * 0.7)
    assert T[M("erector_spinae")] == 0.0
    assert T[M("gluteus_maximus_r")] == pytest.approx(p.pi3 * (1.8 - ref) + p.pi4 * 0.3)
    assert T[M("vastus_r")] == 0.0
    assert T[M("tibialis_anterior_r")] == pytest.approx(p.pi7 * 3.0)


def test_muscle_torques_eq9():
    T_m = np.full(2, np.nan)
    muscle_torques(np.array([1.0, 2.0]), np.array([0.5, -0.25]), T_m)
    assert T_m.tolist() == [1.5, 1.75]
