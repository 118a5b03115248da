"""Gait initiation from quiet standing (issue 19, item 2): what a start is measured by.

An initiation experiment (``taga-mj experiment initiation``: the shipped
``taga_mj/config/experiments/initiation.toml``, found by ``scripts/initiation_robust.py``)
starts from quiet standing (:mod:`taga_mj.studies.standing`, ``start.from =
"standing"``) and applies a protocol of descending commands: a u0 time course, brief
inputs to chosen oscillators, the posture term's lean and release. Its file says
``measure = "initiation"``, and :func:`measure` adds to the experiment's summary
(``experiment.json``, key ``"initiation"``):

* the first toe-off ``t_first_toe_off`` (either foot; the start of walking);
* ``strides_to_cycle``: right-heel-strike cycles from the first toe-off until the cycle
  periods are within 1 % (:data:`TOLERANCE`) of the steady period of the configuration
  walking from list K, and stay there to the end
  (:func:`taga_mj.studies.experiment.recovery`), with ``t_cycle_from_toe_off``, the time
  from the first toe-off to the start of that stride; ``steady_period_s`` is the
  reference, the mean of the last 5 periods of 30 s from list K on the same scheme
  (:func:`steady_period`);
* ``steps``: the first five steps after the first toe-off: step k ends at the k-th heel
  strike (either foot, 0.2 s apart at least: :data:`STEP_GAP`) and starts at the one
  before (the first at the toe-off); its speed is the pelvis's advance over its time;
* ``apa``: the anticipatory postural adjustment, the COP (eq. 22) and COG (eq. 20) in x
  before the first toe-off: at the protocol's start, the COP's least value and when, at
  the toe-off; ``cop_back_mm`` > 0 when the COP moves backward first, as in people.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..analysis.gait import recovery, right_heel_strikes, step_foot_events
from ..config.load import load_config
from ..model.body import segments as B
from ..model.neural.controller import NeuralController
from ..sim.engines.factory import Scheme
from ..sim.simulate import simulate

#: The cycle is reached when the periods are within this fraction of the steady one.
TOLERANCE = 0.01
#: Heel strikes closer than this [s] to the last one counted are a foot's chatter on
#: eq. 11's springs, not a step.
STEP_GAP = 0.2
#: How many steps :func:`steps` reports.
N_STEPS = 5


def as_result(run):
    """What the measures read of a run folder's :class:`~taga_mj.analysis.run.Run`
    (``trajectory.npz``): its records, contact events and step, as a simulate() result
    holds them."""
    a = run.arrays
    return SimpleNamespace(t=a["t"], q=a["q"], dt=run.cfg.sim.dt, extra=a,
                           contact_initial=a["contact_initial"],
                           contact_events=a["contact_events"])


def first_toe_off(r) -> float:
    """The first toe-off of either foot of ``r`` (NaN if none)."""
    if not len(r.contact_events):
        return math.nan
    offs = np.concatenate([ev.toe_off_t for ev in step_foot_events(r).values()])
    return float(offs.min()) if len(offs) else math.nan


def step_strikes(r, t0: float, gap: float = STEP_GAP) -> list[tuple[float, str]]:
    """The heel strikes (time, side) of either foot after ``t0`` that are steps: each at
    least ``gap`` s after the last one counted."""
    strikes = sorted((float(x), side) for side, ev in step_foot_events(r).items()
                     for x in ev.strike_t)
    out, last = [], t0
    for ts, side in strikes:
        if ts > t0 and ts - last >= gap:
            out.append((ts, side))
            last = ts
    return out


def steps(r, t0: float, n: int = N_STEPS) -> list[dict[str, Any]]:
    """The first ``n`` steps after ``t0`` (the first toe-off): side, the strike that ends
    it, its duration and speed (the pelvis's x advance over it / its time)."""
    xp = r.q[:, B.X][:, B.PELVIS]
    out, prev = [], t0
    for ts, side in step_strikes(r, t0)[:n]:
        dx = float(np.interp(ts, r.t, xp) - np.interp(prev, r.t, xp))
        out.append({"side": side, "t_strike": ts, "duration_s": ts - prev,
                    "length_m": dx, "speed_mps": dx / (ts - prev)})
        prev = ts
    return out


def apa(r, t0: float) -> dict[str, float]:
    """The COP (eq. 22) and COG (eq. 20) in x [mm] before ``t0`` (the first toe-off):
    at the start, the COP's least value and when, and at ``t0``; ``cop_back_mm`` is how
    far the COP moved backward from the start."""
    cop, cog = r.extra["cop"][:, 0], r.extra["cog"][:, 0]
    before = (r.t <= t0) & np.isfinite(cop)
    idx = np.flatnonzero(before)
    i = int(idx[np.argmin(cop[before])])
    j = int(idx[-1])
    return {"cop_start_mm": 1e3 * float(cop[0]), "cop_min_mm": 1e3 * float(cop[i]),
            "t_cop_min": float(r.t[i]), "cop_at_toe_off_mm": 1e3 * float(cop[j]),
            "cop_back_mm": 1e3 * float(cop[0] - cop[i]),
            "cog_start_mm": 1e3 * float(cog[0]), "cog_at_toe_off_mm": 1e3 * float(cog[j]),
            "cog_at_cop_min_mm": 1e3 * float(cog[i])}


def steady_period(config: str, scheme: Scheme, dt: float | None = None,
                  duration: float = 30.0) -> float:
    """The steady cycle period of ``config`` on ``scheme``: ``duration`` s from list K,
    the mean of its last 5 right-heel-strike periods."""
    cfg = load_config(config, default="default")
    if dt is not None:
        cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, dt=dt))
    cfg = scheme.configure(cfg)
    r = simulate(scheme.make_engine(cfg), NeuralController(cfg), duration)
    return float(np.mean(np.diff(right_heel_strikes(r))[-5:]))


def strides_to_cycle(r, t0: float, ref: float, tol: float = TOLERANCE,
                     until: float = math.inf) -> tuple[int | None, float | None]:
    """Right-heel-strike strides from the first one at or after ``t0`` until the cycle
    periods are within ``tol`` of ``ref`` to the end (or to ``until``, a stop's onset),
    and the time from ``t0`` to the start of that stride; (None, None) if never or ``r``
    fell."""
    if not r.success or not math.isfinite(t0):
        return None, None
    s = right_heel_strikes(r)
    s = s[s <= until]
    periods = np.diff(s)
    k = recovery(s[:-1], periods, t0, ref, tol) if len(periods) else None
    if k is None:
        return None, None
    after = s[:-1][s[:-1] >= t0]
    return k, float(after[k] - t0)


def describe(m: dict[str, Any]) -> str:
    """One line of the measures ``m`` (:func:`measure`) for the command line."""
    if m["t_first_toe_off"] is None:
        return f"initiation: no toe-off ({m['status']})"
    line = f"initiation: first toe-off at {m['t_first_toe_off']:.3f} s; "
    if m["reached_cycle"]:
        line += (f"the steady cycle ({m['steady_period_s']:.4f} s) {m['strides_to_cycle']} "
                 f"strides ({m['t_cycle_from_toe_off']:.2f} s) after it")
    else:
        line += f"the steady cycle not reached ({m['status']}"
        line += f", fell at {m['t_fall']:.2f} s)" if m["t_fall"] is not None else ")"
    if m.get("steps"):
        line += "; step speeds " + ", ".join(f"{s['speed_mps']:.2f}" for s in m["steps"]) + " m/s"
    if m.get("apa"):
        a = m["apa"]
        line += (f"; the COP {'back' if a['cop_back_mm'] > 0 else 'forward'} "
                 f"{abs(a['cop_back_mm']):.1f} mm before the toe-off")
    return line


def measure(r, ref: float, until: float = math.inf) -> dict[str, Any]:
    """The initiation measures of the run ``r`` (the module docstring) against the steady
    period ``ref`` [s], its cycles counted up to ``until`` [s] (a stop's onset)."""
    t0 = first_toe_off(r)
    out: dict[str, Any] = {"status": r.status, "t_fall": r.t_fall, "steady_period_s": ref,
                           "t_first_toe_off": t0 if math.isfinite(t0) else None}
    k, t_k = strides_to_cycle(r, t0, ref, until=until)
    out.update(strides_to_cycle=k, t_cycle_from_toe_off=t_k, reached_cycle=k is not None)
    if math.isfinite(t0):
        out["steps"] = steps(r, t0)
        out["apa"] = apa(r, t0)
    return out
