"""Stopping: from the limit cycle back to quiet standing.

:func:`measure` reads a stop run (a :class:`taga_mj.sim.simulate.SimResult`, e.g. the
perturbed run of :func:`taga_mj.studies.experiment.run`) from the protocol's start
``t_stop`` on (for an experiment file with ``measure = "stop"``: its first perturbation,
``exp.first_perturbation([], result.baseline)``, the onset of its u0 course; for
taga_mj/config/experiments/stop.toml 0.9175 s):

- **steps**: heel strikes of either foot after ``t_stop`` (:func:`taga_mj.analysis.gait.
  step_foot_events`, timed at the integration step from the latch events) that move that
  foot: its centre advanced more than :data:`STEP_MIN` m between its previous lift-off
  and the strike (a foot that chatters on eq. 11's springs in place is not a step), and
  at least :data:`GAP` s after the previous step counted. ``strides`` is steps / 2 (a
  stride is a right and a left step); ``t_last_step`` the last of them (``t_stop`` when
  there is none).
- **rest**: the pelvis's speed |(dx, dy)/dt| (the recorded states); ``t_rest`` the first
  record time from which it stays below ``rest_speed`` to the end of the run.
- **standing**: ``stands`` when the run did not fall (the loop's own criteria: pelvis
  below 0.6 m, trunk tilt over 45 deg, or divergence), lasted ``stand_s`` s after the
  last step, and is at rest (``t_rest`` not None and at least 1 s before the end).
  ``stood_s``: the time from the last step to the end of the run (or the fall).
- **sway** over the standing part, [max(t_last_step, t_rest) , end]: the pelvis's mean
  and largest speed, its height, the COG (eq. 20) and COP (eq. 22) x ranges and SDs, and
  the feet's stance (the right foot's x minus the left's: a split stance is allowed).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analysis.gait import step_foot_events
from ..model.body import segments as B

#: A strike counts as a step when its foot advanced at least this far [m] since it lifted.
STEP_MIN = 0.03
#: Steps closer than this [s] to the previous step are one (the springs' chatter).
GAP = 0.2
#: The pelvis counts as at rest below this speed [m/s].
REST_SPEED = 0.02
#: Standing after the last step [s] that counts as standing.
STAND_S = 10.0

_FOOT = {"r": B.FOOT_R, "l": B.FOOT_L}


def steps(res, t_stop: float, step_min: float = STEP_MIN, gap: float = GAP) -> list[dict]:
    """The steps after ``t_stop`` (the module docstring): side, strike time, the foot's
    advance [m] since its lift-off."""
    if len(res.t) < 2:
        return []
    events = step_foot_events(res)
    rows = []
    for side, seg in _FOOT.items():
        ev = events[side]
        x = res.q[:, B.X][:, seg]
        offs = np.asarray(ev.toe_off_t)
        for ts in ev.strike_t:
            if ts <= t_stop:
                continue
            before = offs[offs < ts]
            t_off = float(before[-1]) if len(before) else float(res.t[0])
            adv = float(np.interp(ts, res.t, x) - np.interp(t_off, res.t, x))
            if abs(adv) >= step_min:
                rows.append({"side": side, "t_strike": float(ts), "t_lift": t_off,
                             "advance_m": adv})
    rows.sort(key=lambda r: r["t_strike"])
    out, last = [], -math.inf
    for r in rows:
        if r["t_strike"] - last >= gap:
            out.append(r)
            last = r["t_strike"]
    return out


def pelvis_speed(res) -> np.ndarray:
    """|(dx, dy)/dt| of the pelvis at the record times [m/s]."""
    return np.hypot(res.qd[:, B.X][:, B.PELVIS], res.qd[:, B.Y][:, B.PELVIS])


def rest_time(t: np.ndarray, speed: np.ndarray, rest_speed: float = REST_SPEED,
              after: float = -math.inf) -> float | None:
    """The first time at or after ``after`` from which ``speed`` stays below
    ``rest_speed`` to the end; None when it is not below it at the end."""
    fast = np.flatnonzero((speed >= rest_speed) | ~np.isfinite(speed))
    i = 0 if len(fast) == 0 else int(fast[-1]) + 1
    if i >= len(t):
        return None
    return float(max(t[i], after)) if after > -math.inf else float(t[i])


def measure(result, t_stop: float, *, stand_s: float = STAND_S,
            rest_speed: float = REST_SPEED) -> dict[str, Any]:
    """The measures of a stop run from the protocol's start ``t_stop`` [s] on (the
    module docstring). ``result``: a SimResult (the perturbed run of an experiment)."""
    t_end = float(result.t_fall) if result.t_fall is not None else float(result.t[-1])
    fell = not result.success
    st = steps(result, t_stop)
    t_last = st[-1]["t_strike"] if st else float(t_stop)
    speed = pelvis_speed(result)
    t_rest = rest_time(result.t, speed, rest_speed) if not fell else None
    if t_rest is not None and t_rest > float(result.t[-1]) - 1.0:
        t_rest = None                       # below it only in the last second: not rest
    stood = t_end - t_last
    stands = bool(not fell and stood >= stand_s - 1e-9 and t_rest is not None)
    out: dict[str, Any] = {
        "t_stop": float(t_stop), "status": result.status, "fell": fell,
        "t_end": t_end, "t_fall": None if result.t_fall is None else float(result.t_fall),
        "steps": len(st), "strides": len(st) / 2.0,
        "step_times": [r["t_strike"] for r in st], "step_sides": [r["side"] for r in st],
        "step_advance_m": [r["advance_m"] for r in st],
        "t_last_step": t_last, "time_to_last_step_s": t_last - float(t_stop),
        "t_rest": t_rest,
        "time_to_rest_s": None if t_rest is None else max(0.0, t_rest - float(t_stop)),
        "stood_s": stood, "stands": stands, "stand_s": stand_s, "rest_speed": rest_speed,
    }
    t0 = max(t_last, t_rest if t_rest is not None else t_last)
    keep = (result.t >= t0) & (result.t <= t_end)
    if keep.sum() >= 2:
        sp = speed[keep]
        xf = result.q[keep][:, B.X]
        out["standing"] = {
            "from_s": float(t0), "to_s": t_end,
            "pelvis_speed_mean": float(np.mean(sp)), "pelvis_speed_max": float(np.max(sp)),
            "pelvis_height_m": float(np.mean(result.q[keep][:, B.Y][:, B.PELVIS])),
            "stance_m": float(np.mean(xf[:, B.FOOT_R] - xf[:, B.FOOT_L])),
        }
        for name in ("cog", "cop"):
            if name in result.extra:
                v = result.extra[name][keep, 0]
                v = v[np.isfinite(v)]
                if len(v):
                    out["standing"][f"{name}_x_range_mm"] = 1e3 * float(np.ptp(v))
                    out["standing"][f"{name}_x_sd_mm"] = 1e3 * float(np.std(v))
    return out


def describe(m: dict[str, Any]) -> str:
    """One line of the measures ``m`` (:func:`measure`) for the command line."""
    line = (f"stop: from {m['t_stop']:.3f} s, {m['steps']} steps ({m['strides']:g} strides), "
            f"the last at {m['t_last_step']:.3f} s")
    if m["fell"]:
        return line + f"; fell at {m['t_end']:.2f} s ({m['status']}), {m['stood_s']:.2f} s after it"
    line += ("; at rest (pelvis below "
             f"{m['rest_speed']:g} m/s) from {m['t_rest']:.2f} s" if m["t_rest"] is not None
             else "; not at rest at the end")
    line += (f"; stands {m['stood_s']:.1f} s after the last step" if m["stands"] else
             f"; does not stand {m['stand_s']:g} s ({m['stood_s']:.1f} s after the last step)")
    s = m.get("standing")
    if s:
        line += (f"; stance {s['stance_m']:+.2f} m (right foot minus left), pelvis "
                 f"{s['pelvis_height_m']:.3f} m high")
        if "cog_x_range_mm" in s:
            line += f", COG x range {s['cog_x_range_mm']:.1f} mm"
        if "cop_x_range_mm" in s:
            line += f", COP x range {s['cop_x_range_mm']:.1f} mm"
    return line
