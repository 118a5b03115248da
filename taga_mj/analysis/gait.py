"""Gait events and gait metrics: the definitions, written once.

Every later analysis (figures, human comparison, perturbations, stability)
uses these functions, so that a "stride" or a "heel strike" means one thing.

Definitions:

* A foot is **in contact** while its heel or its toe carries vertical load
  (F_gy > 0, eq. 11), **fully airborne** while neither does.
* A foot's **heel strike** is its first heel contact after it has been fully
  airborne; it lands **heel first** (``heel_first``) when nothing of the foot
  touched before it. A foot on the ground from the start has no strike until it
  has lifted off once. **Toe-off** is the last contact before it is airborne.
* The **gait cycle** runs from one right strike to the next.
* The **transient** is the first 10 s (as in Fig. 8); cycle metrics come from the
  cycles that start after it (all cycles if the run is shorter than that).
* The **current global state** is the k with the largest s_gk, skipping instants
  where all are 0; ``state_sequence_ok`` means every cycle after the transient
  visits states 1 to 6 in that cyclic order (each once, as in Fig. 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.body.segments import CONTACT_FOOT, CONTACT_IS_HEEL, CONTACTS, PELVIS, SEGMENTS, X

TRANSIENT_S = 10.0
#: Below this mean forward speed over the last 5 s a run that did not fall is "stalled".
STALL_SPEED = 0.2
STALL_WINDOW_S = 5.0
CV_STRIDES = 10

#: The sides of the gait events, right then left (the suffixes of the body's segments).
SIDES: tuple[str, ...] = ("r", "l")


def side_segment(part: str, side: str) -> int:
    """The index of the body segment ``part`` (thigh, shank, foot) of ``side``
    (:data:`taga_mj.model.body.segments.SEGMENTS`)."""
    return SEGMENTS.index(f"{part}_{side}")


def _point(side: str, heel: bool) -> int:
    foot = side_segment("foot", side)
    return next(k for k in range(len(CONTACTS))
                if CONTACT_FOOT[k] == foot and CONTACT_IS_HEEL[k] == heel)


#: Each side's (heel, toe): their indices in CONTACTS, read off the body's own table
#: (:data:`~taga_mj.model.body.segments.CONTACT_FOOT`, ``CONTACT_IS_HEEL``).
FEET: dict[str, tuple[int, int]] = {s: (_point(s, True), _point(s, False)) for s in SIDES}
#: The side of each contact point, order CONTACTS.
CONTACT_SIDE: tuple[str, ...] = tuple(next(s for s in SIDES if k in FEET[s])
                                      for k in range(len(CONTACTS)))


@dataclass(frozen=True)
class FootEvents:
    """Strikes and toe-offs of one foot (sample indices and times)."""

    strike_idx: np.ndarray
    strike_t: np.ndarray
    heel_first: np.ndarray     # bool, per strike
    toe_off_idx: np.ndarray
    toe_off_t: np.ndarray
    contact: np.ndarray        # (n,) bool, the foot in contact


def loaded_from_forces(F_g: np.ndarray) -> np.ndarray:
    """(n, 4) bool: each heel and toe carries vertical load (F_gy > 0), from (n, 4, 2)."""
    return F_g[:, :, 1] > 0.0


def loaded_from_events(initial: np.ndarray, events: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(n, 4) bool at times ``t`` from a run's latch events (``SimResult.contact_events``:
    rows of time, contact index, 1 touchdown / 0 lift-off; a latched point carries
    load, eq. 11). A change at time t_e counts from t_e on."""
    out = np.empty((len(t), 4), dtype=bool)
    for k in range(4):
        ev = events[events[:, 1] == k]
        state = np.r_[bool(initial[k]), ev[:, 2].astype(bool)]
        idx = np.searchsorted(ev[:, 0], t, side="right")
        out[:, k] = state[idx]
    return out


def foot_contact(loaded: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(foot in contact, heel loaded), each (n,) bool, from (n, 4) loaded flags."""
    heel_k, toe_k = FEET[side]
    heel = loaded[:, heel_k]
    toe = loaded[:, toe_k]
    return heel | toe, heel


def foot_events(t: np.ndarray, loaded: np.ndarray, side: str) -> FootEvents:
    """Strikes and toe-offs of one foot.

    The strike is the first heel contact after the foot was fully airborne; it is
    heel-first when nothing touched before it. A stance without any heel contact
    counts its touchdown as the strike, not heel-first.
    """
    loaded = np.asarray(loaded)
    _, strike, heel_first, toe_off = _foot(np.arange(len(t)), loaded, len(t), side)
    return FootEvents(strike, t[strike], heel_first, toe_off, t[toe_off],
                      foot_contact(loaded, side)[0])


def _runs(at: np.ndarray, value: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The maximal runs [start, stop) of True of a signal on samples 0 .. n - 1 that holds
    ``value[j]`` from sample ``at[j]`` (``at[0]`` = 0, increasing) up to the next."""
    stop = np.r_[at[1:], n]
    s, e = at[value], stop[value]
    join = s[1:] == e[:-1]                     # a run that goes on across a change point
    return np.r_[s[:1], s[1:][~join]], np.r_[e[:-1][~join], e[-1:]]


def _count(runs: tuple[np.ndarray, np.ndarray], lo: int, hi: int) -> int:
    """How many samples of [lo, hi) the runs ``runs`` (:func:`_runs`) cover."""
    s, e = runs
    return int(np.maximum(0, np.minimum(e, hi) - np.maximum(s, lo)).sum())


def _foot(at: np.ndarray, loaded: np.ndarray, n: int, side: str):
    """:func:`foot_events` of the (n, 4) loaded flags that hold ``loaded[j]`` from sample
    ``at[j]`` up to the next (a run's latch events: a few thousand changes for millions
    of steps): (the foot's contact runs (:func:`_runs`), strike indices, heel first,
    toe-off indices). A rise is a contact run starting after sample 0; its strike is the
    start of the first heel run inside it (heel runs lie inside contact runs), or the
    rise itself; its toe-off is the run's last sample when the foot lifts before n."""
    contact, heel = foot_contact(loaded, side)
    cs, ce = _runs(at, contact, n)
    hs, he = _runs(at, heel, n)
    rising = cs >= 1
    rise, stop = cs[rising], ce[rising]
    strike = rise.copy()
    j = np.searchsorted(he, rise, side="right")       # the first heel run ending after it
    has = np.flatnonzero(j < len(hs))
    first = np.maximum(rise[has], hs[j[has]])
    inside = first < stop[has]
    strike[has[inside]] = first[inside]
    return (cs, ce), strike, strike == rise, ce[ce < n] - 1


def strike_times(t_grid: np.ndarray, contact_events: np.ndarray, heel: int,
                 dt: float) -> np.ndarray:
    """The exact times of strikes found on the grid at ``t_grid``: the touchdown event of
    that heel (``heel``: its index in body.CONTACTS) in (t - dt, t], the grid time where
    there is none. With held switching the events are at step ends (the grid); located,
    at the crossing inside the step."""
    ev = np.asarray(contact_events, dtype=float).reshape(-1, 3)
    on = ev[(ev[:, 1] == heel) & (ev[:, 2] == 1.0), 0]
    out = np.array(t_grid, dtype=float)
    for n, tg in enumerate(out):
        hit = on[(on > tg - dt * (1 + 1e-9)) & (on <= tg + dt * 1e-9)]
        if len(hit):
            out[n] = hit[-1]
    return out


def current_global_state(s_g: np.ndarray) -> np.ndarray:
    """(n,) global state 1..6 (the largest s_gk), 0 where all s_gk are 0."""
    k = np.argmax(s_g, axis=1) + 1
    k[np.max(s_g, axis=1) <= 0.0] = 0
    return k


def cycle_visits_states_in_order(states: np.ndarray) -> bool:
    """True if the sequence of one cycle (zeros dropped, repeats collapsed, read as
    a circle so that a state straddling the cycle's ends counts once) is a
    rotation of 1, 2, 3, 4, 5, 6, each once."""
    s = states[states > 0]
    if len(s) == 0:
        return False
    runs = s[np.r_[True, s[1:] != s[:-1]]]
    if len(runs) > 1 and runs[0] == runs[-1]:
        runs = runs[:-1]
    if len(runs) != 6:
        return False
    start = int(np.flatnonzero(runs == 1)[0]) if 1 in runs else 0
    return runs.tolist()[start:] + runs.tolist()[:start] == [1, 2, 3, 4, 5, 6]


class _Samples:
    """The samples gait events are found on when they are the records ``t`` themselves."""

    def __init__(self, t: np.ndarray):
        self.t, self.n = t, len(t)

    def time(self, i):
        return self.t[i]

    def index(self, times):
        """How many samples lie before each of ``times`` (``np.searchsorted``, left)."""
        return np.searchsorted(self.t, times, side="left")


class _Steps(_Samples):
    """The integration-step grid t0 + i dt, i = 0 .. n - 1, held as its numbers, not as an
    array (an hour's run has 14.4 million steps of 0.25 ms)."""

    def __init__(self, t0: float, dt: float, n: int):
        self.t0, self.dt, self.n = t0, dt, n

    def time(self, i):
        return self.t0 + np.asarray(i, dtype=np.int64) * self.dt

    def index(self, times):
        times = np.asarray(times, dtype=float)
        i = np.clip(np.ceil((times - self.t0) / self.dt), 0, self.n).astype(np.int64)
        while True:                 # the rounding of t0 + i dt decides at the boundaries
            down = (i > 0) & (self.time(np.maximum(i - 1, 0)) >= times)
            up = (i < self.n) & (self.time(np.minimum(i, self.n - 1)) < times)
            if not (down.any() or up.any()):
                return i
            i = i - down + up


def _step_changes(t0: float, t_end: float, dt: float, initial: np.ndarray,
                  events: np.ndarray) -> tuple[_Steps, np.ndarray, np.ndarray]:
    """The integration-step grid over [t0, t_end], the grid samples where a run's loaded
    flags may change (its latch events, ``SimResult.contact_events``; sample 0 first)
    and the (m, 4) flags that hold from each of them on: the grid without holding it."""
    grid = _Steps(t0, dt, int(round((t_end - t0) / dt)) + 1)
    at = np.unique(np.r_[0, grid.index(np.asarray(events).reshape(-1, 3)[:, 0])])
    at = at[at < grid.n]
    return grid, at, loaded_from_events(initial, events, grid.time(at))


def gait_metrics(t: np.ndarray, x_pelvis: np.ndarray, F_g: np.ndarray | None,
                 s_g: np.ndarray | None = None, *, fell: bool = False,
                 diverged: bool = False, transient: float = TRANSIENT_S,
                 contact_events: np.ndarray | None = None,
                 contact_initial: np.ndarray | None = None, dt: float | None = None) -> dict:
    """The gait metrics of a run (see the module docstring for the definitions).

    Args:
      t: (n,) sample times [s]; x_pelvis: (n,) pelvis x [m];
      F_g: (n, 4, 2) ground forces (unused, may be None, with ``contact_events``);
      s_g: (n, 6) global states, or their current global state (n,)
        (:func:`current_global_state`), or None.
      fell, diverged: how the run ended (its status wins over "walking").
      contact_events, contact_initial, dt: a run's latch events and the
        integration step; when given, gait events are timed on a grid of ``dt``
        (0.25 ms) instead of the samples ``t``. Pelvis x and s_g are then
        interpolated (x) or looked up (s_g) at that grid. The grid is never held
        whole: the loaded flags change only at the events, so events, contact
        fractions and cycles come from the change points, in memory that does not
        grow with the run's length beyond the records themselves.
    Returns:
      A dict with ``status``, ``distance_m``, ``speed_mps``, ``n_strides``,
      ``cycle_period_s``, ``stride_length_m``, ``stance_fraction``,
      ``double_support_fraction``, ``step_asymmetry``, ``heel_first``,
      ``cycle_period_cv``, ``state_sequence_ok``, ``cadence_steps_per_min``.
      Cycle metrics are None where there are no cycles.
    """
    t, x_pelvis = np.asarray(t), np.asarray(x_pelvis)
    t0, t_end = float(t[0]), float(t[-1])
    span = t_end - t0
    dist = float(x_pelvis[-1] - x_pelvis[0])
    state = None if s_g is None else np.asarray(s_g)
    if state is not None and state.ndim == 2:
        state = current_global_state(state)
    if contact_events is not None:
        grid, at, loaded = _step_changes(t0, t_end, dt, contact_initial, contact_events)
        x_at = lambda i: np.interp(grid.time(i), t, x_pelvis)  # noqa: E731
        last_record = lambda i: np.clip(np.searchsorted(t, grid.time(i), side="right") - 1,  # noqa: E731
                                        0, len(t) - 1)
    else:
        grid = _Samples(t)
        at, loaded = np.arange(len(t)), loaded_from_forces(F_g)
        x_at = lambda i: x_pelvis[i]  # noqa: E731
        last_record = lambda i: i  # noqa: E731
    n = grid.n
    feet = {s: _foot(at, loaded, n, s) for s in SIDES}   # contact runs, strikes, heel first, toe-offs
    # each strike's time: the heel's own touchdown event where the run has one (off the
    # grid with located switching, taga_mj.sim.switching), else the grid time
    struck = {s: grid.time(feet[s][1]) for s in SIDES}
    if contact_events is not None:
        struck = {s: strike_times(struck[s], contact_events, FEET[s][0], dt) for s in SIDES}

    def t_strike(i):
        """The strike time at grid samples ``i`` (the left's where both feet strike at one)."""
        out = np.array(grid.time(i), dtype=float)
        for s in SIDES:
            idx = feet[s][1]
            k = np.minimum(np.searchsorted(idx, i), max(len(idx) - 1, 0))
            hit = idx[k] == i if len(idx) else np.zeros(np.shape(i), bool)
            out[hit] = struck[s][k[hit]]
        return out

    r_strikes = feet["r"][1]
    A, B = r_strikes[:-1], r_strikes[1:]            # the cycles, strike to strike
    if t_end > transient:
        keep = grid.time(A) >= transient
        A, B = A[keep], B[keep]
    steady = len(A) > 0
    out: dict = {"t_end": t_end, "duration_s": span, "distance_m": dist}
    i0 = int(grid.index(np.array([t_end - STALL_WINDOW_S]))[0])
    late_speed = (x_at(n - 1) - x_at(i0)) / max(t_end - grid.time(i0), 1e-12)
    if steady:
        a0, b1 = A[0], B[-1]
        out["speed_mps"] = float((x_at(b1) - x_at(a0)) / (grid.time(b1) - grid.time(a0)))
    else:
        out["speed_mps"] = dist / span if span > 0 else 0.0
    ta, tb = t_strike(A), t_strike(B)
    periods = tb - ta
    out["n_strides"] = len(A)
    out["cycle_period_s"] = float(periods.mean()) if len(periods) else None
    out["cadence_steps_per_min"] = float(120.0 / periods.mean()) if len(periods) else None
    out["stride_length_m"] = float(np.mean(x_at(B) - x_at(A))) if steady else None
    last = periods[-CV_STRIDES:]
    out["cycle_period_cv"] = float(last.std() / last.mean()) if len(last) >= 2 else None
    if steady:
        lo, hi = int(A[0]), int(B[-1])
        cr, cl = feet["r"][0], feet["l"][0]
        out["stance_fraction"] = float(0.5 * (_count(cr, lo, hi) / (hi - lo)
                                              + _count(cl, lo, hi) / (hi - lo)))
        both = _runs(at, foot_contact(loaded, "r")[0] & foot_contact(loaded, "l")[0], n)
        out["double_support_fraction"] = float(_count(both, lo, hi) / (hi - lo))
        # step times: right strike -> next left strike (left step) and left -> next right
        steps_l, steps_r = [], []
        ls = t_strike(feet["l"][1])
        for a, b in zip(ta, tb):
            mid = ls[(ls > a) & (ls < b)]
            if len(mid):
                steps_l.append(mid[0] - a)
                steps_r.append(b - mid[0])
        if steps_l:
            tl, tr = float(np.mean(steps_l)), float(np.mean(steps_r))
            out["step_time_left_s"], out["step_time_right_s"] = tl, tr
            out["step_asymmetry"] = abs(tl - tr) / (0.5 * (tl + tr))
        else:
            out["step_time_left_s"] = out["step_time_right_s"] = out["step_asymmetry"] = None
        t_lo, t_hi = grid.time(lo), grid.time(hi)
        hf = [h for s in SIDES for tt, h in zip(grid.time(feet[s][1]), feet[s][2])
              if t_lo <= tt <= t_hi]
        out["heel_first"] = bool(len(hf) > 0 and all(hf))
    else:
        for k in ("stance_fraction", "double_support_fraction", "step_asymmetry",
                  "step_time_left_s", "step_time_right_s"):
            out[k] = None
        out["heel_first"] = False
    if state is not None and steady:
        out["state_sequence_ok"] = bool(all(
            cycle_visits_states_in_order(state[last_record(np.arange(a, b))])
            for a, b in zip(A, B)))
    else:
        out["state_sequence_ok"] = False
    if diverged:
        status = "diverged"
    elif fell:
        status = "fell"
    elif late_speed < STALL_SPEED or not steady:
        status = "stalled"
    else:
        status = "walking"
    out["status"] = status
    out["late_speed_mps"] = float(late_speed)
    return out


def nan_to_none(d: dict) -> dict:
    """JSON-safe copy: non-finite floats become None."""
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


def run_metrics(res, *, transient: float = TRANSIENT_S, track=None) -> dict:
    """:func:`gait_metrics` of a :class:`taga_mj.sim.simulate.SimResult`, with gait events
    timed from its latch events at the integration step. ``track``: (t, pelvis x,
    current global state or None) of its records, for a run whose records went to disk
    as it went (:class:`taga_mj.analysis.run.RunWriter`; ``res`` then holds none)."""
    if track is None:
        track = (res.t, res.q[:, X][:, PELVIS], res.extra.get("s_g"))
    t, x_pelvis, s_g = track
    has_events = res.contact_events is not None
    return gait_metrics(
        t, x_pelvis, res.F_g, s_g,
        fell=res.status == "fell", diverged=res.status == "diverged", transient=transient,
        contact_events=res.contact_events if has_events else None,
        contact_initial=res.contact_initial if has_events else None,
        dt=res.dt if has_events else None)


# -- a run's cycle periods against a reference (the experiments' recovery) ---------------

#: Cycle periods within this fraction of the reference count as recovered / settled.
RECOVERY_TOL = 0.01


def step_foot_events(res) -> dict[str, FootEvents]:
    """Each foot's :func:`foot_events` of a run (a simulate() result, or what
    ``studies.initiation.as_result`` reads of a run folder), timed at the integration
    step ``res.dt`` over the record's span from its contact events: the one grid of the
    experiments' strikes, toe-offs and steps."""
    n = int(round((res.t[-1] - res.t[0]) / res.dt)) + 1
    t = np.arange(n) * res.dt + res.t[0]
    loaded = loaded_from_events(res.contact_initial, res.contact_events, t)
    return {s: foot_events(t, loaded, s) for s in SIDES}


def right_heel_strikes(res) -> np.ndarray:
    """Times of the right heel strikes of a run, at the integration step (those of
    :func:`step_foot_events`)."""
    return heel_strikes(float(res.t[0]), float(res.t[-1]), res.dt, res.contact_initial,
                        res.contact_events)


def heel_strikes(t0: float, t_end: float, dt: float, initial: np.ndarray,
                 events: np.ndarray, side: str = "r") -> np.ndarray:
    """Times of the heel strikes of one foot of a run recorded over [t0, t_end] at the
    integration step ``dt``, from its latch events (``initial``, ``events``: a
    SimResult's ``contact_initial`` and ``contact_events``): what
    :func:`step_foot_events` finds, in memory that does not grow with the run (the grid
    is not held; a run written as it goes needs only its first and last record time)."""
    grid, at, loaded = _step_changes(t0, t_end, dt, initial, events)
    return grid.time(_foot(at, loaded, grid.n, side)[1])


def cycle_period(strikes: np.ndarray, n: int | None = None) -> float:
    """The cycle period of a run from its right heel strikes: the mean of the last ``n``
    strike-to-strike periods (all of them when None); NaN when there is none. The one
    estimate of a cycle's period (:func:`reference_cycle`'s and the experiments'
    recovery)."""
    d = np.diff(np.asarray(strikes, dtype=float))
    if n is not None:
        d = d[-n:]
    return float(np.mean(d)) if len(d) else math.nan


def reference_cycle(strikes: np.ndarray, after: float = -math.inf, n: int | None = None,
                    periods_from: float | None = None) -> tuple[float, float]:
    """The reference cycle of an unperturbed walk from its right heel strikes: (its
    origin, the first strike at or after ``after``, from which phases are counted, NaN
    when there is none; its period, :func:`cycle_period` of the last ``n`` periods of
    the strikes at or after ``periods_from``, by default the origin). The push map's
    (from 0.5 s into the walk ahead), the stop protocol's (the origin from 0.3 s, the
    period over the whole walk ahead) and the initiation's (the last 5 periods of a walk
    from list K)."""
    s = np.asarray(strikes, dtype=float)
    later = s[s >= after]
    origin = float(later[0]) if len(later) else math.nan
    lo = origin if periods_from is None else periods_from
    return origin, cycle_period(s[s >= lo], n)


#: Heel strikes closer than this [s] to the last step counted are a foot's chatter on
#: eq. 11's springs, not a step (:func:`steps_after`).
STEP_GAP = 0.2


def steps_after(res, t0: float, *, gap: float = STEP_GAP, min_advance: float | None = None,
                t0_is_lift: bool = False) -> list[dict]:
    """The steps of a run after ``t0``: the heel strikes of either foot later than ``t0``
    (at the integration step, :func:`step_foot_events`), in time order, each at least
    ``gap`` s after the last step counted.

    ``t0_is_lift``: ``t0`` is itself a lift-off (the initiation's first toe-off) and the
    first step lands at least ``gap`` after it; otherwise (a stop's onset, an instant of
    the cycle) the first strike after ``t0`` counts. ``min_advance``: a strike counts
    only when its foot's centre moved at least this far in x [m] (either way) since the
    foot's previous toe-off (the run's start when none): a foot put down again in place
    is not a step (the stop's measure); None counts every strike (the initiation's).
    Rows: ``side``, ``t_strike``, ``t_lift`` (that toe-off), ``advance_m``."""
    if len(res.t) < 2:
        return []
    events = step_foot_events(res)
    rows = []
    for side in SIDES:
        ev = events[side]
        x = res.q[:, X][:, side_segment("foot", side)]
        offs = np.asarray(ev.toe_off_t)
        for ts in ev.strike_t:
            if ts <= t0:
                continue
            before = offs[offs < ts]
            t_off = float(before[-1]) if len(before) else float(res.t[0])
            adv = float(np.interp(ts, res.t, x) - np.interp(t_off, res.t, x))
            if min_advance is None or abs(adv) >= min_advance:
                rows.append({"side": side, "t_strike": float(ts), "t_lift": t_off,
                             "advance_m": adv})
    rows.sort(key=lambda r: r["t_strike"])
    out, last = [], (t0 if t0_is_lift else -math.inf)
    for r in rows:
        if r["t_strike"] - last >= gap:
            out.append(r)
            last = r["t_strike"]
    return out


def recovery(periods_t: np.ndarray, periods: np.ndarray, t0: float, ref: float,
             tol: float = RECOVERY_TOL) -> int | None:
    """Strides from the first cycle that starts at or after ``t0`` until the cycle
    periods are within ``tol`` of ``ref`` and stay there to the end; None if never
    (or if fewer than 3 cycles remain within tolerance at the end)."""
    after = periods_t >= t0
    p = periods[after]
    if len(p) == 0 or not math.isfinite(ref):
        return None
    ok = np.abs(p - ref) <= tol * ref
    bad = np.flatnonzero(~ok)
    first = 0 if len(bad) == 0 else int(bad[-1]) + 1
    if len(p) - first < 3:
        return None
    return first
