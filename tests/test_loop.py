"""The one loop (taga_mj.sim.loop): a user's own Python controller runs through it (numba's
object mode) like the same torques given as data; single steps and whole runs agree;
every scheme records what its own evaluation gives."""

from __future__ import annotations

import numpy as np
import pytest

from taga_mj.model.neural.controller import NeuralController
from taga_mj.model.torques import RandomTorques
from taga_mj.sim.engines.factory import make_engine
from taga_mj.sim.simulate import simulate

SCHEMES = [("reference", {}), ("mujoco", {"mode": "coupled"}),
           ("mujoco", {"mode": "native", "integrator": "rk4"}),
           ("mujoco", {"mode": "native", "integrator": "implicitfast"})]


class PythonTorques:
    """RandomTorques behind the plain Controller protocol (no torque_spec): the loop
    must call it from compiled code at every stage."""

    n_state = 0

    def __init__(self, rt: RandomTorques):
        self.rt, self.calls = rt, 0

    def initial_state(self):
        return np.zeros(0)

    def __call__(self, t, frame, c):
        self.calls += 1
        return self.rt.torques(t), np.zeros(0)


@pytest.mark.parametrize("engine,opts", SCHEMES)
def test_python_controller_equals_the_same_torques_as_data(held_cfg, engine, opts):
    """Held switching (one evaluation per stage, none for crossings: the count below)."""
    eng = make_engine(held_cfg, engine, **opts)
    data = simulate(eng, RandomTorques(np.random.default_rng(5)), 0.1, record_dt=eng.dt,
                    stop_on_fall=False)
    py = PythonTorques(RandomTorques(np.random.default_rng(5)))
    obj = simulate(eng, py, 0.1, record_dt=eng.dt, stop_on_fall=False)
    # one call per RK4 stage (native: the step's one evaluation; no state, so no inner
    # stages), plus the evaluation of the record at the end of the run
    stages = 1 if opts.get("mode") == "native" else 4
    assert py.calls == round(0.1 / eng.dt) * stages + 1
    np.testing.assert_allclose(obj.q, data.q, rtol=0, atol=1e-11)
    np.testing.assert_allclose(obj.T_a, data.T_a, rtol=1e-12, atol=1e-9)


@pytest.fixture(params=SCHEMES, ids=lambda p: "-".join([p[0], *p[1].values()]))
def neural_walker(request, default_cfg):
    """(engine, NeuralController) of the default configuration, on each scheme."""
    name, opts = request.param
    return make_engine(default_cfg, name, **opts), NeuralController(default_cfg)


def test_single_steps_are_the_whole_run(neural_walker):
    eng, ctl = neural_walker
    n = round(0.05 / eng.dt)
    whole = simulate(eng, ctl, n * eng.dt)
    st = eng.initial(ctl)
    for _ in range(n):
        eng.step(st, ctl)
    assert np.array_equal(st.q, whole.final.q) and np.array_equal(st.c, whole.final.c)
    assert st.t == whole.final.t and st.n_steps == whole.final.n_steps == n


def test_records_hold_the_engines_own_evaluation(neural_walker):
    eng, ctl = neural_walker
    res = simulate(eng, ctl, 0.3)
    st = res.final
    # re-evaluate the record at the final state (the last record is at the end)
    ev = eng.evaluate(st.t, st.q, st.qd, st.c, st.latch, ctl)
    np.testing.assert_array_equal(res.F_g[-1], ev["F_g"])
    np.testing.assert_array_equal(res.T_a[-1], ev["T_a"])
    np.testing.assert_array_equal(res.extra["du"][-1], ev["dc"][:14])
    assert res.t[-1] == st.t


def test_mujoco_contact_applies_only_the_active_torques(held_cfg):
    """With MuJoCo's own contact its limits and damping act inside mj_step: the motors
    carry T_a alone (adding the T_p read back from MuJoCo would count them twice)."""
    from taga_mj.model.torques import ZeroTorques
    eng = make_engine(held_cfg, "mujoco", mode="native", contact="mujoco")
    res = simulate(eng, ZeroTorques(), 0.05, record_dt=eng.dt, stop_on_fall=False)
    assert np.abs(res.T_p).max() > 1.0          # MuJoCo's limit/damping torques are there
    assert np.array_equal(eng.data.ctrl, np.zeros(7))


@pytest.mark.parametrize("contact,joints", [("paper", "paper"), ("mujoco", "mujoco"),
                                            ("paper", "mujoco"), ("mujoco", "paper")])
def test_contact_and_joints_are_chosen_apart(held_cfg, contact, joints):
    """The diagnosis mixes: each half's MuJoCo mechanism is on exactly when chosen, and
    the other half's forces come from eq. 11 / eq. 12."""
    import mujoco
    from taga_mj.model.torques import ZeroTorques
    eng = make_engine(held_cfg, "mujoco", mode="native", contact=contact, joints=joints)
    off = eng.model.opt.disableflags
    D = mujoco.mjtDisableBit
    assert bool(off & D.mjDSBL_CONTACT) == (contact == "paper")
    assert bool(off & D.mjDSBL_LIMIT) == bool(off & D.mjDSBL_DAMPER) == (joints == "paper")
    res = simulate(eng, ZeroTorques(), 0.3, record_dt=eng.dt, stop_on_fall=False)
    assert res.F_g[:, :, 1].sum(axis=1).max() > 100.0        # the ground carries the body
    assert np.abs(res.T_p).max() > 0.1                        # the joints resist
    # motors carry eq. 12's torques exactly when MuJoCo does not apply its own
    assert np.array_equal(eng.data.ctrl, np.zeros(7)) == (joints == "mujoco")


def test_mujoco_contact_still_marks_touchdowns(default_held_cfg):
    """With MuJoCo's contact the latches carry no force but still time the gait events
    (heel and toe touchdown and lift-off), as on the paper's contact."""
    cfg = default_held_cfg
    res = simulate(make_engine(cfg, contact="mujoco"), NeuralController(cfg), 1.2)
    ev = res.contact_events
    assert len(ev) >= 4
    assert set(ev[:, 2]) == {0.0, 1.0}          # touchdowns and lift-offs


def test_events_are_complete_across_a_full_buffer(default_cfg):
    """The loop returns to Python when its event buffer has no room for a step's events
    and goes on: a tiny buffer gives the same events and the same run as a large one."""
    from taga_mj.sim.simulate import Runner
    cfg = default_cfg
    eng = make_engine(cfg)
    out = []
    for rows in (256, 5):
        ctl = NeuralController(cfg)
        st = eng.initial(ctl)
        r = Runner(eng, ctl)
        r._ev = np.zeros((rows, 3))
        events: list = []
        r.advance(st, 8000, events=events)
        out.append((np.array(events), st))
    (ev_a, st_a), (ev_b, st_b) = out
    assert len(ev_a) > 10
    assert np.array_equal(ev_a, ev_b) and np.array_equal(st_a.q, st_b.q)


def test_the_record_and_event_layouts_name_every_column_once():
    """The loop's packed rows: the column constants are the layouts' starts, the fields
    tile the row without gaps, and a row written by write_record reads back by name."""
    from taga_mj.sim import loop as L
    from taga_mj.layout import Layout
    for lay in (L.RECORD, L.EVENT):
        stops = [lay.start[n] for n in lay.names[1:]] + [lay.width]
        assert [lay.stop[n] for n in lay.names] == stops
    assert (L.R_Q, L.R_QD, L.R_TM, L.N_COLS) == (1, 1 + L.N_Q, L.N_COLS - 20, L.RECORD.width)
    assert (L.EV_Q, L.EV_C) == (11, 11 + 2 * L.N_Q)
    rows = np.arange(3 * L.N_COLS, dtype=float).reshape(3, L.N_COLS)
    F_g = L.RECORD.read(rows, "F_g")
    assert F_g.shape == (3, 4, 2) and F_g[1, 0, 1] == rows[1, L.R_FG + 1]
    assert L.RECORD.view(rows, "t").shape == (3,)
    with pytest.raises(ValueError, match="twice"):
        Layout((("a", ()), ("a", (2,))))
