"""Located switching (taga_mj.sim.switching, loop.step_located) and the Runge-Kutta-Gill
method (loop.GILL_A, GILL_B): the tableau's order conditions, the switching
functions' regions and breakpoints, the kinks of eq. 12 where limit_arguments puts
them, touchdowns located to the same instant at any step, fourth-order convergence
once the switches are located, and the settings refused where they mean nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taga_mj.sim import loop
from taga_mj.sim import switching as SW
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import Scheme, make_engine
from taga_mj.errors import ConfigError
from taga_mj.config.load import load_config
from taga_mj.config.packing import pack_group
from taga_mj.model.body.passive import limit_arguments, passive_torques
from taga_mj.sim.simulate import simulate


def _cfg(*sets):
    return load_config("default", list(sets))


# -- the Gill tableau ------------------------------------------------------------------

def test_gill_tableau_is_fourth_order():
    A = np.zeros((4, 4))
    A[:, :3] = loop.GILL_A
    b = loop.GILL_B
    c = A.sum(axis=1)
    np.testing.assert_allclose(c, [0.0, 0.5, 0.5, 1.0], atol=1e-15)
    conditions = [(b.sum(), 1.0), (b @ c, 1 / 2), (b @ c**2, 1 / 3), (b @ A @ c, 1 / 6),
                  (b @ c**3, 1 / 4), (b @ (c * (A @ c)), 1 / 8), (b @ A @ c**2, 1 / 12),
                  (b @ A @ A @ c, 1 / 24)]
    for got, want in conditions:
        assert got == pytest.approx(want, abs=1e-15)
    # not classical RK4: a_31 and a_42 differ from zero
    assert loop.GILL_A[2, 0] != 0.0 and loop.GILL_A[3, 1] != 0.0


# -- regions, breakpoints, the earliest crossing -----------------------------------------

@pytest.mark.parametrize("kind, g, want", [
    (SW.ZERO, -1e-12, 0), (SW.ZERO, 0.0, 0), (SW.ZERO, 1e-12, 1),
    (SW.RAMPED, -0.1, 0), (SW.RAMPED, 0.005, 1), (SW.RAMPED, 0.02, 2),
    (SW.SYMMETRIC, -0.02, 0), (SW.SYMMETRIC, -0.005, 1), (SW.SYMMETRIC, 0.005, 2),
    (SW.SYMMETRIC, 0.02, 3), (SW.ZERO, math.nan, -1)])
def test_region(kind, g, want):
    assert SW.region(g, kind) == want


@pytest.mark.parametrize("kind, a, b, want", [
    (SW.RAMPED, -0.1, 0.02, 0.0), (SW.RAMPED, 0.005, 0.02, 0.01), (SW.RAMPED, 0.02, -0.1, 0.01),
    (SW.SYMMETRIC, -0.02, 0.02, -0.01), (SW.SYMMETRIC, 0.02, -0.02, 0.01),
    (SW.SYMMETRIC, 0.005, -0.005, 0.0)])
def test_crossed_breakpoint_is_the_first_on_the_way(kind, a, b, want):
    assert SW.crossed_breakpoint(a, b, kind) == want


def test_earliest_change_by_interpolation():
    a = np.full(SW.N_SWITCH, -1.0)
    b = a.copy()
    b[SW.NEURON_U + 3] = 1.0              # crosses 0 half way
    b[SW.NEURON_U + 5] = 3.0              # crosses at a quarter
    j, f = SW.earliest_change(a, b)
    assert (j, f) == (SW.NEURON_U + 5, 0.25)
    assert SW.earliest_change(a, a.copy())[0] == -1


def test_limit_arguments_are_where_eq12_kinks():
    """The one-sided derivatives of each eq. 12 torque differ only where one of its
    two arguments is zero."""
    cfg = _cfg()
    pp = pack_group(cfg.passive)
    rng = np.random.default_rng(3)
    theta = np.full(8, math.pi / 2) + rng.normal(0, 0.05, 8)
    dtheta = rng.normal(0, 1.0, 8)
    args = np.empty(14)
    for j in range(7):
        for side in (0, 1):
            # move the lower segment of joint j until argument 2 j + side is zero
            lower = int(loop.B.JOINT_SEGMENTS[j][2])
            limit_arguments(theta, pp, args)
            g = args[2 * j + side]
            th = theta.copy()
            # d = theta_a - theta_b; argument = +-d + const: shift theta_b by +-g
            th[lower] += g if side == 0 else -g
            limit_arguments(th, pp, args)
            assert abs(args[2 * j + side]) < 1e-12
            e = 1e-7
            T = np.empty((3, 7))
            for k, dx in enumerate((-e, 0.0, e)):
                t2 = th.copy()
                t2[lower] -= dx
                passive_torques(t2, dtheta, pp, T[k])
            left, right = (T[1] - T[0]) / e, (T[2] - T[1]) / e
            assert abs(left[j] - right[j]) > 1.0          # a kink of joint j's torque


# -- the settings ------------------------------------------------------------------------

def test_gill_refused_on_native():
    with pytest.raises(ConfigError, match="sim.rk"):
        make_engine(_cfg("sim.rk=gill"), "mujoco", mode="native")


def test_located_on_mujoco_contact_needs_the_coupled_scheme():
    # mj_step cannot be split at a crossing; the coupled scheme's stages can
    cfg = load_config("mujoco", ["sim.switching=located"])
    with pytest.raises(ConfigError, match="located"):
        make_engine(cfg, "mujoco", mode="native", contact="mujoco")
    assert make_engine(cfg, "mujoco", contact="mujoco").mode == "coupled"


def test_timestep_view_writes_the_model():
    e = make_engine(_cfg(), "mujoco")
    v = e.timestep_view
    v[0] = 1e-4
    assert e.model.opt.timestep == 1e-4
    v[0] = e.dt
    assert e.model.opt.timestep == e.dt


# -- located switching in the loop -------------------------------------------------------

def _touchdowns(cfg, engine="reference", mode="native", duration=0.6):
    e = make_engine(cfg, engine, mode=mode)
    r = simulate(e, NeuralController(cfg), duration, record_dt=0.005, stop_on_fall=False)
    ev = r.contact_events
    return r, ev[ev[:, 2] == 1.0, 0]


@pytest.mark.parametrize("engine, mode", [("reference", "native"), ("mujoco", "coupled"),
                                          ("mujoco", "native")])
def test_touchdown_located_at_any_step(engine, mode):
    """Located: the first touchdowns happen at the same instant (to 1e-6 s; native, which
    holds its forces over each part of a step and stays first order, to 5e-4 s) at 0.25
    and 0.125 ms, off the step grid; held: on the step grid."""
    times = {}
    for dt in (0.00025, 0.000125):
        cfg = _cfg("sim.switching=located", f"sim.dt={dt}")
        _, times[dt] = _touchdowns(cfg, engine, mode)
    a, b = times[0.00025], times[0.000125]
    assert len(a) >= 1 and len(a) == len(b)
    # not on the grid
    assert np.max(np.abs(a / 0.00025 - np.round(a / 0.00025))) > 1e-3
    tol = 1e-6 if mode != "native" else 5e-4     # native holds the forces over a step
    np.testing.assert_allclose(a, b, atol=tol)
    _, held = _touchdowns(_cfg("sim.switching=held"), engine, mode)
    np.testing.assert_allclose(held / 0.00025, np.round(held / 0.00025), atol=1e-6)


def _final(cfg, engine, mode, duration):
    e = make_engine(cfg, engine, mode=mode)
    r = simulate(e, NeuralController(cfg), duration, record_dt=0.01, stop_on_fall=False)
    return np.concatenate([r.final.q, r.final.qd, r.final.c])


def _errors(mode, rk, dts, ref_dt, duration=0.6):
    sets = [f"sim.switching={mode}", f"sim.rk={rk}"]
    ref = _final(_cfg(*sets, f"sim.dt={ref_dt}"), "reference", "native", duration)
    return [float(np.max(np.abs(_final(_cfg(*sets, f"sim.dt={dt}"), "reference", "native",
                                       duration) - ref))) for dt in dts]


@pytest.mark.parametrize("rk", ["classic", "gill"])
def test_located_converges(rk):
    """0.6 s from list K on the reference engine (two touchdowns, lift-offs, the f(u)
    kinks, knee limits): with located switches the error against 1/256 ms falls by more
    than 8x from 1/32 to 1/64 ms (measured 13.8x, both tableaus). Coarser steps are not
    yet in RK4's asymptotic range: the stiff ground mode of a foot, about 3000 1/s, and
    the left toe's lift-off at 0.316 s, where s_lon = 1(F_gy2 + F_gy4) falls from 1 to 0
    in about 44 us (F_gy4 from 0.01 N to 0) and switches off 54 N m of ankle torque and
    the stance hip's p_i3 = 8000 impedance: 2.1e-7 at 1/16 ms, 1.3e-7 at 1/32 ms, 9.1e-9
    at 1/64 ms. Held, the error is 2.9e-3 at 1/32 ms and 5.2e-4 at 1/64 ms (first order,
    and 5e4 times the located one)."""
    dts = (0.00003125, 0.000015625)
    ref_dt = 0.00000390625
    loc = _errors("located", rk, dts, ref_dt)
    assert loc[0] / loc[1] > 8, loc
    assert loc[1] < 1e-7, loc
    if rk == "classic":
        held = _errors("held", rk, dts, ref_dt)
        assert held[1] > 1e3 * loc[1] and held[0] / held[1] < 8, (held, loc)


def test_switching_reaches_the_command_line_and_tuning():
    from taga_mj import cli
    from taga_mj.studies.tune import TuneTask
    args = type("A", (), {"config": None, "set": ["sim.dt=0.000125"], "switching": "located",
                          "rk": "gill"})()
    cfg = cli._config(args)
    assert (cfg.sim.switching, cfg.sim.rk, cfg.sim.dt) == ("located", "gill", 0.000125)
    assert TuneTask("paper").scheme.switching == "located"          # the candidates' default
    assert TuneTask("paper", scheme=Scheme(switching="held")).scheme.switching == "held"
    with pytest.raises(ConfigError, match="switching"):
        TuneTask("paper", scheme=Scheme(switching="sampled"))
    with pytest.raises(ConfigError, match="sim.switching"):
        load_config("default", ["sim.switching=sampled"])


def test_located_latches_a_free_point_found_below_the_ground():
    """A state set from outside with a free point below the ground (a restart, a Poincare
    section) is latched at the first step, as held switching latches it after the step."""
    cfg = _cfg("sim.switching=located")
    e = make_engine(cfg, "reference")
    ctl = NeuralController(cfg)
    st = e.initial(ctl)
    below = st.latch.engaged.copy()
    assert below.any()
    st.latch.engaged[:] = False
    r = simulate(e, ctl, 2 * e.dt, state=st, record_dt=e.dt, stop_on_fall=False)
    ev = r.contact_events
    latched = sorted(int(k) for k in ev[(ev[:, 2] == 1.0) & (ev[:, 0] == 0.0), 1])
    assert latched == sorted(np.flatnonzero(below).tolist())


@pytest.mark.parametrize("switching", ["located", "held"])
def test_event_rows_hold_the_state_of_each_latch_change(switching):
    """Each latch change's event row (loop.EV_*) holds the state there: located, a
    touchdown's point is on the ground to within TOL_T of its crossing (|height| below
    1e-9 m) and latched at its own x; held, the state at the end of the step, one of
    the run's own step-end states."""
    from taga_mj.model.body import segments as B
    from taga_mj.sim.engines.common import initial_state
    from taga_mj.model.body.ground import Terrain
    from taga_mj.sim.simulate import Runner
    cfg = _cfg(f"sim.switching={switching}")
    eng = make_engine(cfg, mode="coupled")
    runner = Runner(eng, NeuralController(cfg))
    st = initial_state(eng, runner.controller)
    rows: list = []
    events: list = []
    runner.advance(st, 2400, events=events, event_rows=rows)      # 0.6 s
    assert len(rows) == len(events) >= 2
    terrain = Terrain(cfg.ground)
    for r, e in zip(rows, events):
        assert tuple(r[:3]) == e
        k = int(r[loop.EV_POINT])
        q, qd = r[loop.EV_Q:loop.EV_QD], r[loop.EV_QD:loop.EV_C]
        pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
        engaged = r[loop.EV_ENGAGED:loop.EV_REST]
        assert engaged[k] == r[loop.EV_ON]
        if r[loop.EV_ON] == 1.0:
            h = pos[k, 1] - terrain(pos[k, 0])
            assert r[loop.EV_REST + k] == pytest.approx(pos[k, 0], abs=1e-12 if
                                                        switching == "located" else 1e-3)
            if switching == "located":
                assert abs(h) < 1e-9, h
            else:
                assert r[loop.EV_T] / cfg.sim.dt == pytest.approx(round(r[loop.EV_T] /
                                                                        cfg.sim.dt), abs=1e-6)
