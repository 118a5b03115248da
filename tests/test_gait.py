"""Gait events and metrics on synthetic gaits with known answers."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.body.segments import CONTACTS
from taga_mj.analysis.gait import (CONTACT_SIDE, FEET, SIDES, current_global_state,
                                   cycle_visits_states_in_order, foot_events, gait_metrics,
                                   heel_strikes, right_heel_strikes, side_segment,
                                   step_foot_events)

H = {s: CONTACTS.index(f"heel_{s}") for s in "rl"}
T_ = {s: CONTACTS.index(f"toe_{s}") for s in "rl"}


def test_the_sides_read_the_bodys_contact_table():
    """gait's feet (heel, toe) per side come from segments.CONTACT_FOOT and CONTACT_IS_HEEL
    and agree with the points' names; each point's side is its foot's."""
    assert SIDES == ("r", "l")
    assert FEET == {s: (H[s], T_[s]) for s in SIDES} == {"r": (0, 2), "l": (1, 3)}
    for s in SIDES:
        heel, toe = FEET[s]
        foot = side_segment("foot", s)
        assert B.CONTACT_FOOT[heel] == B.CONTACT_FOOT[toe] == foot == B.SEGMENTS.index(f"foot_{s}")
        assert B.CONTACT_IS_HEEL[heel] and not B.CONTACT_IS_HEEL[toe]
    assert CONTACT_SIDE == tuple(name[-1] for name in CONTACTS)
    assert side_segment("thigh", "l") == B.THIGH_L and side_segment("shank", "r") == B.SHANK_R


def synthetic(period=1.1, stance=0.62, speed=1.2, duration=30.0, dt=0.001, toe_first=False,
              offset_l=0.5, states=(1, 2, 3, 4, 5, 6)):
    t = np.arange(0.0, duration, dt)
    F = np.zeros((len(t), 4, 2))
    s_g = np.zeros((len(t), 6))
    for side, off in (("r", 0.0), ("l", offset_l)):
        ph = ((t / period) - off) % 1.0           # 0 at this foot's strike
        on = ph < stance
        first, last = ph < 0.15 * stance, ph > 0.7 * stance
        a, b = (T_, H) if toe_first else (H, T_)
        F[:, a[side], 1] = np.where(on & ~last, 400.0, 0.0)
        F[:, b[side], 1] = np.where(on & ~first, 300.0, 0.0)
    ph = (t / period) % 1.0
    bounds = np.array([0.0, 0.12, 0.31, 0.5, 0.62, 0.81, 1.0])
    k = np.searchsorted(bounds, ph, side="right") - 1
    for i, st in enumerate(states):
        s_g[k == i, st - 1] = 1.0
    return t, speed * t, F, s_g


def test_sine_gait_metrics():
    t, x, F, s_g = synthetic()
    m = gait_metrics(t, x, F, s_g)
    assert m["status"] == "walking"
    assert m["cycle_period_s"] == pytest.approx(1.1, abs=1e-3)
    assert m["cycle_period_cv"] < 1e-3
    assert m["stance_fraction"] == pytest.approx(0.62, abs=2e-3)
    assert m["double_support_fraction"] == pytest.approx(2 * (0.62 - 0.5), abs=3e-3)
    assert m["step_asymmetry"] < 1e-2
    assert m["speed_mps"] == pytest.approx(1.2, rel=1e-6)
    assert m["stride_length_m"] == pytest.approx(1.2 * 1.1, rel=2e-3)
    assert m["heel_first"] and m["state_sequence_ok"]
    assert m["n_strides"] == pytest.approx((30 - 10) / 1.1, abs=1.5)
    assert m["cadence_steps_per_min"] == pytest.approx(120 / 1.1, rel=1e-3)


def test_asymmetric_steps_and_toe_first():
    t, x, F, s_g = synthetic(offset_l=0.45)
    m = gait_metrics(t, x, F, s_g)
    assert m["step_time_left_s"] == pytest.approx(0.45 * 1.1, abs=2e-3)
    assert m["step_asymmetry"] == pytest.approx(0.2, abs=5e-3)  # |0.45 - 0.55| / 0.5
    t, x, F, s_g = synthetic(toe_first=True)
    assert not gait_metrics(t, x, F, s_g)["heel_first"]


def test_heel_strike_is_the_first_heel_contact():
    t, x, F, _ = synthetic(toe_first=True, duration=5.0)
    ev = foot_events(t, F[:, :, 1] > 0, "r")
    # toe lands at the cycle start; the heel follows 15 % of stance later
    assert np.allclose(ev.strike_t % 1.1, 0.15 * 0.62 * 1.1, atol=2e-3)
    assert not ev.heel_first.any()


def test_state_sequence():
    assert cycle_visits_states_in_order(np.array([0, 3, 3, 4, 5, 0, 6, 1, 1, 2]))
    assert not cycle_visits_states_in_order(np.array([1, 2, 4, 3, 5, 6]))
    assert not cycle_visits_states_in_order(np.array([1, 2, 3, 4, 5]))
    # a state straddling the cycle's ends (sampling lag at the strike) counts once
    assert cycle_visits_states_in_order(np.array([6, 1, 2, 3, 4, 5, 6]))
    assert not cycle_visits_states_in_order(np.array([6, 1, 2, 3, 4, 5, 6, 1]))
    t, x, F, s_g = synthetic(states=(1, 2, 3, 5, 4, 6))
    assert not gait_metrics(t, x, F, s_g)["state_sequence_ok"]
    assert current_global_state(np.array([[0, 0, 0, 0, 0, 0], [0, 0.3, 0.7, 0, 0, 0]])).tolist() == [0, 3]


def test_stalled_and_fallen():
    t, x, F, s_g = synthetic(speed=0.1)
    assert gait_metrics(t, x, F, s_g)["status"] == "stalled"
    t, x, F, s_g = synthetic()
    assert gait_metrics(t, x, F, s_g, fell=True)["status"] == "fell"


def test_events_timeline_matches_sampled_forces():
    t, x, F, s_g = synthetic(duration=12.0, dt=0.00025)
    loaded = F[:, :, 1] > 0
    change = np.diff(loaded.astype(int), axis=0)
    ev = [(t[i + 1], k, change[i, k] > 0) for i, k in zip(*np.nonzero(change))]
    ev = np.array(sorted(ev), dtype=float)
    coarse = slice(None, None, 20)         # records every 5 ms
    m_fine = gait_metrics(t[coarse], x[coarse], F[coarse], s_g[coarse], transient=2.0,
                          contact_events=ev, contact_initial=loaded[0], dt=0.00025)
    m_ref = gait_metrics(t, x, F, s_g, transient=2.0)
    for k in ("cycle_period_s", "stance_fraction", "double_support_fraction", "step_asymmetry"):
        assert m_fine[k] == pytest.approx(m_ref[k], abs=1e-3)
    assert m_fine["n_strides"] == m_ref["n_strides"] and m_fine["state_sequence_ok"]


def test_a_run_resumed_late_has_no_transient_and_the_same_metrics():
    t, x, F, s_g = synthetic(duration=30.0)
    ref = gait_metrics(t, x, F, s_g, transient=0.0)
    late = gait_metrics(t + 60.0, x, F, s_g)     # a run restored at t = 60 s
    for k in ("cycle_period_s", "speed_mps", "stance_fraction", "n_strides"):
        assert late[k] == pytest.approx(ref[k])
    assert late["duration_s"] == pytest.approx(t[-1] - t[0])


def _dense_foot_events(loaded, side):
    """The strike definition on a dense (n, 4) array, written out sample by sample (the
    definition of the module docstring): the oracle of :func:`foot_events`."""
    heel_k, toe_k = FEET[side]
    c = loaded[:, heel_k] | loaded[:, toe_k]
    rise = [i for i in range(1, len(c)) if c[i] and not c[i - 1]]
    fall = [i for i in range(len(c) - 1) if c[i] and not c[i + 1]]
    strike = []
    for i in rise:
        j = i
        while j < len(c) and c[j] and not loaded[j, heel_k]:
            j += 1
        strike.append(j if j < len(c) and c[j] else i)
    # heel first: nothing of the foot touched before the strike (the strike is the rise)
    return strike, [s == r for s, r in zip(strike, rise)], fall


def _random_gait(rng, n):
    """Random load flags (n, 4) on a 0.25 ms grid: runs of random length, heel and toe
    of each foot switching independently (so strikes, toe-first landings, stances without
    a heel and single-sample blips all occur)."""
    loaded = np.zeros((n, 4), dtype=bool)
    for k in range(4):
        i, on = 0, bool(rng.integers(2))
        while i < n:
            length = int(rng.choice([1, 2, rng.integers(3, 400), rng.integers(400, 3000)]))
            loaded[i:i + length, k] = on
            i, on = i + length, not on
    return loaded


def test_foot_events_follow_the_definition_sample_by_sample():
    rng = np.random.default_rng(4)
    for _ in range(40):
        loaded = _random_gait(rng, int(rng.integers(2, 6000)))
        t = np.arange(len(loaded)) * 0.00025
        for side in SIDES:
            ev = foot_events(t, loaded, side)
            strike, heel_first, fall = _dense_foot_events(loaded, side)
            assert ev.strike_idx.tolist() == strike and ev.heel_first.tolist() == heel_first
            assert ev.toe_off_idx.tolist() == fall and ev.strike_t.tolist() == t[strike].tolist()


def _random_run(rng, dt: float, every: int):
    """A random gait's (n, 4) load flags on the grid tf (from t0 = 0, 60 or 12.3456 s, n a
    whole number of records of ``every`` steps and one), and its latch events."""
    n = every * int(rng.integers(50, 1200)) + 1
    loaded = _random_gait(rng, n)
    tf = float(rng.choice([0.0, 60.0, 12.3456])) + np.arange(n) * dt
    change = np.diff(loaded.astype(int), axis=0)
    ev = np.array(sorted((tf[i + 1], k, float(change[i, k] > 0))
                         for i, k in zip(*np.nonzero(change))), dtype=float).reshape(-1, 3)
    return loaded, tf, ev


def test_metrics_from_latch_events_equal_those_on_the_whole_grid():
    """With latch events, gait_metrics works on the change points of the 0.25 ms grid, not
    on the grid (an hour's run has 14.4 million steps): every metric equals, bit for bit,
    that of the same run given as records at every grid step (events at grid times, the
    pelvis x interpolated and the global state looked up at each step, as the definition
    reads them)."""
    rng = np.random.default_rng(11)
    dt, every = 0.00025, 20
    for trial in range(12):
        loaded, tf, ev = _random_run(rng, dt, every)
        rec = slice(None, None, every)
        t, x = tf[rec], np.cumsum(rng.uniform(0.0, 0.01, len(tf[rec])))
        s_g = np.zeros((len(t), 6))
        s_g[np.arange(len(t)), rng.integers(0, 6, len(t))] = rng.uniform(0, 1, len(t))
        F = np.where(loaded[:, :, None], 1.0, 0.0) * np.array([0.0, 1.0])
        on_grid = dict(s_g=s_g[np.clip(np.searchsorted(t, tf, side="right") - 1, 0, len(t) - 1)])
        for transient in (0.0, 1.0, 100.0):
            fine = gait_metrics(t, x, None, s_g, transient=transient, contact_events=ev,
                                contact_initial=loaded[0], dt=dt)
            dense = gait_metrics(tf, np.interp(tf, t, x), F, on_grid["s_g"],
                                 transient=transient)
            assert fine.keys() == dense.keys()
            for k in fine:
                assert type(fine[k]) is type(dense[k]) and fine[k] == dense[k], (trial, k)
            # and the definition, read off the grid directly
            xf = np.interp(tf, t, x)
            i0 = np.flatnonzero(tf >= t[-1] - 5.0)[0]
            assert fine["late_speed_mps"] == (xf[-1] - xf[i0]) / max(t[-1] - tf[i0], 1e-12)
            r = _dense_foot_events(loaded, "r")[0]
            cycles = [(a, b) for a, b in zip(r, r[1:]) if t[-1] <= transient or tf[a] >= transient]
            assert fine["n_strides"] == len(cycles)
            if cycles:
                a0, b1 = cycles[0][0], cycles[-1][1]
                assert fine["cycle_period_s"] == np.mean([tf[b] - tf[a] for a, b in cycles])
                contact = {sd: loaded[a0:b1, FEET[sd][0]] | loaded[a0:b1, FEET[sd][1]]
                           for sd in SIDES}
                assert fine["stance_fraction"] == 0.5 * (contact["r"].mean() + contact["l"].mean())
                assert fine["double_support_fraction"] == (contact["r"] & contact["l"]).mean()
                assert fine["speed_mps"] == (xf[b1] - xf[a0]) / (tf[b1] - tf[a0])
            states = gait_metrics(t, x, None, current_global_state(s_g).astype(np.int8),
                                  transient=transient, contact_events=ev,
                                  contact_initial=loaded[0], dt=dt)
            assert states == fine


def test_heel_strikes_from_latch_events_are_those_on_the_whole_grid():
    """heel_strikes (right_heel_strikes, the experiments' recovery) works on the change
    points of the 0.25 ms grid: the strike times of the definition read off the grid,
    and those of step_foot_events (which holds the grid), bit for bit."""
    rng = np.random.default_rng(12)
    dt, every = 0.00025, 20
    for trial in range(12):
        loaded, tf, ev = _random_run(rng, dt, every)
        run = SimpleNamespace(t=tf[::every], dt=dt, contact_initial=loaded[0], contact_events=ev)
        held = step_foot_events(run)
        for side in SIDES:
            got = heel_strikes(float(tf[0]), float(tf[-1]), dt, loaded[0], ev, side)
            assert got.tobytes() == tf[_dense_foot_events(loaded, side)[0]].tobytes(), trial
            assert got.tobytes() == held[side].strike_t.tobytes(), trial
        assert right_heel_strikes(run).tobytes() == held["r"].strike_t.tobytes()


def test_cycle_period_is_the_mean_of_the_last_strike_periods():
    from taga_mj.analysis.gait import cycle_period
    s = np.array([0.0, 1.0, 2.1, 3.3, 4.3])
    assert cycle_period(s) == pytest.approx(4.3 / 4)
    assert cycle_period(s, 2) == pytest.approx((1.2 + 1.0) / 2)
    assert np.isnan(cycle_period(s[:1])) and np.isnan(cycle_period([]))
