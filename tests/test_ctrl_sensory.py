"""Sensory processing (taga_mj.model.neural.sensory): COG, COP, the global angle (eq. 5, 20-23),
contact signals and global states (eq. 24-26, Fig. 3), sensory inputs (eq. 28)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.frame import BodyFrame
from taga_mj.model.functions import f, f1, ramp, ramp1
from taga_mj.model.body.ground import ContactLatch, ground_forces, update_latches
from taga_mj.model.neural.rhythm import NEURONS
from taga_mj.config.packing import pack_group
from taga_mj.model.neural.sensory import (GLOBAL_STATES, PHI_FLIGHT, ContactSignals, Sensory,
                                          contact_signals, global_angle_of, global_states,
                                          sensory_inputs, stance_halves)

HALF_PI = math.pi / 2
C = {n: k for k, n in enumerate(B.CONTACTS)}
N = NEURONS.index
G = GLOBAL_STATES.index
FLAT_FOOT = 0.9849  # the sole is flat at this foot angle (reading foot_neutral)


def make_frame(q, qd=None, F_g=None, pos=None, x_rest=None, engaged=None) -> BodyFrame:
    qd = np.zeros(24) if qd is None else qd
    pos = np.zeros((4, 2)) if pos is None else pos
    F_g = np.zeros((4, 2)) if F_g is None else F_g
    latch = ContactLatch(np.ones(4, bool) if engaged is None else engaged,
                         pos[:, 0].copy() if x_rest is None else x_rest)
    return BodyFrame(q, qd, pos, np.zeros((4, 2)), F_g, latch, np.zeros(7))


def test_scalar_f_and_ramp_equal_the_array_versions():
    x = np.concatenate([np.linspace(-0.03, 0.03, 601), [-1.0, 0.0, 0.01, 5.0, 1e-300]])
    assert [f1(v) for v in x.tolist()] == f(x).tolist()
    assert np.allclose([ramp1(v) for v in x.tolist()], ramp(x), rtol=1e-15, atol=0)


# -- eq. 20-23 ---------------------------------------------------------------------------

def test_cog_eq20_21(cfg):
    q = np.zeros(24)
    qd = np.zeros(24)
    q[B.X] = np.arange(1, 9)            # x_i = i
    q[B.Y] = 10.0 + np.arange(1, 9)
    qd[B.X] = 1.0
    qd[B.Y] = np.arange(1, 9) * 0.1
    ga = Sensory(cfg).global_angle(make_frame(q, qd))
    # masses 38, 10, 7, 7, 3, 3, 1, 1 (total 70): sum m_i i = 155
    assert ga.x_cg == pytest.approx(155 / 70)
    assert ga.y_cg == pytest.approx(10 + 155 / 70)
    assert ga.xd_cg == pytest.approx(1.0)
    assert ga.yd_cg == pytest.approx(15.5 / 70)


def test_cop_eq22_current_and_latched(cfg):
    pos = np.zeros((4, 2))
    pos[C["heel_r"], 0], pos[C["toe_r"], 0] = 0.1, 0.3
    pos[C["heel_l"], 0], pos[C["toe_l"], 0] = -0.5, -0.3     # unloaded
    x_rest = np.array([0.09, -0.5, 0.31, -0.3])
    F = np.zeros((4, 2))
    F[C["heel_r"], 1], F[C["toe_r"], 1] = 100.0, 300.0
    F[:, 0] = 55.0                                           # horizontal forces do not count
    fr = make_frame(np.zeros(24), F_g=F, pos=pos, x_rest=x_rest)
    cur = Sensory(cfg).global_angle(fr)
    assert (cur.x_cp, cur.y_cp) == (pytest.approx(0.25), 0.0)
    lat_cfg = dataclasses.replace(cfg, sensory=dataclasses.replace(cfg.sensory, cop_x="latched"))
    lat = Sensory(lat_cfg).global_angle(fr)
    assert lat.x_cp == pytest.approx((0.09 * 100 + 0.31 * 300) / 400)
    # y_cp = y_g(x_cp) on a slope
    slope_cfg = dataclasses.replace(cfg, ground=dataclasses.replace(cfg.ground, terrain="slope",
                                                                    slope=0.1, x0=0.0))
    sl = Sensory(slope_cfg).global_angle(fr)
    assert sl.y_cp == pytest.approx(math.tan(0.1) * 0.25)


def test_global_angle_eq5_hand_case():
    # COG 0.1 m behind the COP and 1 m above it: phi < pi/2 (reading angles)
    phi, _ = global_angle_of(0.0, 1.0, 0.0, 0.0, 0.1, 0.0)
    assert phi == pytest.approx(math.acos(0.1 / math.sqrt(1.01)))
    assert phi == pytest.approx(HALF_PI - math.atan(0.1))
    phi, _ = global_angle_of(0.3, 1.0, 0.0, 0.0, 0.1, 0.0)       # COG ahead
    assert phi == pytest.approx(HALF_PI + math.atan(0.2))
    assert global_angle_of(0.1, 0.9, 0.0, 0.0, 0.1, 0.0)[0] == pytest.approx(HALF_PI)


def test_phidot_eq23_is_the_derivative_of_eq5_with_the_cop_fixed():
    rng = np.random.default_rng(23)
    h = 1e-7
    for _ in range(20):
        x_cg, y_cg = rng.uniform(-0.3, 0.3), rng.uniform(0.7, 1.1)
        xd, yd = rng.normal(0, 1), rng.normal(0, 0.3)
        x_cp, y_cp = rng.uniform(-0.2, 0.2), rng.uniform(-0.05, 0.05)
        phi0, phidot = global_angle_of(x_cg, y_cg, xd, yd, x_cp, y_cp)
        phi1, _ = global_angle_of(x_cg + xd * h, y_cg + yd * h, xd, yd, x_cp, y_cp)
        assert phidot == pytest.approx((phi1 - phi0) / h, rel=1e-5, abs=1e-6)
    # moving forward over the COP raises phi
    assert global_angle_of(0.0, 1.0, 1.0, 0.0, 0.0, 0.0)[1] == pytest.approx(1.0)


def test_flight_holds_phi_and_zeroes_the_global_states(cfg):
    q, qd = B.initial_state(cfg)
    qd = qd + 0.3
    fr = make_frame(q, qd)                          # no ground force at all
    s = Sensory(cfg)(fr)
    assert math.isnan(s.angle.x_cp)
    assert (s.angle.phi, s.angle.phidot) == (PHI_FLIGHT, 0.0)
    assert s.s_g == (0.0,) * 6 and (s.s_rst, s.s_lst) == (0.0, 0.0)
    assert s.contact.s_roff == s.contact.s_loff == 1.0
    # no phi term survives: S equals eq. 28 with every state off
    p, th = cfg.sensory, q[B.TH]
    assert np.all(np.isfinite(s.S))
    assert s.S[N("hip_flex_r")] == pytest.approx(p.q3 * (th[B.THIGH_R] - HALF_PI))
    assert s.S[N("knee_flex_l")] == pytest.approx(p.q4 * (th[B.SHANK_L] - HALF_PI))
    assert s.S[N("ankle_flex_r")] == pytest.approx(p.q6 * (th[B.FOOT_R] - p.theta_f0))
    # and the held value is immaterial: any phi gives the same inputs in flight
    for phi in (0.3, 2.9):
        S = np.full(14, np.nan)
        sensory_inputs(th, qd[B.TH], phi, 5.0, s.contact, s.s_g, 0.0, 0.0, pack_group(p), S)
        assert S.tolist() == s.S


# -- eq. 24-26 ---------------------------------------------------------------------------

def test_contact_signals_eq24_hand_case():
    F = np.zeros((4, 2))
    F[C["heel_r"], 1], F[C["toe_r"], 1] = 0.002, 0.003      # 1(0.005) = 0.5
    F[C["toe_l"], 1] = 0.02                                 # full strength
    pos = np.zeros((4, 2))
    pos[C["heel_r"], 0], pos[C["heel_l"], 0] = 0.504, 0.5   # 1(0.004) = 0.4
    pos[C["toe_l"], 0] = 0.9                                # the toes do not count
    c = contact_signals(F, pos)
    assert c == pytest.approx(ContactSignals(0.5, 0.5, 1.0, 0.0, 0.4, 0.0))
    pos[C["heel_l"], 0] = 0.6
    c = contact_signals(F, pos)
    assert (c.s_r, c.s_l) == (0.0, 1.0)


def test_global_states_eq25_26_hand_cases():
    c = ContactSignals(s_ron=1.0, s_roff=0.0, s_lon=0.5, s_loff=0.5, s_r=0.3, s_l=0.0)
    s_g = global_states(c, HALF_PI - 0.004)                 # 1(pi/2 - phi) = 0.4
    assert s_g == pytest.approx((0.15, 0.2, 0.0, 0.0, 0.0, 0.0))
    assert stance_halves(s_g) == pytest.approx((0.35, 0.0))
    c = ContactSignals(s_ron=0.6, s_roff=0.4, s_lon=1.0, s_loff=0.0, s_r=0.0, s_l=0.7)
    s_g = global_states(c, HALF_PI + 0.005)                 # 1(phi - pi/2) = 0.5
    assert s_g == pytest.approx((0.0, 0.0, 0.0, 0.42, 0.0, 0.2))
    assert stance_halves(s_g) == pytest.approx((0.0, 0.62))


# -- Fig. 3: the global states of hand-made postures ---------------------------------------

def _posture(cfg, geom, theta, sink=0.005) -> BodyFrame:
    """The body at rest in posture ``theta`` (8 inertial angles), lowered until its
    lowest heel or toe is ``sink`` below the ground; ground forces from eq. 11."""
    theta = np.asarray(theta, dtype=float)
    q, qd = B.assemble(0.0, 1.0, theta, geom=geom)
    pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
    q, qd = B.assemble(0.0, 1.0 - pos[:, 1].min() - sink, theta, geom=geom)
    pos, vel, _ = B.contact_kinematics(q, qd, cfg.body)
    g = pack_group(cfg.ground)
    latch = ContactLatch()
    update_latches(pos, latch.engaged, latch.x_rest, g)
    F = np.full((4, 2), np.nan)
    ground_forces(pos, vel, latch.engaged, latch.x_rest, g, pack_group(cfg.extensions), F)
    return BodyFrame(q, qd, pos, vel, F, latch, np.zeros(7))


def _legs(front: tuple[float, float, float], back: tuple[float, float, float],
          right_in_front: bool) -> list[float]:
    """Angles (hat, pelvis, thighs, shanks, feet) with one leg's (thigh, shank, foot)
    ``front`` and the other's ``back``."""
    r, l = (front, back) if right_in_front else (back, front)
    return [HALF_PI + 0.05, HALF_PI + 0.05, r[0], l[0], r[1], l[1], r[2], l[2]]


_STRIDE = ((HALF_PI - 0.35, HALF_PI - 0.35, FLAT_FOOT), (HALF_PI + 0.35, HALF_PI + 0.35, FLAT_FOOT))
_STANCE_FRONT = (HALF_PI - 0.2, HALF_PI - 0.2, FLAT_FOOT)        # planted ahead of the COG
_SWING_BEHIND = (HALF_PI - 0.1, HALF_PI + 0.9, FLAT_FOOT + 0.6)  # knee bent, foot up behind
_STANCE_BACK = (HALF_PI + 0.25, HALF_PI + 0.25, FLAT_FOOT)       # planted behind the COG
_SWING_AHEAD = (HALF_PI - 0.5, HALF_PI + 0.2, FLAT_FOOT)         # thigh raised forward

FIG3 = {  # global state of Fig. 3: a posture in that state (8 inertial angles)
    "s_g1": _legs(*_STRIDE, right_in_front=True),        # right heel strike, double support
    "s_g2": _legs(_STANCE_FRONT, _SWING_BEHIND, True),   # right single support, COG behind COP
    "s_g3": _legs(_SWING_AHEAD, _STANCE_BACK, False),    # right single support, COG ahead
    "s_g4": _legs(*_STRIDE, right_in_front=False),       # left heel strike, double support
    "s_g5": _legs(_STANCE_FRONT, _SWING_BEHIND, False),
    "s_g6": _legs(_SWING_AHEAD, _STANCE_BACK, True),
}
STANCE = {"s_g1": "rl", "s_g2": "r", "s_g3": "r", "s_g4": "rl", "s_g5": "l", "s_g6": "l"}


@pytest.mark.parametrize("state", list(FIG3))
def test_fig3_global_state_of_a_posture(cfg, geom, state):
    fr = _posture(cfg, geom, FIG3[state])
    Fy = fr.F_g[:, 1]
    # the posture is what it claims: the stance feet loaded, a swing foot 2 cm clear
    for side in "rl":
        heel, toe = C[f"heel_{side}"], C[f"toe_{side}"]
        if side in STANCE[state]:
            assert Fy[heel] + Fy[toe] > 1.0
        else:
            assert fr.pos[[heel, toe], 1].min() > 0.02
    s = Sensory(cfg)(fr)
    expected = np.zeros(6)
    expected[G(state)] = 1.0
    assert np.array_equal(np.array(s.s_g), expected), (state, s.s_g, s.angle.phi)
    right_half = state in ("s_g1", "s_g2", "s_g3")
    assert (s.s_rst, s.s_lst) == ((1.0, 0.0) if right_half else (0.0, 1.0))


def test_fig3_flight_has_no_global_state(cfg, geom):
    fr = _posture(cfg, geom, FIG3["s_g2"], sink=-0.03)
    assert not fr.F_g.any()
    s = Sensory(cfg)(fr)
    assert s.s_g == (0.0,) * 6 and s.angle.phi == PHI_FLIGHT


# -- eq. 28 ------------------------------------------------------------------------------

def _contacts_of(state: str) -> ContactSignals:
    on = STANCE.get(state, "")
    r, l = float("r" in on), float("l" in on)
    front_r = state == "s_g1"
    front_l = state == "s_g4"
    return ContactSignals(r, 1 - r, l, 1 - l, float(front_r), float(front_l))


@pytest.mark.parametrize("phi_off", [-0.2, 0.3])
@pytest.mark.parametrize("state", list(FIG3) + ["flight"])
def test_sensory_inputs_eq28_hand_cases(cfg, state, phi_off):
    """S for the trunk and the right limb, eq. 28 simplified by hand for each state."""
    p = cfg.sensory
    rng = np.random.default_rng(28)
    th = HALF_PI + rng.uniform(-0.5, 0.5, 8)
    dth = rng.normal(0, 2, 8)
    phi, phidot = HALF_PI + phi_off, 0.7
    s_g = tuple(float(state == g) for g in GLOBAL_STATES)
    s_rst, s_lst = stance_halves(s_g)
    S = np.full(14, np.nan)
    sensory_inputs(th, dth, phi, phidot, _contacts_of(state), s_g, s_rst, s_lst, pack_group(p), S)
    a3, a5 = th[B.THIGH_R] - HALF_PI, th[B.SHANK_R] - HALF_PI
    a7 = th[B.FOOT_R] - p.theta_f0
    d, fp = phi - HALF_PI, max(0.0, HALF_PI - phi)
    q1, q2, q3, q4, q5, q6, q7, q8 = (getattr(p, f"q{i}") for i in range(1, 9))
    expected = {  # state: (S_3, S_7, S_11)
        "s_g1": (q3 * a3 + q5 * d, q4 * a5 - q5 * fp, -q4 * a5 - q5 * d - q7 * phidot),
        "s_g2": (q3 * a3 + q5 * d, q4 * a5 - q5 * fp, -q4 * a5 - q5 * d),
        "s_g3": (q3 * a3 + q5 * d, q4 * a5 - q5 * fp, -q4 * a5 - q5 * d - q8 * phidot),
        "s_g4": (q3 * a3 + q4 * a5 - q5 * d, q4 * a5 + q5 * fp, -q5 * fp),
        "s_g5": (q3 * a3 + q4 * a5 - q5 * d, q4 * a5 + q5 * fp, q6 * a7 - q5 * d),
        "s_g6": (q3 * a3 + q4 * a5 - q5 * d, q4 * a5 + q5 * fp, q6 * a7 - q5 * d),
        "flight": (q3 * a3, q4 * a5, q6 * a7),
    }[state]
    S1 = -q1 * (th[B.HAT] - 0.55 * math.pi) - q2 * dth[B.HAT]
    assert S[N("trunk_flex")] == pytest.approx(S1)
    assert S[N("trunk_ext")] == pytest.approx(-S1)
    for name, e in zip(("hip_flex_r", "knee_flex_r", "ankle_flex_r"), expected):
        assert S[N(name)] == pytest.approx(e, abs=1e-12), name
        assert S[N(name.replace("flex", "ext"))] == pytest.approx(-e, abs=1e-12)
