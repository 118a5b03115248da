"""taga_mj.studies.stopping: the measures of a stop run, on synthetic
records (fast), and the shipped stop experiment's golden measures (slow)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.studies import stopping

HEEL_R, HEEL_L, TOE_R, TOE_L = range(4)


@dataclasses.dataclass
class FakeRun:
    """The fields of a SimResult that measure() reads."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    extra: dict
    status: str
    t_fall: float | None
    dt: float
    contact_events: np.ndarray
    contact_initial: np.ndarray

    @property
    def success(self) -> bool:
        return self.status == "completed"


def fake_run(t_end=15.0, status="completed", t_fall=None, chatter=False) -> FakeRun:
    """Three steps (right at 1.4 s, left at 2.0 s, right at 2.6 s, each foot 0.3 m on),
    the pelvis at 1 m/s until 2.6 s, slowing linearly to rest at 3.5 s, then still;
    ``chatter``: the right heel lifts and lands again in place at 6.0-6.05 s."""
    dt = 0.01
    t = np.round(np.arange(0.0, t_end + dt / 2, dt), 10)
    n = len(t)
    q, qd = np.zeros((n, 24)), np.zeros((n, 24))
    x_r = np.interp(t, [0, 1.0, 1.4, 2.2, 2.6], [0.0, 0.0, 0.3, 0.3, 0.6])
    x_l = np.interp(t, [0, 1.6, 2.0], [0.15, 0.15, 0.45])
    q[:, B.X.start + B.FOOT_R], q[:, B.X.start + B.FOOT_L] = x_r, x_l
    v = np.interp(t, [0, 2.6, 3.5], [1.0, 1.0, 0.0])
    qd[:, B.X.start + B.PELVIS] = v
    q[:, B.X.start + B.PELVIS] = np.cumsum(v) * dt
    q[:, B.Y.start + B.PELVIS] = 0.9
    ev = [(1.0, HEEL_R, 0), (1.0, TOE_R, 0), (1.4, HEEL_R, 1), (1.5, TOE_R, 1),
          (1.6, HEEL_L, 0), (1.6, TOE_L, 0), (2.0, HEEL_L, 1), (2.1, TOE_L, 1),
          (2.2, HEEL_R, 0), (2.2, TOE_R, 0), (2.6, HEEL_R, 1), (2.7, TOE_R, 1)]
    if chatter:
        ev += [(6.0, HEEL_R, 0), (6.0, TOE_R, 0), (6.05, HEEL_R, 1), (6.06, TOE_R, 1)]
    ev = np.array(sorted(ev), dtype=float)
    cog = np.c_[0.01 * np.sin(t), np.zeros(n)]
    cop = np.c_[0.02 * np.sin(t), np.zeros(n)]
    if t_fall is not None:
        keep = t <= t_fall
        t, q, qd, cog, cop = t[keep], q[keep], qd[keep], cog[keep], cop[keep]
        ev = ev[ev[:, 0] <= t_fall]
    return FakeRun(t, q, qd, {"cog": cog, "cop": cop}, status, t_fall, dt, ev,
                   np.ones(4, dtype=bool))


def test_steps_strides_rest_and_standing():
    m = stopping.measure(fake_run(), 0.5)
    assert m["steps"] == 3 and m["strides"] == 1.5
    assert m["step_sides"] == ["r", "l", "r"]
    assert m["step_times"] == pytest.approx([1.4, 2.0, 2.6], abs=0.011)
    assert m["step_advance_m"] == pytest.approx([0.3, 0.3, 0.3], abs=0.01)
    assert m["t_last_step"] == pytest.approx(2.6, abs=0.011)
    assert m["t_rest"] == pytest.approx(3.5, abs=0.02)      # below 0.02 m/s from 3.48 s
    assert m["time_to_rest_s"] == pytest.approx(3.0, abs=0.02)
    assert m["stood_s"] == pytest.approx(12.4, abs=0.011)
    assert m["stands"] and not m["fell"]
    s = m["standing"]
    assert s["pelvis_speed_max"] < stopping.REST_SPEED
    assert s["pelvis_height_m"] == pytest.approx(0.9)
    assert s["stance_m"] == pytest.approx(0.15)
    assert s["cog_x_range_mm"] == pytest.approx(20.0, abs=0.1)     # 10 mm sin over 11.5 s
    assert s["cop_x_range_mm"] == pytest.approx(40.0, abs=0.2)


def test_only_steps_after_the_protocol_start_count():
    m = stopping.measure(fake_run(), 1.7)
    assert m["steps"] == 2 and m["step_sides"] == ["l", "r"]


def test_a_strike_in_place_is_not_a_step():
    m = stopping.measure(fake_run(chatter=True), 0.5)
    assert m["steps"] == 3 and m["stands"]


def test_a_fall_does_not_stand():
    m = stopping.measure(fake_run(status="fell", t_fall=8.0), 0.5)
    assert m["fell"] and not m["stands"] and m["t_rest"] is None
    assert m["t_end"] == 8.0 and m["stood_s"] == pytest.approx(5.4, abs=0.011)


def test_too_short_a_standing_does_not_stand():
    m = stopping.measure(fake_run(t_end=10.0), 0.5)
    assert not m["stands"] and m["t_rest"] is not None
    assert m["stood_s"] == pytest.approx(7.4, abs=0.011)
    assert stopping.measure(fake_run(t_end=10.0), 0.5, stand_s=7.0)["stands"]


def test_moving_at_the_end_is_not_rest():
    run = fake_run()
    run.qd[-50:, B.X.start + B.PELVIS] = 0.1
    m = stopping.measure(run, 0.5)
    assert m["t_rest"] is None and not m["stands"]


def test_rest_time():
    t = np.arange(10.0)
    assert stopping.rest_time(t, np.array([1, 1, 0, 0, 1, 0, 0, 0, 0, 0.0]), 0.5) == 5.0
    assert stopping.rest_time(t, np.zeros(10), 0.5) == 0.0
    assert stopping.rest_time(t, np.r_[np.zeros(9), 1.0], 0.5) is None
    assert math.isnan(np.nan) and stopping.rest_time(t, np.r_[np.zeros(9), np.nan], 0.5) is None


def test_an_experiment_file_names_its_measure():
    from taga_mj.errors import ConfigError
    from taga_mj.studies import experiment as E

    base = {"name": "x", "duration": 5.0}
    assert E.from_dict(base).measure is None
    assert E.from_dict({**base, "measure": "stop"}).measure == "stop"
    with pytest.raises(ConfigError, match="measure = 'walk'; allowed"):
        E.from_dict({**base, "measure": "walk"})
    with pytest.raises(ConfigError, match="measure: expected str"):
        E.from_dict({**base, "measure": 1.0})


def test_the_stop_experiment_is_shipped():
    from taga_mj.studies import experiment as E

    exp = E.load("stop")
    assert "stop" in E.shipped() and exp.measure == "stop"
    assert exp.start == "limit_cycle" and not exp.pushes and exp.perturbed


@pytest.mark.slow
def test_the_stop_protocol_stands_after_one_stride():
    """taga_mj/config/experiments/stop.toml (found by a search over spreads, `taga-mj tune stop`; its header
    gives the commands; its check over 20 spreads in docs/data/stop/stop-check.json: 20/20 stand on
    MuJoCo coupled and on the reference engine): from the default's limit cycle to
    standing in 2 steps, the pelvis at rest from 4.26 s, 15.3 s standing. Golden values
    of `python -c "from taga_mj.studies import experiment as E, stopping; exp =
    E.load('stop'); r = E.run(exp); print(stopping.measure(r.perturbed,
    exp.first_perturbation([], r.baseline)))"` (MuJoCo coupled)."""
    from taga_mj.studies import experiment as E

    exp = E.load("stop")
    r = E.run(exp)
    t_stop = exp.first_perturbation([], r.baseline)
    assert t_stop == pytest.approx(0.9174764507856095, abs=1e-12)
    m = stopping.measure(r.perturbed, t_stop)
    assert m["stands"] and not m["fell"] and m["t_end"] == pytest.approx(17.0)
    assert m["steps"] == 2 and m["strides"] == 1.0 and m["step_sides"] == ["l", "r"]
    assert m["step_times"] == pytest.approx([1.347, 1.70775], abs=1e-6)
    assert m["t_rest"] == pytest.approx(4.26, abs=0.011)
    assert m["stood_s"] == pytest.approx(15.29225, abs=1e-6)
    s = m["standing"]
    assert s["stance_m"] == pytest.approx(-0.6012, abs=1e-3)
    assert s["pelvis_height_m"] == pytest.approx(0.9611, abs=1e-3)
    assert s["cog_x_range_mm"] == pytest.approx(6.04, abs=0.05)
    assert s["cop_x_range_mm"] == pytest.approx(44.2, abs=0.2)


def test_describe_says_it_in_one_line():
    line = stopping.describe(stopping.measure(fake_run(), 0.5))
    assert line.startswith("stop: from 0.500 s, 3 steps (1.5 strides), the last at 2.60")
    assert "at rest (pelvis below 0.02 m/s) from 3.4" in line
    assert "stands 12.4 s after the last step" in line and "stance +0.15 m" in line
    assert "\n" not in line
    fell = stopping.describe(stopping.measure(fake_run(status="fell", t_fall=8.0), 0.5))
    assert "fell at 8.00 s (fell)" in fell
    short = stopping.describe(stopping.measure(fake_run(t_end=10.0), 0.5))
    assert "does not stand 10 s (7.4 s after the last step)" in short


@pytest.mark.slow
def test_start_walk_stop_starts_walks_stops_and_stands():
    """`taga-mj experiment start-walk-stop` (taga_mj/config/experiments/start-walk-stop.toml,
    made by `python scripts/start_walk_stop.py --walk 10 --stand 12`): the shipped initiation
    (from the rest) and stop protocols in one run. Golden values of `taga-mj experiment
    start-walk-stop` (MuJoCo coupled): the steady cycle 4 strides after the first
    toe-off at 1.0455 s; the stop from 10.368 s in 2 steps, the last at 11.158 s; 11.2 s
    standing."""
    from taga_mj.studies import experiment as E

    s = E.run(E.load("start-walk-stop")).summary
    i, st = s["initiation"], s["stop"]
    assert i["reached_cycle"] and i["strides_to_cycle"] == 4
    assert i["t_first_toe_off"] == pytest.approx(1.0455, abs=1e-3)
    assert st["stands"] and st["steps"] == 2 and st["strides"] == 1.0
    assert st["t_last_step"] == pytest.approx(11.158, abs=2e-3)
    assert st["stood_s"] == pytest.approx(11.2, abs=0.05)


@pytest.mark.slow
def test_the_stop_on_mujoco_s_own_contact_stands():
    """`taga-mj experiment stop-mujoco` (found by a search over spreads on
    --setting mujoco-contact, its header; 20 of 20 spreads stand, docs/data/stop/stop-mujoco-check.json).
    Golden values of `taga-mj experiment stop-mujoco`: 2 steps from the onset
    at 1.642 s, the last at 2.576 s; 15.4 s standing, in a 0.87 m split stance."""
    from taga_mj.studies import experiment as E

    st = E.run(E.load("stop-mujoco")).summary["stop"]
    assert st["stands"] and st["steps"] == 2 and st["strides"] == 1.0
    assert st["t_last_step"] == pytest.approx(2.576, abs=2e-3)
    assert st["stood_s"] == pytest.approx(15.4, abs=0.05)
    assert st["standing"]["stance_m"] == pytest.approx(-0.87, abs=0.01)


# -- the trailing leg's last step and the feet together ----------------------------------

class _Ref:
    """The fields of a LimitCycleStart that events() reads."""
    t_hs, period, a0 = 0.5, 1.0, 0.2


def _protocol(**kw) -> dict:
    p = dict(zip(stopping.NAMES, (0.5 * (a + b) for a, b in zip(stopping.LO, stopping.HI))))
    return {**p, **kw}


def test_the_trailing_step_drives_the_trailing_side_s_flexors_over_its_window():
    """The right trails from an onset in the first half of the cycle after a right heel
    strike, the left from the second; its inputs come at t_0 + t_trail for len_trail."""
    assert [stopping.trailing_side(x) for x in (0.0, 0.2, 0.49, 0.5, 0.9, 1.2)] == [
        "r", "r", "r", "l", "l", "r"]
    step = {"t_trail": 0.6, "len_trail": 0.25, "trail_hip": 5.0, "trail_knee": 3.0,
            "trail_ankle": -1.0}
    for phase, side in ((0.2, "r"), (0.7, "l")):
        _, _, ins = stopping.events(_protocol(phase=phase, **step), _Ref)
        t0 = _Ref.t_hs + phase * _Ref.period
        assert ins[2:] == [(f"hip_flex_{side}", 5.0, t0 + 0.6, t0 + 0.6 + 0.25),
                           (f"knee_flex_{side}", 3.0, t0 + 0.6, t0 + 0.6 + 0.25),
                           (f"ankle_flex_{side}", -1.0, t0 + 0.6, t0 + 0.6 + 0.25)]
    _, _, ins = stopping.events(_protocol(phase=0.2), _Ref)
    assert [n for n, *_ in ins] == ["hip_flex_r", "hip_flex_l"]     # no step, no inputs
    off = stopping.without(_protocol(phase=0.2, **step), "trail")
    assert [off[k] for k in ("trail_hip", "trail_knee", "trail_ankle")] == [0.0] * 3
    assert stopping.without(_protocol(), "trail") == _protocol()   # nothing to leave out


def test_a_spread_of_the_other_numbers_is_the_same_with_the_trailing_step_or_without():
    """The trailing step's factors are drawn after the others' (seeded spreads of a stop
    without the step stay what they were)."""
    sp = stopping.Spreads(5, 99, nominal=False)
    rng = np.random.default_rng(99)
    dphase = rng.uniform(-stopping.PHASE_SPREAD, stopping.PHASE_SPREAD, 5)
    fac = 1.0 + rng.normal(0.0, stopping.TIME_SPREAD, (5, len(stopping.NAMES)))
    p = _protocol(phase=0.2)
    q = {**p, **stopping.TRAIL_OFF, "trail_hip": 4.0}
    for i in range(5):
        a, b = sp.apply(i, p), sp.apply(i, q)
        assert a == {k: (p[k] + dphase[i] if k == "phase" else p[k] * f)
                     for k, f in zip(stopping.NAMES, fac[i])}
        assert {k: b[k] for k in stopping.NAMES} == a
        assert b["trail_hip"] != 4.0 and set(b) == set(q)
    assert stopping.Spreads(2, 1).apply(0, q) == q                  # the nominal


def test_the_feet_score_ranks_the_feet_together_above_a_split_stance():
    """With ``feet`` a standing run scores 2 + 0.25 (1 - steps / 12) + 0.75 (1 - |stance|
    / 0.6 m); it ends together within 0.10 m in at most 4 steps. fake_run stands after 3
    steps with the right foot 0.15 m ahead, so not together; moved beside the left, it is."""
    run = fake_run()
    j = stopping.judge(run, 0.5, 13.0, feet=True)
    assert j["stands"] and j["steps"] == 3 and j["stance_m"] == pytest.approx(0.15)
    assert j["score"] == pytest.approx(2 + 0.25 * (1 - 3 / 12) + 0.75 * (1 - 0.15 / 0.6))
    assert not j["together"]
    assert stopping.judge(run, 0.5, 13.0)["score"] == 2 + 1 - 3 / 12   # without feet: the standing score
    beside = dataclasses.replace(run, q=run.q.copy())
    beside.q[run.t > 2.6, B.X.start + B.FOOT_R] = 0.45 + 0.05
    j2 = stopping.judge(beside, 0.5, 13.0, feet=True)
    assert j2["together"] and j2["stance_m"] == pytest.approx(0.05, abs=1e-3)
    assert j2["score"] > j["score"]
    fell = stopping.judge(fake_run(status="fell", t_fall=8.0), 0.5, 13.0, feet=True)
    assert not fell["together"] and fell["stance_m"] is None
    with pytest.raises(ValueError, match="not both"):
        stopping.judge(run, 0.5, 13.0, tiebreak=True, feet=True)
    from taga_mj.config.load import load_config                      # half a foot's length
    _, _, hx, hy, tx, ty = B.foot_triangle(0.0, B.foot_params(load_config("default").body))
    assert stopping.FEET_TOGETHER == pytest.approx(0.5 * math.hypot(tx - hx, ty - hy), abs=0.01)
