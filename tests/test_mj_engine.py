"""The MuJoCo engine: configuration, model tests in the manner of mujoco_menagerie
(random torques, no warnings, finite, deterministic), invariants, and MuJoCo's
soft-contact mode against eq. 11."""

from __future__ import annotations


import mujoco
import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.body import coords as C
from taga_mj.analysis import crossval
from taga_mj.model.body import mjcf
from taga_mj.model.torques import RandomTorques, ZeroTorques
from taga_mj.analysis.checks import assert_restore_reproduces
from taga_mj.sim.engines.mujoco import PAPER_DISABLED, MujocoEngine
from taga_mj.config.load import load_config
from taga_mj.sim.engines.reference import ReferenceEngine
from taga_mj.sim.simulate import simulate

MODEL_TEST_S = 2.0        # mujoco_menagerie-style run length
SEED = 7
ENGINE_OPTIONS = {
    "native_rk4": dict(mode="native", integrator="rk4"),
    "native_implicitfast": dict(mode="native", integrator="implicitfast"),
    "coupled": dict(mode="coupled"),
    "native_rk4_mujoco_contact": dict(mode="native", integrator="rk4", contact="mujoco"),
    "native_implicitfast_mujoco_contact": dict(mode="native", integrator="implicitfast",
                                               contact="mujoco"),
}


@pytest.fixture(scope="module")
def cfg():
    """The paper configuration, switches held (MuJoCo's own contact needs them)."""
    return load_config(None, ["sim.switching=held"])


def run(engine: MujocoEngine, duration: float, seed: int = SEED) -> dict[str, np.ndarray]:
    """``duration`` s under seeded random torques in the one loop; the state after
    every step (the records after the start one)."""
    ctl = RandomTorques(np.random.default_rng(seed))
    n = int(round(duration / engine.dt))
    res, keep = crossval.every_step(engine, ctl, duration)
    assert res.final.n_steps == n, res.message
    return {"q": res.q[keep[1:]], "qd": res.qd[keep[1:]], "qpos": engine.data.qpos.copy(),
            "engaged": res.final.latch.engaged.copy()}


# -- configuration -------------------------------------------------------------------

def test_paper_mode_switches_off_mujocos_own_contact_limits_and_damping(cfg):
    e = MujocoEngine(cfg)
    assert e.model.opt.disableflags & PAPER_DISABLED == PAPER_DISABLED
    assert e.model.opt.timestep == cfg.sim.dt
    assert e.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert np.all(e.model.dof_armature == 0.0)
    e2 = MujocoEngine(cfg, integrator="implicitfast", contact="mujoco")
    assert e2.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert not e2.model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)


@pytest.mark.parametrize("kw, phrase", [
    (dict(mode="euler"), "choose one of native, coupled"),
    (dict(integrator="euler"), "choose one of rk4, implicitfast"),
    (dict(contact="soft"), "choose one of paper, mujoco"),
])
def test_bad_options_say_what_to_do(cfg, kw, phrase):
    with pytest.raises(ValueError, match=phrase):
        MujocoEngine(cfg, **kw)


def test_same_interface_as_the_reference_engine(cfg):
    ref, mj = ReferenceEngine(cfg), MujocoEngine(cfg)
    ctl = ZeroTorques()
    sr, sm = ref.initial(ctl), mj.initial(ctl)
    assert mj.dt == ref.dt and mj.cfg is cfg and np.array_equal(mj.geom.m_diag, ref.geom.m_diag)
    assert np.max(np.abs(sm.q - sr.q)) < 1e-12 and np.array_equal(sm.latch.engaged, sr.latch.engaged)
    a = ref.evaluate(0.0, sr.q, sr.qd, sr.c, sr.latch, ctl)
    b = mj.evaluate(0.0, sr.q, sr.qd, sr.c, sr.latch, ctl)
    assert set(a) <= set(b)
    for k in a:
        assert np.shape(a[k]) == np.shape(b[k]), k
    fr_r, fr_m = ref.frame(sr.q, sr.qd, sr.latch), mj.frame(sr.q, sr.qd, sr.latch)
    for f in ("pos", "vel", "F_g", "T_p"):
        assert np.array_equal(getattr(fr_r, f), getattr(fr_m, f)), f     # the same code


# -- model tests (mujoco_menagerie style) ---------------------------------------------

@pytest.mark.parametrize("name", ENGINE_OPTIONS)
def test_random_torques_raise_no_warning_and_stay_finite(cfg, name):
    e = MujocoEngine(cfg, **ENGINE_OPTIONS[name])
    out = run(e, MODEL_TEST_S)
    assert not e.warnings(), f"MuJoCo warnings: {e.warnings()}"
    assert np.all(np.isfinite(out["q"])) and np.all(np.isfinite(out["qd"]))
    assert np.all(np.isfinite(e.data.qacc))


@pytest.mark.parametrize("name", ["native_rk4", "coupled", "native_rk4_mujoco_contact"])
def test_same_run_twice_gives_identical_arrays(cfg, name):
    a = run(MujocoEngine(cfg, **ENGINE_OPTIONS[name]), 0.5)
    b = run(MujocoEngine(cfg, **ENGINE_OPTIONS[name]), 0.5)
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    c = run(MujocoEngine(cfg, **ENGINE_OPTIONS[name]), 0.5, seed=SEED + 1)
    assert not np.array_equal(a["q"], c["q"])                 # the seed matters


@pytest.mark.parametrize("name", ["native_rk4", "coupled", "native_rk4_mujoco_contact"])
def test_restoring_a_snapshot_reproduces_the_run(cfg, name):
    assert_restore_reproduces(MujocoEngine(cfg, **ENGINE_OPTIONS[name]),
                              RandomTorques(np.random.default_rng(SEED)), 400)


# -- invariants ---------------------------------------------------------------------------

@pytest.mark.parametrize("opts", [dict(mode="coupled"), dict(mode="native", integrator="rk4")])
def test_energy_is_conserved_without_ground_damping_and_torques(cfg, opts):
    e = MujocoEngine(cfg, ground=False, passive=False, **opts)
    res, keep = crossval.every_step(e, ZeroTorques(), 2000 * e.dt)     # steps 0..2000
    energy = [B.kinetic_energy(res.qd[k], e.geom) + B.potential_energy(res.q[k], e.geom)
              for k in keep]
    E0 = energy[0]
    worst = max(abs(E - E0) for E in energy[1:])
    assert worst < 1e-8 * abs(E0), worst


def test_implicitfast_is_first_order(cfg):
    """Semi-implicit Euler: halving dt halves the error against the reference."""
    err = []
    for dt in (cfg.sim.dt, cfg.sim.dt / 2):
        c = cfg.with_sim(dt=dt, record_dt=dt * 20)
        ref = ReferenceEngine(c, ground=False, passive=False)
        e = MujocoEngine(c, integrator="implicitfast", ground=False, passive=False)
        n = int(round(0.1 / dt))
        sr = simulate(ref, ZeroTorques(), n * dt, record_dt=dt, stop_on_fall=False).final
        se = simulate(e, ZeroTorques(), n * dt, record_dt=dt, stop_on_fall=False).final
        assert sr.n_steps == se.n_steps == n
        err.append(np.max(np.abs(sr.q[B.TH] - se.q[B.TH])))
    assert 1.6 < err[0] / err[1] < 2.4, err


def test_gravity_switch(cfg):
    e = MujocoEngine(cfg, gravity=False, ground=False, passive=False, mode="coupled")
    st = e.initial(ZeroTorques(), qd=np.zeros(B.N_Q))
    q0 = st.q.copy()
    for _ in range(100):
        e.step(st, ZeroTorques())
    assert np.max(np.abs(st.q - q0)) < 1e-12


# -- MuJoCo's soft contact vs eq. 11 --------------------------------------------------------

def test_mujoco_contact_carries_the_body_weight(cfg):
    """Standing upright, MuJoCo's contact forces (read back as F_g) add up to the weight
    and push up; the heels and toes sink by millimetres, as on the paper's ground."""
    res = crossval.whole_body(cfg, 0.0, 1.0)
    W = B.Geometry.from_params(cfg.body).total_mass * cfg.body.g
    tail = res["t"] > 0.7
    assert np.mean(res["mujoco_force"][tail]) == pytest.approx(W, rel=2e-3)
    assert 0.003 < np.mean(res["mujoco_penetration"][tail]) < 0.015


def test_mujoco_contact_stiffness_is_k_g_beyond_the_ramp(cfg):
    """A rigid foot with the whole body weight on its heel and toe sinks beyond the 1 cm
    ramp; there both models are the spring k_g, so the sags agree to the small-impedance
    error of MuJoCo's regulariser (about CONTACT_DMAX)."""
    M = B.Geometry.from_params(cfg.body).total_mass
    r = crossval.rigid_foot(cfg, M, 0.0, 0.6)
    paper, mj = r["paper_penetration"][-1], r["mujoco_penetration"][-1]
    assert paper > 0.01
    assert mj == pytest.approx(paper, rel=5 * mjcf.CONTACT_DMAX)
    assert r["mujoco_force"][-1] == pytest.approx(M * cfg.body.g, rel=1e-3)


def test_mujoco_contact_drop_peak_force_is_close_to_eq11(cfg):
    M = B.Geometry.from_params(cfg.body).total_mass
    r = crossval.rigid_foot(cfg, M / 2, 0.02, 0.2)
    assert np.max(r["mujoco_force"]) == pytest.approx(np.max(r["paper_force"]), rel=0.05)


def test_mujoco_joint_limits_push_like_eq12(cfg):
    """In the 'mujoco' mode MuJoCo's limit torques, read back as T_p, restore in the
    same direction as eq. 12, with eq. 12's stiffness (k1, k2) beyond mujoco_contact.limit_width."""
    from taga_mj.model.body.ground import ContactLatch
    from taga_mj.model.body.passive import passive_torques_q
    e = MujocoEngine(cfg, contact="mujoco", ground=False)
    width = cfg.mujoco_contact.limit_width
    beyond = 2 * width
    for k, name in enumerate(B.JOINTS):
        jnt = e.model.joint(name)
        for bound, outward in ((jnt.range[0], -1.0), (jnt.range[1], 1.0)):
            for excess in (0.4 * width, beyond):
                qpos = np.zeros(C.NQ)
                qpos[jnt.qposadr[0]] = bound + outward * excess
                q, qd = e.coords.to_inertial(qpos, np.zeros(C.NQ))
                T_mj = e.frame(q, qd, ContactLatch()).T_p[k]
                T_12 = passive_torques_q(q, qd, cfg.passive)[k]
                assert np.sign(T_mj) == np.sign(T_12) != 0, (name, bound, excess)
                if excess == beyond:
                    assert T_mj == pytest.approx(T_12, rel=0.01), (name, bound)


def _contact_forces_by_api(e: MujocoEngine) -> np.ndarray:
    """(4, 2) MuJoCo's contact forces (F_x, F_y) on heels and toes (order CONTACTS) from
    the last mj_forward: mj_contactForce of each contact, in the world frame, summed per
    point (the other readout of what the loop reads from the grf_* sensors)."""
    m, d = e.model, e.data
    point = {m.geom(s).id: k for k, s in enumerate(mjcf.CONTACT_SITES)}
    F, f6 = np.zeros((len(B.CONTACTS), 2)), np.zeros(6)
    for i in range(d.ncon):
        con = d.contact[i]
        k = point.get(int(con.geom2), point.get(int(con.geom1)))
        if k is None or con.efc_address < 0:
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        fw = con.frame.reshape(3, 3).T @ f6[:3]             # on geom2, world frame
        if int(con.geom2) not in point:
            fw = -fw
        F[k] += (fw[0], fw[2])
    return F


def _limit_torques_by_api(e: MujocoEngine) -> np.ndarray:
    """(7,) MuJoCo's joint damping and limit torques as T_p (extensor positive) from the
    last mj_forward: J^T efc_force of the limit rows plus damping and springs, through
    each motor's gear (the other readout of the loop's limit_* sensors)."""
    m, d = e.model, e.data
    lim = np.zeros(m.nv)
    if d.nefc:
        f = np.where(d.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT, d.efc_force, 0.0)
        mujoco.mj_mulJacTVec(m, d, lim, f)
    return e.gear * (d.qfrc_damper + d.qfrc_spring + lim)[e.hinge_dof]


def test_the_loops_mujoco_contact_records_equal_mujocos_own_readouts():
    """The compiled loop reads MuJoCo's contact forces and limit torques from the MJCF's
    sensors (grf_*, limit_*; loop.mujoco_frame): the F_g and T_p a walk on MuJoCo's
    contact records at a step equal mj_contactForce summed per point and J^T efc_force
    of the limit rows plus damping, from mj_forward at that step's state with the joint
    torques then on the motors (the previous step's T_a) and no applied forces."""
    from taga_mj.model.neural.controller import NeuralController
    cfg = load_config("mujoco")
    e = MujocoEngine(cfg, contact="mujoco")
    r = simulate(e, NeuralController(cfg), 3.0, record_dt=cfg.sim.dt)   # every step
    assert len(r.t) > 1000
    m, d = e.model, e.data
    for k in range(1, len(r.t) - 1, 250):
        d.qpos[:], d.qvel[:] = e.coords.from_inertial(r.q[k], r.qd[k])
        d.ctrl[:] = r.T_a[k - 1]
        d.xfrc_applied[:] = 0.0
        mujoco.mj_forward(m, d)
        assert np.allclose(r.F_g[k], _contact_forces_by_api(e), rtol=1e-9, atol=1e-9), k
        assert np.allclose(r.T_p[k], _limit_torques_by_api(e), rtol=1e-9, atol=1e-9), k
    assert np.abs(r.F_g[:, :, 1]).max() > 100.0          # the contact carried the body


def test_mujocos_profiling_timers_are_off_unless_asked_for(cfg):
    """mjlib.mujoco_timers: an engine built with the default leaves MuJoCo's timer
    callback cleared (MjData.timer stays zero over steps); asked for, the package's
    callback is back and the step timer counts."""
    from taga_mj import mjlib

    eng = MujocoEngine(cfg, mode="native")
    m, d = eng.model, eng.data
    try:
        for on in (False, True, False):
            mjlib.mujoco_timers(on)
            d.timer[mujoco.mjtTimer.mjTIMER_STEP].duration = 0.0
            d.timer[mujoco.mjtTimer.mjTIMER_STEP].number = 0
            for _ in range(3):
                mujoco.mj_step(m, d)
            counted = d.timer[mujoco.mjtTimer.mjTIMER_STEP].duration > 0
            assert counted == on
        MujocoEngine(cfg, mode="native")          # built again: the last choice holds
        assert mjlib.mujoco_timers() is False
    finally:
        mjlib.mujoco_timers(False)


# -- the coupled scheme on MuJoCo's own contact ------------------------------------------

@pytest.fixture(scope="module")
def cfg_coupled():
    """The paper configuration, switches held, MuJoCo's tangential damping a fixed rate (so
    that the contact is one model at every step)."""
    return load_config(None, ["sim.switching=held", "mujoco_contact.friction_damping=2000"])


def test_coupled_on_mujoco_contact_keeps_mujocos_contact_on(cfg_coupled):
    e = MujocoEngine(cfg_coupled, mode="coupled", contact="mujoco")
    assert e.name == "mujoco_coupled_mjcontact"
    assert not e.model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    from taga_mj.sim.engines.factory import Scheme
    assert Scheme(contact="mujoco").mode == "coupled"        # the default on either contact
    assert Scheme(contact="mujoco", integrator="implicitfast").mode == "native"


def test_a_coupled_stage_on_mujoco_contact_is_one_full_forward(cfg_coupled):
    # mj_forwardSkip from the velocity stage after the stage's evaluation gives the
    # accelerations a full mj_forward gives at the same qpos, qvel, ctrl and xfrc
    e = MujocoEngine(cfg_coupled, mode="coupled", contact="mujoco")
    run(e, 0.05)
    m, d = e.model, e.data
    d.ctrl[:] = np.linspace(-20.0, 20.0, m.nu)
    mujoco.mj_forward(m, d)
    full = d.qacc.copy()
    d.ctrl[:] = 0.0
    mujoco.mj_forward(m, d)
    d.ctrl[:] = np.linspace(-20.0, 20.0, m.nu)
    mujoco.mj_forwardSkip(m, d, int(mujoco.mjtStage.mjSTAGE_VEL), 0)
    assert np.array_equal(d.qacc, full)


def test_coupled_on_mujoco_contact_is_deterministic_and_restores(cfg_coupled):
    opts = dict(mode="coupled", contact="mujoco")
    a = run(MujocoEngine(cfg_coupled, **opts), 0.3)
    e = MujocoEngine(cfg_coupled, **opts)
    b = run(e, 0.3)
    assert not e.warnings(), e.warnings()
    assert np.all(np.isfinite(a["q"]))
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    assert_restore_reproduces(MujocoEngine(cfg_coupled, **opts),
                              RandomTorques(np.random.default_rng(SEED)), 200)


def _contact_error(cfg, opts, dts, duration, ref):
    """Largest inertial-angle difference from ``ref`` after ``duration`` s on MuJoCo's
    contact under the seeded random torques (standing in list K, both feet loaded)."""
    out = []
    for dt in dts:
        e = MujocoEngine(cfg.with_sim(dt=dt, record_dt=dt), contact="mujoco", **opts)
        q = run(e, duration)["q"][-1]
        out.append(np.max(np.abs(q[B.TH] - ref[B.TH])))
    return out


def test_coupled_on_mujoco_contact_converges_faster_than_native(cfg_coupled):
    """Native mj_step holds the joint torques over each step (first order: halving dt
    halves the error); the coupled scheme re-evaluates them at every RK4 stage, so on
    the same contact model its error falls much faster with the step."""
    T, dts = 0.05, (0.0005, 0.00025)
    ref_c = run(MujocoEngine(cfg_coupled.with_sim(dt=3.125e-5, record_dt=3.125e-5),
                             mode="coupled", contact="mujoco"), T)["q"][-1]
    nat = _contact_error(cfg_coupled, dict(mode="native"), dts, T, ref_c)
    cpl = _contact_error(cfg_coupled, dict(mode="coupled"), dts, T, ref_c)
    assert 1.5 < nat[0] / nat[1] < 2.6, nat
    assert cpl[0] / cpl[1] > 6.0, cpl
    assert cpl[1] < 0.1 * nat[1], (cpl, nat)
