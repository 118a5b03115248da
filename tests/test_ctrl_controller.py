"""The composed controller (taga_mj.model.neural.controller): the Controller protocol, list K's
neural state, and left-right mirror symmetry of every index of eq. 27-30 and 15."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.neural.controller import ControllerRecord, NeuralController
from taga_mj.model.frame import BodyFrame
from taga_mj.sim.engines.factory import make_engine
from taga_mj.model.body.ground import ContactLatch
from taga_mj.model.neural.motor import MUSCLES
from taga_mj.model.neural.rhythm import NEURONS
from taga_mj.sim.engines.reference import ReferenceEngine
from taga_mj.model.neural.sensory import CONTACT_SIGNALS, GLOBAL_STATES
from taga_mj.sim.simulate import simulate


# -- mirroring the body and the neural state left <-> right -----------------------------

def _swap_side(name: str) -> str:
    if name.endswith("_r"):
        return name[:-2] + "_l"
    if name.endswith("_l"):
        return name[:-2] + "_r"
    return name


def _perm(names) -> np.ndarray:
    """Index permutation that maps each name to its mirror image."""
    names = list(names)
    return np.array([names.index(_swap_side(n)) for n in names])


SEG = _perm(B.SEGMENTS)             # thigh, shank, foot r <-> l
Q24 = np.concatenate([SEG, SEG + 8, SEG + 16])
CONTACT = _perm(B.CONTACTS)         # heel_r <-> heel_l, toe_r <-> toe_l
JOINT = _perm(B.JOINTS)
NEURON = _perm(NEURONS)
MUSCLE = _perm(MUSCLES)
STATE = np.array([GLOBAL_STATES.index(g) for g in ("s_g4", "s_g5", "s_g6", "s_g1", "s_g2", "s_g3")])
SIGNAL = np.array([CONTACT_SIGNALS.index(s) for s in ("s_lon", "s_loff", "s_ron", "s_roff", "s_l", "s_r")])


def mirror_frame(fr: BodyFrame) -> BodyFrame:
    return BodyFrame(fr.q[Q24], fr.qd[Q24], fr.pos[CONTACT], fr.vel[CONTACT], fr.F_g[CONTACT],
                     ContactLatch(fr.latch.engaged[CONTACT], fr.latch.x_rest[CONTACT]),
                     fr.T_p[JOINT])


def mirror_state(c: np.ndarray) -> np.ndarray:
    return np.concatenate([c[:14][NEURON], c[14:][NEURON]])


def test_mirror_tables_are_the_expected_swaps():
    assert [B.SEGMENTS[i] for i in SEG] == ["hat", "pelvis", "thigh_l", "thigh_r", "shank_l",
                                            "shank_r", "foot_l", "foot_r"]
    assert NEURONS[NEURON[NEURONS.index("ankle_ext_r")]] == "ankle_ext_l"
    assert MUSCLES[MUSCLE[MUSCLES.index("gastrocnemius_l")]] == "gastrocnemius_r"
    assert (NEURON != np.arange(14)).sum() == 12 and (MUSCLE != np.arange(20)).sum() == 18


def random_frame(rng: np.random.Generator, cfg) -> tuple[BodyFrame, np.ndarray]:
    """A body state with ramps often inside their 1 cm / 0.01 N / 0.01 rad width, so
    that the global states take fractional values, and a random neural state."""
    th = np.pi / 2 + rng.normal(0.0, 0.4, 8)
    th[6:] = 1.0 + rng.normal(0.0, 0.3, 2)
    q = np.concatenate([rng.normal(0.0, 0.3, 8), rng.uniform(0.1, 1.3, 8), th])
    qd = rng.normal(0.0, 1.0, 24)
    pos = np.column_stack([rng.uniform(-0.3, 0.3, 4), rng.uniform(-0.01, 0.01, 4)])
    if rng.random() < 0.5:                                   # heels within the ramp of s_r
        pos[1, 0] = pos[0, 0] + rng.uniform(-0.015, 0.015)
    kind = rng.integers(0, 3, 4)                             # no force, ramp-size, full force
    Fy = np.where(kind == 0, 0.0, np.where(kind == 1, rng.uniform(0, 0.006, 4),
                                           rng.uniform(10, 500, 4)))
    F = np.column_stack([rng.normal(0, 50, 4) * (Fy > 0), Fy])
    engaged = Fy > 0
    x_rest = pos[:, 0] + rng.normal(0, 0.003, 4)
    if Fy.sum() > 0 and rng.random() < 0.6:                 # COG almost over the COP
        x_r = pos[:, 0] if cfg.sensory.cop_x == "current" else x_rest
        x_cp = Fy @ x_r / Fy.sum()
        m = B.Geometry.from_params(cfg.body).mass
        x_cg = m @ q[B.X] / m.sum()
        q[B.X] += x_cp - x_cg + rng.uniform(-0.015, 0.015)
    fr = BodyFrame(q, qd, pos, rng.normal(0, 0.5, (4, 2)), F, ContactLatch(engaged, x_rest),
                   rng.normal(0, 5, 7))
    c = np.concatenate([rng.normal(0.0, 2.0, 14), rng.uniform(0.0, 3.0, 14)])
    return fr, c


@pytest.mark.parametrize("cop_x", ["current", "latched"])
def test_mirroring_the_body_mirrors_the_controller(cfg, cop_x):
    """Eq. 24-30 and 15 are left-right symmetric (with readings second_Ta5 and right_contact): mirroring the
    body and the neural state mirrors Q, S, the global states, the muscle torques and
    the joint torques. Guards every right/left index."""
    cfg = dataclasses.replace(cfg, sensory=dataclasses.replace(cfg.sensory, cop_x=cop_x))
    ctl = NeuralController(cfg)
    rng = np.random.default_rng(2730)
    fractional = np.zeros(6, int)
    tol = dict(rtol=1e-12, atol=1e-12)
    for _ in range(300):
        fr, c = random_frame(rng, cfg)
        a = ctl.record(0.0, fr, c)
        b = ctl.record(0.0, mirror_frame(fr), mirror_state(c))
        np.testing.assert_allclose(b.phi, a.phi, **tol)
        np.testing.assert_allclose(b.phidot, a.phidot, **tol)
        np.testing.assert_allclose(b.contact, a.contact[SIGNAL], **tol)
        np.testing.assert_allclose(b.s_g, a.s_g[STATE], **tol)
        np.testing.assert_allclose((b.s_rst, b.s_lst), (a.s_lst, a.s_rst), **tol)
        for field, perm in (("Q", NEURON), ("S", NEURON), ("du", NEURON), ("dv", NEURON),
                            ("T_mr", MUSCLE), ("T_mi", MUSCLE), ("T_m", MUSCLE),
                            ("T_a", JOINT)):
            np.testing.assert_allclose(getattr(b, field), getattr(a, field)[perm],
                                       err_msg=field, **tol)
        fractional += (a.s_g > 0) & (a.s_g < 1)
    # the random states did exercise every global state inside its ramps
    assert (fractional >= 5).all(), fractional


def test_mirroring_the_body_mirrors_the_extensions(cfg):
    """The impedance extensions (ext. 1-3, not in the paper), every gain on, keep the
    controller's left-right symmetry: their right/left segments, gates and muscles."""
    ext = dataclasses.replace(cfg.extensions, k_swing_ankle=30.0, b_swing_ankle=2.0,
                              k_swing_hip=40.0, b_swing_hip=3.0, swing_hip_angle=0.5,
                              k_stance_knee=200.0, b_stance_knee=5.0, stance_knee_angle=-0.3)
    on = NeuralController(dataclasses.replace(cfg, extensions=ext))
    off = NeuralController(cfg)
    rng = np.random.default_rng(2731)
    tol = dict(rtol=1e-12, atol=1e-12)
    acted = 0
    for _ in range(100):
        fr, c = random_frame(rng, cfg)
        a = on.record(0.0, fr, c)
        b = on.record(0.0, mirror_frame(fr), mirror_state(c))
        acted += not np.array_equal(a.T_mi, off.record(0.0, fr, c).T_mi)
        np.testing.assert_allclose(b.T_mi, a.T_mi[MUSCLE], **tol)
        np.testing.assert_allclose(b.T_a, a.T_a[JOINT], **tol)
    assert acted > 90


def test_initial_state_list_K(cfg):
    ctl = NeuralController(cfg)
    c = ctl.initial_state()
    assert ctl.n_state == c.shape[0] == 28
    u = {n: c[i] for i, n in enumerate(NEURONS)}
    assert (u["trunk_flex"], u["trunk_ext"], u["hip_flex_r"], u["hip_ext_r"]) == (1, -1, -1, 1)
    assert (u["knee_flex_l"], u["knee_ext_l"], u["ankle_flex_l"], u["ankle_ext_l"]) == (-1, 1, 1, -1)
    assert np.all(c[14:] == 1.0)


def test_call_and_record_agree_and_repeat(cfg):
    ctl = NeuralController(cfg)
    rng = np.random.default_rng(9)
    for _ in range(20):
        fr, c = random_frame(rng, cfg)
        T_a, dc = ctl(0.0, fr, c)
        assert T_a.shape == (7,) and dc.shape == (28,)
        T_a2, dc2 = ctl(0.0, fr, c)
        assert np.array_equal(T_a, T_a2) and np.array_equal(dc, dc2)
        r = ctl.record(0.0, fr, c)
        assert isinstance(r, ControllerRecord)
        assert np.array_equal(r.T_a, T_a)
        assert np.array_equal(np.concatenate([r.du, r.dv]), dc)
        assert np.array_equal(r.T_m, r.T_mr + r.T_mi)                       # eq. 9
        np.testing.assert_allclose(r.T_a, ctl.C @ r.T_m, rtol=1e-14, atol=1e-12)  # eq. 15
        np.testing.assert_array_equal(r.u, c[:14])
        assert r.Q.shape == r.S.shape == (14,) and r.s_g.shape == (6,)
        assert r.T_mr.shape == (20,) and r.contact.shape == (6,) and r.cop.shape == (2,)


def test_reference_engine_integrates_body_and_neurons(cfg):
    """50 ms from list K: the neural state follows eq. 8 through the engine's RK4."""
    eng = ReferenceEngine(cfg)
    ctl = NeuralController(cfg)
    st = eng.initial(ctl)
    fr0 = eng.frame(st.q, st.qd, st.latch)
    T0, dc0 = ctl(0.0, fr0, st.c)
    c0 = st.c.copy()
    eng.step(st, ctl)
    # one 0.25 ms step moves c along dc/dt (to within the step's curvature)
    step = cfg.sim.dt * dc0
    assert np.linalg.norm(st.c - c0 - step) < 0.02 * np.linalg.norm(step)
    for _ in range(199):
        eng.step(st, ctl)
    assert np.isfinite(st.q).all() and np.isfinite(st.c).all()
    # MuJoCo native advances the controller alone (body held over the step) the same way,
    # holding the torques of the step's start over it
    mj = make_engine(cfg, "mujoco", mode="native")
    st1 = mj.initial(ctl)
    T1, dc1 = ctl(0.0, mj.frame(st1.q, st1.qd, st1.latch), st1.c)
    res = simulate(mj, ctl, cfg.sim.dt, state=st1, record_dt=cfg.sim.dt, stop_on_fall=False)
    assert np.array_equal(res.T_a[0], T1)
    step1 = cfg.sim.dt * dc1
    assert np.linalg.norm(res.final.c - st1.c - step1) < 0.02 * np.linalg.norm(step1)
    assert np.array_equal(res.c[1], res.final.c)
    # and the same way as the reference engine's coupled step from the same list K
    assert np.linalg.norm(res.final.c - c0 - step) < 0.02 * np.linalg.norm(step)
