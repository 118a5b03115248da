"""The initiation measures (taga_mj/studies/initiation.py, issue 19 item 2) and the
experiment file's ``measure`` key. The shipped protocol's golden run is a slow test in
tests/test_standing.py."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from taga_mj.config.load import load_config
from taga_mj.errors import ConfigError
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.simulate import simulate
from taga_mj.studies import experiment as E
from taga_mj.studies import initiation as I
from taga_mj.analysis.gait import right_heel_strikes


def test_the_shipped_initiation_is_a_start_from_standing_that_asks_for_its_measures():
    exp = E.load("initiation")
    assert exp.start == "standing" and exp.measure == "initiation"
    assert exp.sets["oscillator.u0"] == 0.0 and exp.u0[-1][1] == 6.0   # to the default's u0
    assert not exp.pushes                                  # descending commands only


@pytest.mark.parametrize("data, match", [
    ({"measure": "walking"}, "measure = 'walking'; allowed: initiation, stop, initiation"),
    ({"measure": "initiation+stop"}, 'needs start.from = "standing"'),
    ({"stop_at": 0.5}, "stop_at = 0.5 s needs a measure with a stop"),
    ({"measure": "stop", "stop_at": 2.0}, "within the duration"),
    ({"measure": "initiation"}, 'needs start.from = "standing"'),
    ({"measure": 3}, "measure"),
    ({"start": {"cog_ahead": 0.01}}, 'start.cog_ahead: given without from = "standing"'),
    ({"start": {"from": "standing", "cog_ahead": 0.2}}, r"must be within \+-0.05 m"),
])
def test_a_bad_measure_is_refused_naming_the_key(data, match):
    with pytest.raises(ConfigError, match=match):
        E.from_dict({"name": "x", "duration": 1.0, **data})


def test_a_standing_start_leans_by_its_cog_ahead():
    """start.cog_ahead moves the standing posture (and the posture term's set angle with
    it, studies/standing.standing_config): a lean back plantarflexes the ankle's set angle
    (d = theta_shank - theta_foot, eq. 12, smaller)."""
    base = {"name": "x", "duration": 1.0, "set": {"posture.k_ankle": 1000.0}}
    a = E.from_dict({**base, "start": {"from": "standing"}})
    b = E.from_dict({**base, "start": {"from": "standing", "cog_ahead": -0.02}})
    assert a.cog_ahead == 0.0 and b.cog_ahead == -0.02
    assert b.configuration().posture.ankle_angle < a.configuration().posture.ankle_angle


def test_the_apa_is_the_cop_s_backward_shift_before_the_toe_off():
    t = np.linspace(0.0, 2.0, 201)
    cop = np.where(t < 0.5, 0.02, np.where(t < 1.0, -0.01, 0.05))  # back 30 mm, then ahead
    cop[150:] = np.nan                                  # no COP off the ground
    cog = 0.03 + 0.01 * t
    r = SimpleNamespace(t=t, extra={"cop": np.c_[cop, 0 * t], "cog": np.c_[cog, 0 * t]})
    a = I.apa(r, 1.2)
    assert a["cop_start_mm"] == pytest.approx(20.0) and a["cop_min_mm"] == pytest.approx(-10.0)
    assert a["cop_back_mm"] == pytest.approx(30.0) and a["t_cop_min"] == pytest.approx(0.5)
    assert a["cop_at_toe_off_mm"] == pytest.approx(50.0)
    assert a["cog_at_toe_off_mm"] == pytest.approx(1e3 * (0.03 + 0.012))


@pytest.fixture(scope="module")
def walk():
    cfg = Scheme(mode="coupled").configure(load_config("default"))
    return simulate(Scheme(mode="coupled").make_engine(cfg), NeuralController(cfg), 8.0,
                    record_dt=0.01)


def test_steps_alternate_sides_each_a_heel_strike_after_the_last(walk):
    t0 = I.first_toe_off(walk)
    assert 0.0 < t0 < 1.0                         # list K is mid-stride: a toe-off soon
    st = I.steps(walk, t0)
    assert len(st) == I.N_STEPS
    sides = [s["side"] for s in st]
    assert all(a != b for a, b in zip(sides, sides[1:]))
    starts = [t0] + [s["t_strike"] for s in st[:-1]]
    for s, a in zip(st, starts):
        assert s["duration_s"] == pytest.approx(s["t_strike"] - a)
        assert s["duration_s"] >= I.STEP_GAP
        assert s["speed_mps"] == pytest.approx(s["length_m"] / s["duration_s"])
        assert 0.3 < s["speed_mps"] < 1.5               # walking, not standing
    assert I.steps(walk, t0, n=2) == st[:2]


def test_a_walk_from_list_k_is_at_its_own_cycle_from_its_first_stride(walk):
    """strides_to_cycle against the walk's own late period: 0 or a few; against a period
    10 % off: never (None)."""
    s = right_heel_strikes(walk)
    ref = float(np.diff(s)[-1])
    k, dt = I.strides_to_cycle(walk, 0.0, ref, tol=0.05)
    assert k is not None and dt is not None and dt >= 0.0
    assert I.strides_to_cycle(walk, 0.0, 1.1 * ref * (1 + 0.05)) == (None, None)
    fell = SimpleNamespace(success=False)
    assert I.strides_to_cycle(fell, 0.0, ref) == (None, None)
    assert I.strides_to_cycle(walk, math.nan, ref) == (None, None)
