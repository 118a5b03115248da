"""The initiation measures (taga_mj/studies/initiation.py) and the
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
    assert exp.start == "standing" and exp.measure == "initiation" and exp.rest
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


# -- the protocol (studies/initiation.py, "the protocol") ---------------------------------

def _shipped_protocol() -> dict:
    """The earlier protocol (docs/data/initiation/initiation-robust.toml), from 3 s of standing."""
    import json
    from pathlib import Path
    doc = Path(__file__).resolve().parents[1] / "docs" / "data" / "initiation" / "initiation-robust-check.json"
    return json.loads(doc.read_text())["protocol"]


def _rest_protocol() -> dict:
    """The shipped protocol (initiation.toml), from the rest."""
    import json
    from pathlib import Path
    doc = Path(__file__).resolve().parents[1] / "docs" / "data" / "initiation" / "rest" / "protocol.json"
    return json.loads(doc.read_text())


def _body(text: str) -> list[str]:
    """An experiment file's lines without comments and the description."""
    return [ln for ln in text.splitlines()
            if ln and not ln.startswith("#") and not ln.startswith("description")]


def test_the_shipped_initiation_file_is_the_protocol_module_s_rendering_of_its_numbers():
    """taga_mj/config/experiments/initiation.toml is experiment_toml of the protocol its
    checks measured (docs/data/initiation/rest/protocol.json), from the rest (its set angle read
    back from the file's first lean step): the file, the checks and the search share one
    definition of the protocol."""
    import tomllib
    from pathlib import Path
    import taga_mj
    p = _rest_protocol()
    shipped = (Path(taga_mj.__file__).parent / "config" / "experiments"
               / "initiation.toml").read_text()
    first = next(c for c in tomllib.loads(shipped)["change"]
                 if c["key"] == "posture.ankle_angle")
    a0 = first["value"] - p["lean"] / I.LEAN_STEPS
    text = I.experiment_toml(p, a0, "initiation", settle=I.REST_S, rest=True)
    want = _body(shipped)
    assert _body(text) == want
    assert tomllib.loads(shipped)["start"] == {"from": "standing", "settle": I.REST_S,
                                               "rest": True}


def test_the_protocol_s_events_lean_start_the_rhythm_and_release_the_posture_term():
    p = _shipped_protocol()
    u0, changes, inputs = I.events(p, 0.5)
    assert u0[0] == (0.0, 0.0) and u0[-1][1] == I.U0                  # to the default's u0
    lean = [v for t, k, v in changes if k == "posture.ankle_angle"]
    assert len(lean) == I.LEAN_STEPS and lean[-1] == pytest.approx(0.5 + p["lean"])
    last = {k: v for t, k, v in sorted(changes, key=lambda c: c[0])}
    assert last["posture.k_ankle"] == 0.0 and last["posture.b_ankle"] == 0.0   # released
    assert [n for n, *_ in inputs] == list(I.NEURONS)
    assert all(on == p["t_in"] and off == pytest.approx(p["t_in"] + p["len_in"])
               for _, _, on, off in inputs)


def test_the_box_s_wide_upper_ends_and_the_unit_cube():
    narrow, wide = I.box(), I.box(wide=True)
    assert wide.hi[I.NAMES.index("u_peak")] == 12.0 > narrow.hi[I.NAMES.index("u_peak")]
    x = wide.coordinates(_shipped_protocol())
    assert np.all((x >= 0) & (x <= 1))               # the shipped protocol lies in it
    assert wide.values(x) == pytest.approx(_shipped_protocol())


def test_spreads_are_seeded_and_their_nominal_is_the_protocol():
    s1 = I.Spreads(5, 7, spreading=I.Spreading(cog_spread=0.002))
    s2 = I.Spreads(5, 7, spreading=I.Spreading(cog_spread=0.002))
    assert np.array_equal(s1.cog, s2.cog) and np.array_equal(s1.fac, s2.fac)
    assert s1.cog[0] == 0.0 and np.all(s1.fac[0] == 1.0)
    assert np.all(np.abs(s1.cog) <= 0.002) and not np.all(s1.fac[1:] == 1.0)
    p = _shipped_protocol()
    assert s1.apply(0, p) == p
    s3 = I.Spreads(5, 7, nominal=False)
    assert s3.cog[0] != 0.0


@pytest.mark.parametrize("kw, match", [
    ({"cog_spread": -0.001}, "cog_spread"), ({"cog_spread": 0.05}, "cog_spread"),
    ({"time_spread": 0.5}, "time_spread"), ({"lean_from": "ahead"}, "lean_from"),
])
def test_a_bad_spreading_is_refused_naming_it(kw, match):
    with pytest.raises(ValueError, match=match):
        I.Spreading(**kw)


@pytest.mark.slow
def test_the_rest_start_is_at_rest_and_a_spread_s_own_set_angle_moves_it():
    """The rest start (Spreading.rest): the standing start with the set angle of
    standing.rest_offset stood REST_S s is at rest over the feet's middle (the plain
    start was not after STAND_S s), and a spread of +2 mm stands from it with its own,
    larger set angle (from the geometric posture +2 mm falls within 4 s). Slow: the
    root-find stands 40 s a try."""
    sch = Scheme(mode="coupled")
    _, _, st3, _ = I.standing_start(sch, 0.0)
    _, _, st, a0 = I.rest_start(sch, 0.0, 0.0)
    assert np.abs(st3.qd).max() > 1e-2 and np.abs(st.qd).max() < 1e-3
    _, _, sp, a = I.rest_start(sch, 0.0, 0.002)
    assert a > a0 and np.abs(sp.qd).max() < 1e-2
    nominal = I.Spreading(rest=True, lean_from="nominal").start(sch, 0.0, 0.002, None,
                                                                "default")
    assert nominal[3] == a0                          # the lean from the nominal set angle


def test_start_rest_needs_a_standing_start():
    with pytest.raises(ConfigError, match='start.rest: given without from = "standing"'):
        E.from_dict({"name": "x", "duration": 1.0, "start": {"rest": True}})


def test_a_rest_start_lowers_the_set_angle_to_the_loop_s_rest_over_the_feet():
    """start.rest: the posture term's ankle set angle is offset (standing.rest_offset) so
    that after the settle the COG is cog_ahead over the feet's middle; without it the
    body leans tens of mm forward over the same settle (the ankle spring carries the
    weight only when deflected). A 5 s settle keeps the test short."""
    from taga_mj.studies import standing as S
    base = {"name": "x", "duration": 1.0,
            "set": {"oscillator.u0": 0.0, "posture.k_ankle": 1000.0, "posture.b_ankle": 50.0}}
    plain = E.from_dict({**base, "start": {"from": "standing", "settle": 5.0}})
    rest = E.from_dict({**base, "start": {"from": "standing", "settle": 5.0, "rest": True,
                                          "cog_ahead": -0.005}})
    a_plain = plain.configuration().posture.ankle_angle
    a_rest = rest.configuration().posture.ankle_angle
    a_geom = E.from_dict({**base, "start": {"from": "standing", "cog_ahead": -0.005}}
                         ).configuration().posture.ankle_angle
    assert a_rest < a_geom < a_plain                  # lowered below the posture's own
    cfg = load_config("default")
    cfg = E.apply_overrides(cfg, base["set"], source="test")
    off = S.rest_offset(cfg, rest.scheme, -0.005, 5.0)
    assert a_rest == pytest.approx(a_geom + off, abs=1e-12)
    _, _, ahead = S.settle_with_offset(cfg, rest.scheme, -0.005, off, 5.0)
    assert ahead == pytest.approx(-0.005, abs=1e-5)
    _, _, ahead0 = S.settle_with_offset(cfg, rest.scheme, -0.005, 0.0, 5.0)
    assert ahead0 > 0.01                              # the posture alone leans forward
