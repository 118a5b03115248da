"""The error-controlled step (taga_mj.sim.adaptive, ``sim.step = "adaptive"``): the
Bogacki-Shampine pair's order conditions, its error estimate on an analytic case, the
walk's convergence to the fine fixed step as the tolerance tightens, records on the
run's grid, a chunked run the same to the bit, scheduled times landed on exactly, and
the settings refused where they mean nothing."""

from __future__ import annotations

import numpy as np
import pytest

from taga_mj.config.load import load_config
from taga_mj.errors import ConfigError
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim import adaptive, loop
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.schedule import Pulse, Schedule
from taga_mj.sim.simulate import Runner, simulate

ADAPTIVE = ("sim.step=adaptive",)


def _walk(sets=(), duration=3.0, engine="coupled", schedule=None):
    sch = Scheme(engine="reference") if engine == "reference" else Scheme(mode="coupled")
    cfg = sch.configure(load_config("default", list(sets)))
    return simulate(sch.make_engine(cfg), NeuralController(cfg), duration, schedule=schedule)


# -- the pair --------------------------------------------------------------------------

def test_bogacki_shampine_pair_is_third_order_with_a_second_order_estimate():
    A = np.zeros((4, 4))
    A[:, :3] = loop.BS3_A
    c = A.sum(axis=1)
    np.testing.assert_allclose(c, loop.STAGE_C[loop.BS3], atol=1e-15)
    b = A[3]                                  # first same as last: a_4j = b_j
    b_hat = b - loop.BS3_E
    for got, want in [(b.sum(), 1.0), (b @ c, 1 / 2), (b @ c**2, 1 / 3), (b @ A @ c, 1 / 6),
                      (b_hat.sum(), 1.0), (b_hat @ c, 1 / 2)]:
        assert got == pytest.approx(want, abs=1e-15)
    # the embedded method is second order only: its third-order condition fails
    assert b_hat @ c**2 != pytest.approx(1 / 3, abs=1e-3)


def test_step_error_estimates_the_local_error_of_y_prime_equals_y():
    """For y' = y the pair's stages are known in closed form; the estimate is the
    difference of the two methods' steps, of order h^3."""
    h, y0 = 0.1, np.array([1.0])
    k = np.zeros((4, 1))
    for s in range(4):
        k[s] = y0 + h * (loop.BS3_A[s] @ k[:3]) if s else y0
    y1 = y0 + h * (loop.BS3_A[3] @ k[:3])
    b_hat = loop.BS3_A[3].tolist() + [0.0] - loop.BS3_E
    y1_hat = y0 + h * (b_hat @ k)
    err = loop.step_error(y0, y1, k, h, 0.0, 1.0)            # atol 1: the plain error
    assert err == pytest.approx(abs(y1 - y1_hat)[0], rel=1e-12)
    assert abs(y1[0] - np.exp(h)) < 1e-5 < err               # third order, the estimate second
    k2 = k.copy()
    k2[0, 0] = np.nan
    assert loop.step_error(y0, y1, k2, h, 1e-6, 1e-8) == np.inf


# -- the walk --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fine():
    """The default walked 3 s on the fixed step at 0.0625 ms."""
    return _walk(["sim.dt=0.0000625"])


@pytest.mark.parametrize("rtol,atol,bound", [(1e-4, 1e-6, 2e-4), (1e-6, 1e-8, 2e-6)])
def test_adaptive_walk_converges_to_the_fine_fixed_step(fine, rtol, atol, bound):
    """The largest difference of q over 3 s from the fine fixed step scales with the
    tolerance (measured: 8.6e-5 at 1e-4, 4.6e-7 at 1e-6; the fixed 0.25 ms step's is
    2.6e-5); the records are on the same grid and the same contact events happen."""
    res = _walk([*ADAPTIVE, f"sim.rtol={rtol}", f"sim.atol={atol}"])
    assert res.success
    np.testing.assert_array_equal(res.t, fine.t)
    assert len(res.contact_events) == len(fine.contact_events)
    np.testing.assert_array_equal(res.contact_events[:, 1:], fine.contact_events[:, 1:])
    assert np.abs(res.contact_events[:, 0] - fine.contact_events[:, 0]).max() < 1e-4
    err = np.abs(res.q - fine.q).max()
    assert err < bound
    assert err > bound / 1000                # not the fixed step in disguise


def test_adaptive_steps_are_longer_than_the_fixed_step_and_stop_at_switches():
    cfg = load_config("default", [*ADAPTIVE, "sim.rtol=1e-4", "sim.atol=1e-6"])
    sch = Scheme(mode="coupled")
    eng = sch.make_engine(cfg)
    ctl = NeuralController(cfg)
    r = Runner(eng, ctl)
    st = eng.initial(ctl)
    n = int(round(2.0 / eng.dt))
    r.advance(st, n, every=20)
    accepted, rejected, at_min = r.scratch.ad_stats
    assert at_min == 0
    assert accepted < n                      # fewer steps than the fixed step's
    assert rejected < accepted / 4
    assert r.scratch.stats[0] > 100          # switches located (each a step's end)
    assert st.t == pytest.approx(2.0, abs=1e-12)


def test_a_chunked_adaptive_run_is_the_same_to_the_bit():
    cfg = load_config("default", list(ADAPTIVE))
    eng = Scheme(mode="coupled").make_engine(cfg)
    ctl = NeuralController(cfg)
    n = int(round(1.0 / eng.dt))
    ends = []
    for parts in (1, 4):
        r = Runner(eng, ctl)
        st = eng.initial(ctl)
        for _ in range(parts):
            r.advance(st, n // parts, every=20)
        ends.append(np.concatenate([st.q, st.qd, st.c, [st.t]]))
    np.testing.assert_array_equal(ends[0], ends[1])


def test_adaptive_lands_on_a_pulse_and_agrees_with_the_fixed_step():
    push = Schedule(pulses=(Pulse("hat", 1.0037, 1.1037, fx=60.0),))
    a = _walk([*ADAPTIVE, "sim.rtol=1e-6", "sim.atol=1e-8"], 2.0, schedule=push)
    f = _walk(["sim.dt=0.0000625"], 2.0, schedule=push)
    free = _walk([*ADAPTIVE, "sim.rtol=1e-6", "sim.atol=1e-8"], 2.0)
    assert a.success and f.success
    assert np.abs(a.q - f.q).max() < 1e-5
    assert np.abs(a.q - free.q).max() > 1e-3          # the push acted


def test_reference_engine_on_the_adaptive_step():
    res = _walk([*ADAPTIVE, "sim.rtol=1e-5", "sim.atol=1e-7"], 2.0, engine="reference")
    fixed = _walk([], 2.0, engine="reference")
    assert res.success
    assert np.abs(res.q - fixed.q).max() < 1e-4


# -- refusals --------------------------------------------------------------------------

@pytest.mark.parametrize("scheme,sets,words", [
    (Scheme(mode="native"), (), "native scheme"),
    (Scheme(mode="coupled", switching="held"), (), "sim.switching = 'located'"),
    (Scheme(mode="coupled", rk="gill"), (), "sim.rk = 'gill'"),
])
def test_adaptive_refused_where_it_means_nothing(scheme, sets, words):
    cfg = load_config("default", [*ADAPTIVE, *sets])
    with pytest.raises(ConfigError, match=words):
        Runner(scheme.make_engine(cfg), NeuralController(cfg))


def test_tolerances_are_checked_with_their_range():
    with pytest.raises(ConfigError, match="sim.rtol"):
        load_config("default", ["sim.rtol=0"])
    with pytest.raises(ConfigError, match="sim.step"):
        load_config("default", ["sim.step=variable"])


def test_scheme_carries_the_step():
    s = Scheme(mode="coupled", step="adaptive")
    assert "sim.step=adaptive" in s.sets()
    assert Scheme.from_dict(s.as_dict()) == s
    assert s.configure(load_config("default")).sim.step == "adaptive"
    assert "adaptive step" in s.words()
    with pytest.raises(ConfigError, match="step"):
        Scheme(step="variable")


def test_controller_constants():
    assert adaptive.SHRINK_MAX < 1 < adaptive.GROW_MAX
    assert adaptive.EXPONENT == pytest.approx(1 / 3)


def test_an_experiment_file_and_a_sweep_task_carry_the_step():
    """The step is one of the scheme's keys: an experiment's [engine] table and a sweep's
    [task] give it, and the configuration the runs get says it."""
    from taga_mj.studies import experiment as E
    from taga_mj.studies.sweep import WalkTask

    exp = E.from_dict({"name": "t", "duration": 6.0, "engine": {"mode": "coupled",
                                                                 "step": "adaptive"}})
    assert exp.scheme.step == "adaptive"
    assert exp.configuration().sim.step == "adaptive"
    with pytest.raises(ConfigError, match="engine.step"):
        E.from_dict({"name": "t", "duration": 6.0, "engine": {"step": "variable"}})
    task = WalkTask.from_table({"config": "default", "duration": 1.0, "mode": "coupled",
                                "step": "adaptive"})
    assert task.scheme.step == "adaptive" and task.base().sim.step == "adaptive"


def test_a_result_says_how_it_was_stepped():
    """SimResult.steps (metrics.json's "steps"): the fixed step's count is the grid's; the
    adaptive step's its own, with the mean step over the run; runs joined add up."""
    from taga_mj.sim.simulate import concatenate

    f = _walk([], 0.5)
    assert (f.steps["step"], f.steps["taken"], f.steps["rejected"]) == ("fixed", 2000, 0)
    assert f.steps["mean_s"] == pytest.approx(0.00025) and f.steps["located"] > 0
    cfg = load_config("default", [*ADAPTIVE, "sim.rtol=1e-4", "sim.atol=1e-6"])
    eng = Scheme(mode="coupled").make_engine(cfg)
    ctl = NeuralController(cfg)
    a = simulate(eng, ctl, 0.5)
    b = simulate(eng, ctl, 0.5, state=a.final)
    assert a.steps["step"] == "adaptive" and 0 < a.steps["taken"] < 2000
    assert a.steps["mean_s"] == pytest.approx(0.5 / a.steps["taken"])
    both = concatenate([a, b]).steps
    assert both["taken"] == a.steps["taken"] + b.steps["taken"]
    assert both["mean_s"] == pytest.approx(1.0 / both["taken"])
