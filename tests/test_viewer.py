"""The live viewer's mouse perturbation (taga-mj view): MuJoCo's drag force as a pulse
on the dragged segment. No window is opened: MuJoCo's perturbation is set up as its
viewer does (mjv_initPerturb on the selected body, then the mouse moves refselpos)."""

import mujoco
import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import make_engine
from taga_mj.config.load import load_config
from taga_mj.media.render import scene_parts
from taga_mj.sim.schedule import Pulse, Schedule
from taga_mj.sim.simulate import simulate
from taga_mj.media.viewer import mouse_pulse


@pytest.fixture(scope="module")
def posed():
    cfg = load_config("default")
    model, data, coords, *_ = scene_parts(cfg)
    eng = make_engine(cfg)
    st = eng.initial(NeuralController(cfg))
    data.qpos[:] = coords.from_inertial(st.q, st.qd)[0]
    data.qvel[:] = 0.0              # MuJoCo's drag spring is damped by the body's velocity
    mujoco.mj_forward(model, data)
    return cfg, model, data


def _drag(model, data, segment, local, move, rotate=False):
    pert = mujoco.MjvPerturb()
    pert.select = model.body(segment).id
    pert.localpos[:] = local
    scn, cam = mujoco.MjvScene(model, 1000), mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, cam)
    mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), None, cam,
                           mujoco.mjtCatBit.mjCAT_ALL, scn)
    mujoco.mjv_initPerturb(model, data, scn, pert)
    pert.active = int(mujoco.mjtPertBit.mjPERT_ROTATE if rotate else
                      mujoco.mjtPertBit.mjPERT_TRANSLATE)
    pert.refselpos[:] = pert.refselpos + np.asarray(move, float)
    pert.refpos[:] = pert.refpos + np.asarray(move, float)
    return pert


def test_no_drag_no_pulse(posed):
    _, model, data = posed
    assert mouse_pulse(model, data, mujoco.MjvPerturb()) is None
    pert = _drag(model, data, "hat", (0, 0, 0), (0.1, 0, 0))
    pert.select = 0                                        # the world: nothing to push
    assert mouse_pulse(model, data, pert) is None


def test_drag_direction_and_moment(posed):
    _, model, data = posed
    com = model.body_ipos[model.body("hat").id]
    seg, fx, fy, M = mouse_pulse(model, data, _drag(model, data, "hat", com, (0.1, 0, 0)))
    assert B.SEGMENTS[seg] == "hat"
    assert fx > 0 and abs(fy) < 1e-6 * fx and abs(M) < 1e-6 * fx    # at the COM: no moment
    _, fx, fy, _ = mouse_pulse(model, data, _drag(model, data, "hat", com, (0, 0, 0.1)))
    assert fy > 0 and abs(fx) < 1e-6 * fy
    # forward at a point above the centre of mass pitches the HAT forward: clockwise
    # seen from the side camera, the paper's positive M
    above = com + np.array([0.0, 0.0, 0.3])
    _, fx, _, M = mouse_pulse(model, data, _drag(model, data, "hat", above, (0.1, 0, 0)))
    assert fx > 0 and M > 0
    _, _, _, M = mouse_pulse(model, data, _drag(model, data, "thigh_r", (0, 0, 0), (0, 0, 0),
                                                rotate=False))
    assert M == pytest.approx(0.0, abs=1e-9)


def test_drag_force_moves_the_walker(posed):
    """The pulse, applied by the one loop as the viewer applies it, changes the body's
    horizontal momentum by its impulse (ground forces change little in 20 ms)."""
    cfg, model, data = posed
    com = model.body_ipos[model.body("hat").id]
    seg, fx, fy, M = mouse_pulse(model, data, _drag(model, data, "hat", com, (0.2, 0, 0)))
    eng = make_engine(cfg)
    dur = 0.02
    push = Schedule(pulses=(Pulse(B.SEGMENTS[seg], 0.0, dur, fx, fy, M),))
    runs = [simulate(eng, NeuralController(cfg), dur, schedule=s) for s in (None, push)]
    m = np.array([cfg.body.m_H, cfg.body.m_p] + [cfg.body.m_t, cfg.body.m_s, cfg.body.m_f] * 2)
    masses = np.array([m[list(("hat", "pelvis", "thigh_r", "shank_r", "foot_r", "thigh_l",
                                "shank_l", "foot_l")).index(s)] for s in B.SEGMENTS])
    p = [float(masses @ r.qd[-1, B.X]) for r in runs]
    assert p[1] - p[0] == pytest.approx(fx * dur, rel=0.15)
