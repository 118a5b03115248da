"""Gait events and gait metrics: the definitions, written once.

Every later analysis (figures, human comparison, perturbations, stability)
uses these functions, so that a "stride" or a "heel strike" means one thing.

Definitions (issue 4):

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
    contact, heel = foot_contact(loaded, side)
    c = contact.astype(np.int8)
    rise = np.flatnonzero(np.diff(c) == 1) + 1       # airborne at i-1, contact at i
    fall = np.flatnonzero(np.diff(c) == -1)          # contact at i, airborne at i+1
    strike = rise.copy()
    for n, i in enumerate(rise):
        end = fall[fall >= i]
        stop = int(end[0]) + 1 if len(end) else len(t)
        h = np.flatnonzero(heel[i:stop])
        if len(h):
            strike[n] = i + h[0]
    return FootEvents(strike, t[strike], strike == rise, fall, t[fall], contact)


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


def gait_metrics(t: np.ndarray, x_pelvis: np.ndarray, F_g: np.ndarray,
                 s_g: np.ndarray | None = None, *, fell: bool = False,
                 diverged: bool = False, transient: float = TRANSIENT_S,
                 contact_events: np.ndarray | None = None,
                 contact_initial: np.ndarray | None = None, dt: float | None = None) -> dict:
    """The gait metrics of a run (see the module docstring for the definitions).

    Args:
      t: (n,) sample times [s]; x_pelvis: (n,) pelvis x [m];
      F_g: (n, 4, 2) ground forces; s_g: (n, 6) global states, or None.
      fell, diverged: how the run ended (its status wins over "walking").
      contact_events, contact_initial, dt: a run's latch events and the
        integration step; when given, gait events are timed on a grid of ``dt``
        (0.25 ms) instead of the samples ``t``. Pelvis x and s_g are then
        interpolated (x) or looked up (s_g) at that grid.
    Returns:
      A dict with ``status``, ``distance_m``, ``speed_mps``, ``n_strides``,
      ``cycle_period_s``, ``stride_length_m``, ``stance_fraction``,
      ``double_support_fraction``, ``step_asymmetry``, ``heel_first``,
      ``cycle_period_cv``, ``state_sequence_ok``, ``cadence_steps_per_min``.
      Cycle metrics are None where there are no cycles.
    """
    t = np.asarray(t)
    t0, t_end = float(t[0]), float(t[-1])
    span = t_end - t0
    dist = float(x_pelvis[-1] - x_pelvis[0])
    if contact_events is not None:
        tf = t0 + np.arange(int(round(span / dt)) + 1) * dt
        loaded = loaded_from_events(contact_initial, contact_events, tf)
        x_pelvis = np.interp(tf, t, x_pelvis)
        if s_g is not None:
            s_g = np.asarray(s_g)[np.clip(np.searchsorted(t, tf, side="right") - 1, 0, len(t) - 1)]
        t = tf
    else:
        loaded = loaded_from_forces(F_g)
    ev = {s: foot_events(t, loaded, s) for s in SIDES}
    r_strikes = ev["r"].strike_idx
    # each strike's time: the heel's own touchdown event where the run has one (off the
    # grid with located switching, taga_mj.sim.switching), else the grid time
    t_strike = t.copy()
    if contact_events is not None:
        for side in SIDES:
            idx = ev[side].strike_idx
            t_strike[idx] = strike_times(t[idx], contact_events, FEET[side][0], dt)
    cycles = [(a, b) for a, b in zip(r_strikes[:-1], r_strikes[1:])]
    if t_end > transient:
        steady = [(a, b) for a, b in cycles if t[a] >= transient]
    else:
        steady = cycles
    out: dict = {"t_end": t_end, "duration_s": span, "distance_m": dist}
    window = t >= t_end - STALL_WINDOW_S
    i0 = int(np.flatnonzero(window)[0])
    late_speed = (x_pelvis[-1] - x_pelvis[i0]) / max(t_end - t[i0], 1e-12)
    if steady:
        a0, b1 = steady[0][0], steady[-1][1]
        out["speed_mps"] = float((x_pelvis[b1] - x_pelvis[a0]) / (t[b1] - t[a0]))
    else:
        out["speed_mps"] = dist / span if span > 0 else 0.0
    periods = np.array([t_strike[b] - t_strike[a] for a, b in steady])
    out["n_strides"] = len(steady)
    out["cycle_period_s"] = float(periods.mean()) if len(periods) else None
    out["cadence_steps_per_min"] = float(120.0 / periods.mean()) if len(periods) else None
    out["stride_length_m"] = (float(np.mean([x_pelvis[b] - x_pelvis[a] for a, b in steady]))
                              if steady else None)
    last = periods[-CV_STRIDES:]
    out["cycle_period_cv"] = float(last.std() / last.mean()) if len(last) >= 2 else None
    cr, cl = ev["r"].contact, ev["l"].contact
    if steady:
        sl = slice(steady[0][0], steady[-1][1])
        out["stance_fraction"] = float(0.5 * (cr[sl].mean() + cl[sl].mean()))
        out["double_support_fraction"] = float((cr[sl] & cl[sl]).mean())
        # step times: right strike -> next left strike (left step) and left -> next right
        steps_l, steps_r = [], []
        ls = t_strike[ev["l"].strike_idx]
        for a, b in steady:
            mid = ls[(ls > t_strike[a]) & (ls < t_strike[b])]
            if len(mid):
                steps_l.append(mid[0] - t_strike[a])
                steps_r.append(t_strike[b] - mid[0])
        if steps_l:
            tl, tr = float(np.mean(steps_l)), float(np.mean(steps_r))
            out["step_time_left_s"], out["step_time_right_s"] = tl, tr
            out["step_asymmetry"] = abs(tl - tr) / (0.5 * (tl + tr))
        else:
            out["step_time_left_s"] = out["step_time_right_s"] = out["step_asymmetry"] = None
        t_lo, t_hi = t[steady[0][0]], t[steady[-1][1]]
        hf = [h for s in SIDES for tt, h in zip(ev[s].strike_t, ev[s].heel_first)
              if t_lo <= tt <= t_hi]
        out["heel_first"] = bool(len(hf) > 0 and all(hf))
    else:
        for k in ("stance_fraction", "double_support_fraction", "step_asymmetry",
                  "step_time_left_s", "step_time_right_s"):
            out[k] = None
        out["heel_first"] = False
    if s_g is not None and steady:
        k = current_global_state(np.asarray(s_g))
        out["state_sequence_ok"] = bool(all(cycle_visits_states_in_order(k[a:b])
                                            for a, b in steady))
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


def run_metrics(res, *, transient: float = TRANSIENT_S) -> dict:
    """:func:`gait_metrics` of a :class:`taga_mj.sim.simulate.SimResult`, with gait events
    timed from its latch events at the integration step."""
    has_events = res.contact_events is not None and len(res.t) > 1
    return gait_metrics(
        res.t, res.q[:, X][:, PELVIS], res.F_g, res.extra.get("s_g"),
        fell=res.status == "fell", diverged=res.status == "diverged", transient=transient,
        contact_events=res.contact_events if has_events else None,
        contact_initial=res.contact_initial if has_events else None,
        dt=res.dt if has_events else None)
