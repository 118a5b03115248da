"""Passive joint torques of eq. 12 (with reading knee_flex_limit)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.config.packing import pack_group
from taga_mj.model.body.passive import joint_angles, joint_ranges, passive_torques

J = {n: i for i, n in enumerate(B.JOINTS)}


def _torques(theta: np.ndarray, dtheta: np.ndarray, p) -> np.ndarray:
    """Eq. 12 through the kernel, into a fresh (7,) array."""
    T = np.full(7, np.nan)
    passive_torques(theta, dtheta, pack_group(p), T)
    return T


def _theta_for(d_target: dict[str, float]) -> np.ndarray:
    """Angles with given relative joint angles d_j = theta_a - theta_b (others neutral)."""
    th = np.full(8, np.pi / 2)
    th[B.FOOT_R] = th[B.FOOT_L] = np.pi / 2 - 0.5760
    d = {"trunk": 0.0, "hip_r": 0.0, "hip_l": 0.0, "knee_r": -0.2, "knee_l": -0.2,
         "ankle_r": 0.5760, "ankle_l": 0.5760}
    d.update(d_target)
    th[B.HAT] = th[B.PELVIS] + d["trunk"]
    for side, thigh, shank, foot in (("r", B.THIGH_R, B.SHANK_R, B.FOOT_R),
                                     ("l", B.THIGH_L, B.SHANK_L, B.FOOT_L)):
        th[thigh] = th[B.PELVIS] - d[f"hip_{side}"]
        th[shank] = th[thigh] - d[f"knee_{side}"]
        th[foot] = th[shank] - d[f"ankle_{side}"]
    assert np.allclose(joint_angles(th), [d[n] for n in B.JOINTS])
    return th


def test_inside_the_ranges_only_viscosity_acts(cfg):
    p = cfg.passive
    th = _theta_for({})
    rng = np.random.default_rng(0)
    dth = rng.normal(0, 1, 8)
    w = joint_angles(dth)
    T = _torques(th, dth, p)
    expect = np.array([p.b1, p.b2, p.b2, -p.b2, -p.b2, p.b2, p.b2]) * w
    assert np.allclose(T, expect)


@pytest.mark.parametrize("joint, beyond, sign", [
    ("trunk", 7 * math.pi / 18 + 0.1, +1),    # flexed past 70 deg -> extensor torque
    ("trunk", -math.pi / 9 - 0.1, -1),        # extended past 20 deg -> flexor torque
    ("hip_r", math.pi / 2 + 0.1, +1),
    ("hip_l", -math.pi / 9 - 0.1, -1),
    ("knee_r", 0.1, -1),                      # hyperextension -> flexor torque
    ("knee_l", -5 * math.pi / 6 - 0.1, +1),   # flexion limit -> extensor (reading knee_flex_limit)
    ("knee_r", -5 * math.pi / 6 - 0.1, +1),   # reading knee_flex_limit applies to T_p4 too
    ("ankle_r", 0.5760 + 2 * math.pi / 9 + 0.1, +1),   # dorsiflexion limit -> plantarflexor
    ("ankle_l", 0.5760 - 5 * math.pi / 18 - 0.1, -1),  # plantarflexion limit -> dorsiflexor
])
def test_limits_push_back_into_the_range(cfg, joint, beyond, sign):
    p = cfg.passive
    th = _theta_for({joint: beyond})
    T = _torques(th, np.zeros(8), p)
    k = p.k2 if joint.startswith("hip") else p.k1
    assert T[J[joint]] == pytest.approx(sign * k * 0.1)
    others = [i for i in range(7) if i != J[joint]]
    assert np.allclose(T[others], 0.0)
    lo, hi = joint_ranges(p)[J[joint]]
    assert not (lo <= beyond <= hi)


def test_limit_damping(cfg):
    p = cfg.passive
    th = _theta_for({"knee_r": 0.05})          # hyperextended by 0.05 rad
    dth = np.zeros(8); dth[B.THIGH_R] = 1.0    # w = theta3' - theta5' = 1
    T = _torques(th, dth, p)
    assert T[J["knee_r"]] == pytest.approx(-p.b2 - p.b4 * 0.05 - p.k1 * 0.05)


def test_the_breakpoint_table_is_eq12s_free_ranges():
    """passive.BREAKPOINTS: the limits of eq. 12 about each joint's reference (the ankles,
    the last joints, about a0), read back as joint_ranges' free ranges."""
    from taga_mj.config.params import paper_config
    from taga_mj.model.body import passive as P
    assert P._ANKLES == (P.N_JOINT - 2, P.N_JOINT - 1)
    p = paper_config().passive
    r = P.joint_ranges(p)
    np.testing.assert_array_equal(r[0], [-math.pi / 9, 7 * math.pi / 18])
    np.testing.assert_array_equal(r[3], [-5 * math.pi / 6, 0.0])
    np.testing.assert_array_equal(r[5], [p.ankle_neutral - 5 * math.pi / 18,
                                         p.ankle_neutral + 2 * math.pi / 9])
