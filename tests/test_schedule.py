"""Perturbations as data (taga_mj.sim.schedule): pulses carry their impulse on both engines,
a u0 time course and a parameter change act exactly like the configuration value,
periodic inputs enter eq. 8 where they should, bad entries are refused by name."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.neural.controller import NeuralController
from taga_mj.model.torques import ZeroTorques
from taga_mj.sim.engines.factory import make_engine
from taga_mj.model.neural.rhythm import NEURONS
from taga_mj.errors import ConfigError
from taga_mj.config.load import load_config
from taga_mj.config.params import apply_overrides
from taga_mj.sim.schedule import ParameterChange, PeriodicInput, Pulse, Schedule, compile_schedule
from taga_mj.sim.simulate import load_state, save_state, simulate

FREE = dict(gravity=False, ground=False, passive=False)
ENGINES = [("reference", {}), ("mujoco", {"mode": "coupled"}),
           ("mujoco", {"mode": "native", "integrator": "rk4"})]


def _momenta(q, qd, geom):
    """Total linear momentum (x, y) and clockwise angular momentum about the COG."""
    m, I = geom.mass, geom.inertia
    x, y, vx, vy, w = q[B.X], q[B.Y], qd[B.X], qd[B.Y], qd[B.TH]
    xc, yc = m @ x / m.sum(), m @ y / m.sum()
    L = float(I @ w + m @ ((y - yc) * vx - (x - xc) * vy))   # clockwise positive (reading angles)
    return float(m @ vx), float(m @ vy), L


@pytest.mark.parametrize("engine,opts", ENGINES)
def test_a_pulse_changes_the_momenta_by_its_impulse(cfg, engine, opts):
    """Free flight, no gravity, torques or ground: a 0.1 s pulse of (F_x, F_y, M) on the
    HAT changes the linear momentum by F dt and the angular momentum about the COG by
    M dt plus the moment of F about the COG, integrated."""
    eng = make_engine(cfg, engine, **opts, **FREE)
    geom = eng.geom
    fx, fy, M = 40.0, -25.0, 6.0
    sched = Schedule(pulses=(Pulse("hat", 0.05, 0.15, fx, fy, M),))
    res = simulate(eng, ZeroTorques(), 0.25, record_dt=eng.dt, schedule=sched,
                   stop_on_fall=False)
    p0 = np.array(_momenta(res.q[0], res.qd[0], geom))
    p1 = np.array(_momenta(res.q[-1], res.qd[-1], geom))
    assert p1[0] - p0[0] == pytest.approx(fx * 0.1, rel=1e-9)
    assert p1[1] - p0[1] == pytest.approx(fy * 0.1, rel=1e-9)
    # angular impulse: M dt + integral of the force's clockwise moment about the COG,
    # r_y F_x - r_x F_y with r from the COG to the HAT's centre (trapezoid over the steps)
    t = res.t
    on = (t >= 0.05 - 1e-12) & (t < 0.15 - 1e-12)
    m = geom.mass
    xc, yc = res.q[:, B.X] @ m / m.sum(), res.q[:, B.Y] @ m / m.sum()
    rx, ry = res.q[:, B.HAT] - xc, res.q[:, B.N_SEG + B.HAT] - yc
    mom = np.where(on, ry * fx - rx * fy + M, 0.0)
    # the step holds the force from its start: left Riemann sum for native, the RK4
    # stages see it at their own times (also a left sum to O(dt^2))
    expected = float(np.sum(mom[:-1]) * eng.dt)
    assert p1[2] - p0[2] == pytest.approx(expected, rel=1e-3)
    assert abs(p1[2] - p0[2]) > 0.5                       # the pulse did something


def test_u0_course_and_parameter_change_equal_the_configuration_value():
    cfg = load_config("default")
    eng = make_engine(cfg)
    base_u0 = apply_overrides(cfg, {"oscillator.u0": 6.3})
    a = simulate(make_engine(base_u0), NeuralController(base_u0), 0.3)
    b = simulate(eng, NeuralController(cfg), 0.3, schedule=Schedule(u0=((0.0, 6.3),)))
    c = simulate(eng, NeuralController(cfg), 0.3,
                 schedule=Schedule(changes=(ParameterChange(0.0, "oscillator.u0", 6.3),)))
    # the change also holds across the loop's returns to Python (progress chunks)
    d = simulate(eng, NeuralController(cfg), 0.3, progress=lambda line: None,
                 progress_every=0.05,
                 schedule=Schedule(changes=(ParameterChange(0.0, "oscillator.u0", 6.3),)))
    for r in (b, c, d):
        assert np.array_equal(a.q, r.q) and np.array_equal(a.c, r.c)
    # a change of a derived parameter (the mutual inhibition within each oscillator)
    q6 = apply_overrides(cfg, {"oscillator.w_flex_ext": -2.2})
    d = simulate(make_engine(q6), NeuralController(q6), 0.3)
    e = simulate(eng, NeuralController(cfg), 0.3,
                 schedule=Schedule(changes=(ParameterChange(0.0, "oscillator.w_flex_ext", -2.2),)))
    assert np.array_equal(d.q, e.q) and np.array_equal(d.c, e.c)


def test_a_later_change_leaves_the_run_before_it_alone():
    cfg = load_config("default")
    eng = make_engine(cfg)
    base = simulate(eng, NeuralController(cfg), 0.4)
    late = simulate(eng, NeuralController(cfg), 0.4,
                    schedule=Schedule(changes=(ParameterChange(0.2, "sensory.q6", 1.0),)))
    k = int(round(0.2 / cfg.sim.record_dt))
    assert np.array_equal(base.q[:k + 1], late.q[:k + 1])
    assert not np.array_equal(base.q[-1], late.q[-1])


def test_periodic_input_enters_eq8_of_its_neurons_only():
    cfg = load_config("default")
    eng = make_engine(cfg)
    A, f, ph = 0.7, 1.3, 0.4
    names = ("hip_flex_r", "hip_ext_l")
    base = simulate(eng, NeuralController(cfg), 0.2, record_dt=eng.dt)
    # on from the start: at t = 0 the states agree and du differs by A sin(phase) / tau
    pert = simulate(eng, NeuralController(cfg), 0.2, record_dt=eng.dt,
                    schedule=Schedule(periodic=(PeriodicInput(names, A, f, ph),)))
    tau = NeuralController(cfg).tau
    expect = np.zeros(14)
    for n in names:
        i = NEURONS.index(n)
        expect[i] = A * math.sin(ph) / tau[i]
    np.testing.assert_allclose(pert.extra["du"][0] - base.extra["du"][0], expect,
                               rtol=1e-12, atol=1e-12)
    # switched on at t0: the neural state is untouched before it, and not after it
    t0 = 0.1
    late = simulate(eng, NeuralController(cfg), 0.2, record_dt=eng.dt,
                    schedule=Schedule(periodic=(PeriodicInput(names, A, f, ph, t_on=t0),)))
    k = int(round(t0 / eng.dt))
    assert np.array_equal(base.c[:k], late.c[:k]) and np.array_equal(base.q[:k + 1], late.q[:k + 1])
    assert not np.array_equal(base.c[k + 1], late.c[k + 1])


@pytest.mark.parametrize("sched,phrase", [
    (Schedule(pulses=(Pulse("head", 0.0, 1.0, 1.0),)), "segment 'head'"),
    (Schedule(pulses=(Pulse("hat", 1.0, 1.0, 1.0),)), "t_off"),
    (Schedule(u0=((1.0, 6.0), (0.5, 6.0))), "increase"),
    (Schedule(periodic=(PeriodicInput(("hip_r",), 1.0, 1.0),)), "neuron 'hip_r'"),
    (Schedule(changes=(ParameterChange(0.0, "body.m_H", 40.0),)), "can change"),
    (Schedule(changes=(ParameterChange(0.0, "sensory.q9", 1.0),)), "unknown field"),
    (Schedule(changes=(ParameterChange(0.0, "ground.k_g", -1.0),)), "out of range"),
])
def test_bad_entries_are_refused_by_name(sched, phrase):
    with pytest.raises(ConfigError, match=phrase):
        compile_schedule(sched)


def test_an_empty_schedule_is_the_plain_run(cfg):
    eng = make_engine(cfg)
    a = simulate(eng, NeuralController(cfg), 0.2)
    b = simulate(eng, NeuralController(cfg), 0.2, schedule=Schedule())
    assert np.array_equal(a.q, b.q)
    assert dataclasses.replace(Schedule(), u0=()).empty


def test_a_run_resumed_after_a_change_goes_on_with_it(tmp_path):
    # the parameters a run changed travel in its state (SimState.changes): resumed from
    # the state, without the schedule, it goes on as the run that made the change
    cfg = load_config("default")
    eng = make_engine(cfg)
    sched = Schedule(changes=(ParameterChange(0.1, "oscillator.u0", 6.3),))
    whole = simulate(eng, NeuralController(cfg), 0.4, schedule=sched)
    first = simulate(eng, NeuralController(cfg), 0.2, schedule=sched)
    st = first.final
    assert st.changes.shape == (1, 2) and st.changes[0, 1] == 6.3
    save_state(tmp_path / "state.npz", st)
    back = load_state(tmp_path / "state.npz")
    assert np.array_equal(back.changes, st.changes)
    rest = simulate(eng, NeuralController(cfg), 0.2, state=back)
    assert np.array_equal(rest.q[-1], whole.q[-1]) and np.array_equal(rest.c[-1], whole.c[-1])
    plain = dataclasses.replace(back, changes=np.zeros((0, 2)))
    other = simulate(eng, NeuralController(cfg), 0.2, state=plain)
    assert not np.array_equal(other.q[-1], whole.q[-1])
