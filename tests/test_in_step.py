"""Eq. 11 and eq. 12 inside mj_step (taga_mj.model.body.in_step, models/scene_paper.xml):
the callbacks' forces equal the loop's kernels at an instant, mj_step with them equals the
loop's coupled held scheme over a fall onto the ground, mujoco.rollout equals mj_step,
and a model without the declaration is untouched."""

from __future__ import annotations

from pathlib import Path

import mujoco
import mujoco.rollout
import numpy as np
import pytest

from taga_mj.config.packing import pack_group
from taga_mj.errors import ConfigError
from taga_mj.model.body import coords as C
from taga_mj.model.body import in_step, mjcf
from taga_mj.model.body import segments as B
from taga_mj.model.body.ground import ground_forces
from taga_mj.model.body.passive import passive_torques
from taga_mj.model.torques import ZeroTorques
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.simulate import simulate

MODELS = Path(__file__).resolve().parent.parent / "models"
FALL_S = 0.5


@pytest.fixture(scope="module")
def paper_model():
    """models/scene_paper.xml with the callbacks installed (put back afterwards)."""
    m = mujoco.MjModel.from_xml_path(str(MODELS / mjcf.PAPER_SCENE_FILE))
    was = in_step.installed()
    in_step.install(m)
    yield m
    if not was:
        in_step.uninstall()


def _list_k(m, cfg) -> mujoco.MjData:
    d = mujoco.MjData(m)
    q, qd = B.initial_state(cfg)
    d.qpos[:], d.qvel[:] = C.Coordinates(cfg.body).from_inertial(q, qd)
    return d


def _expected_passive(m, d, cfg) -> np.ndarray:
    """qfrc_passive from the loop's kernels: eq. 11 on MuJoCo's sites as J^T F, eq. 12
    as (A^T C) T_p."""
    co = C.Coordinates(cfg.body)
    q, qd = co.to_inertial(d.qpos, d.qvel)
    T = np.empty(B.N_JOINT)
    passive_torques(q[B.TH].copy(), qd[B.TH].copy(), pack_group(cfg.passive), T)
    out = np.zeros(m.nv)
    out[C.IANG] += (co.A.T @ B.JOINT_TORQUE_MAP) @ T
    engaged, x_rest = in_step.latches(m, d)
    jac = []
    for s in B.CONTACTS:
        jp = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, None, m.site(s).id)
        jac.append(jp)
    pos = np.array([[d.site(s).xpos[0], d.site(s).xpos[2]] for s in B.CONTACTS])
    vel = np.array([(jp @ d.qvel)[[0, 2]] for jp in jac])
    F = np.zeros((4, 2))
    ground_forces(pos, vel, engaged, x_rest, pack_group(cfg.ground),
                  pack_group(cfg.extensions), F)
    for jp, f in zip(jac, F):
        out += jp[0] * f[0] + jp[2] * f[1]
    return out


def test_the_paper_scene_declares_the_default(default_cfg):
    m = mujoco.MjModel.from_xml_path(str(MODELS / mjcf.PAPER_SCENE_FILE))
    in_step.check_model(m)
    decl = m.numeric(in_step.NUMERIC).data
    D = in_step.DECL
    ground = decl[D.start["ground"]:D.stop["ground"]]
    np.testing.assert_array_equal(ground, pack_group(default_cfg.ground))
    np.testing.assert_array_equal(decl[D.start["passive"]:D.stop["passive"]],
                                  pack_group(default_cfg.passive))
    assert ground[0] == 30000.0 and ground[1] == 1000.0    # k_g, b_g
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.opt.timestep == default_cfg.sim.dt


def test_a_model_without_the_declaration_is_refused_by_name():
    m = mujoco.MjModel.from_xml_path(str(MODELS / mjcf.SCENE_FILE))
    with pytest.raises(ConfigError, match=in_step.NUMERIC):
        in_step.check_model(m)


def test_the_struct_offsets_read_the_fields(paper_model):
    import ctypes
    off = in_step._struct_offsets()
    d = mujoco.MjData(paper_model)
    word = lambda addr, o: ctypes.c_int64.from_address(addr + o).value   # noqa: E731
    assert word(d._address, off.qpos) == d.qpos.ctypes.data
    assert word(d._address, off.userdata) == d.userdata.ctypes.data
    assert word(paper_model._address, off.nuserdata) == paper_model.nuserdata
    assert word(paper_model._address, off.numeric_data) == paper_model.numeric_data.ctypes.data


@pytest.mark.parametrize("when", ["list K", "0.3 s into a fall"])
def test_the_callbacks_forces_are_the_loops_kernels(paper_model, default_cfg, when):
    m = paper_model
    d = _list_k(m, default_cfg)
    if when != "list K":
        mujoco.mj_step(m, d, int(round(0.3 / m.opt.timestep)))
    mujoco.mj_forward(m, d)
    assert np.any(in_step.latches(m, d)[0]), "no point on the ground: the test tests nothing"
    expected = _expected_passive(m, d, default_cfg)
    assert np.abs(expected).max() > 10.0
    np.testing.assert_allclose(d.qfrc_passive, expected, rtol=0, atol=1e-9)


def test_mj_step_is_the_loops_coupled_held_scheme_without_a_controller(paper_model,
                                                                       default_cfg):
    # the loop: RK4 over mj_forward with eq. 11 and eq. 12 at every stage, latches held
    # over a step; mj_step's RK4 with the callbacks does the same sums in its own order
    scheme = Scheme(mode="coupled", switching="held")
    cfg = scheme.configure(default_cfg)
    engine = scheme.make_engine(cfg)
    final = simulate(engine, ZeroTorques(), FALL_S, record_dt=0.01, stop_on_fall=False).final
    d = _list_k(paper_model, cfg)
    mujoco.mj_step(paper_model, d, int(round(FALL_S / cfg.sim.dt)))
    q, qd = engine.coords.to_inertial(d.qpos, d.qvel)
    assert np.abs(q - engine.initial(ZeroTorques()).q).max() > 0.1      # it fell
    np.testing.assert_allclose(q, final.q, rtol=0, atol=1e-10)
    np.testing.assert_allclose(qd, final.qd, rtol=0, atol=1e-8)
    engaged, x_rest = in_step.latches(paper_model, d)
    np.testing.assert_array_equal(engaged, final.latch.engaged)
    np.testing.assert_allclose(x_rest[engaged], final.latch.x_rest[engaged], rtol=0, atol=1e-10)


def test_rollout_is_mj_step_bit_for_bit(paper_model, default_cfg):
    m = paper_model
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = _list_k(m, default_cfg)
    mujoco.mj_step(m, d, 400)            # mid-stance: latched points
    start = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, start, spec)
    assert np.any(in_step.latches(m, d)[0])     # the latches travel in the state (act)
    d_roll = mujoco.MjData(m)
    n = 800
    states, _ = mujoco.rollout.rollout(m, d_roll, start[None], nstep=n)
    mujoco.mj_step(m, d, n)
    end = np.empty_like(start)
    mujoco.mj_getState(m, d, end, spec)
    np.testing.assert_array_equal(states[0, -1], end)


def test_rollout_on_two_threads_is_mj_step_for_each_state(paper_model, default_cfg):
    # the callbacks keep their work arrays in each MjData's userdata: thread-safe per data
    m = paper_model
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    starts = []
    for n in (100, 500):
        d = _list_k(m, default_cfg)
        mujoco.mj_step(m, d, n)
        st = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, st, spec)
        starts.append(st)
    states, _ = mujoco.rollout.rollout(m, [mujoco.MjData(m), mujoco.MjData(m)],
                                       np.array(starts), nstep=300)
    for k, st in enumerate(starts):
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, st, spec)
        mujoco.mj_step(m, d, 300)
        end = np.empty_like(st)
        mujoco.mj_getState(m, d, end, spec)
        np.testing.assert_array_equal(states[k, -1], end)


def test_a_model_without_the_declaration_gets_no_force(paper_model, default_cfg):
    m = mjcf.load_model(default_cfg)            # scene.xml: MuJoCo's own contact
    def run() -> np.ndarray:
        d = _list_k(m, default_cfg)
        mujoco.mj_step(m, d, 200)
        return np.concatenate([d.qpos, d.qvel, d.qfrc_passive])
    with_callbacks = run()
    in_step.uninstall()
    try:
        without = run()
    finally:
        in_step.install(paper_model)
    np.testing.assert_array_equal(with_callbacks, without)


def test_install_refuses_a_callback_of_another_library(paper_model):
    in_step.uninstall()
    try:
        mujoco.set_mjcb_passive(lambda m, d: None)
        with pytest.raises(RuntimeError, match="set already"):
            in_step.install(paper_model)
    finally:
        mujoco.set_mjcb_passive(None)
        in_step.install(paper_model)


def test_the_models_readme_example_runs(paper_model):
    import re
    text = (MODELS / "README.md").read_text()
    (code,) = re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    scope: dict = {}
    old = Path.cwd()
    import os
    os.chdir(MODELS.parent)
    try:
        exec(compile(code, "models/README.md", "exec"), scope)
    finally:
        os.chdir(old)
    d, m = scope["d"], scope["m"]
    assert d.time == pytest.approx(1.0) and np.all(np.isfinite(d.qpos))
    assert np.any(in_step.latches(m, d)[0])           # it stands on eq. 11's ground
    feet_z = np.array([d.site(s).xpos[2] for s in B.CONTACTS])
    assert feet_z.min() > -0.02                        # held up, not fallen through
