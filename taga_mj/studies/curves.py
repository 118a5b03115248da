"""Speed and entrainment curves: ``taga-mj experiment curves``.

* Speed against the tonic input u0 (Taga 1995, part II: u0 alone sets the speed):
  from the default gait's limit cycle, u0 ramped from 6 to each value of
  :data:`U0_GRID` over 2 s (starting 2 s in) and walked ``duration`` s; the speed,
  cycle period and stride length of the steady strides (after 10 s), and where it
  falls; the walking range counts converged walks only (CV below 1 %). A step change instead of the ramp is the ``speed-u0`` sweep experiment.
* Entrainment: a rhythmic input of each period of :data:`PERIOD_GRID` (amplitude
  :data:`AMPLITUDE`, to the hip oscillators as in the ``entrainment`` experiment,
  from 5 s on); locked when the cycle periods come within 1 % of the input's period
  and stay there (:func:`taga_mj.studies.experiment.recovery`).

Every point is an experiment (:mod:`taga_mj.studies.experiment`), run on the sweep's workers
(:class:`taga_mj.studies.pool.Workers`); they share one settle to the limit cycle per process.
Writes ``curves.json`` and ``curves.png``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import experiment as E
from ..files import atomic_write, save_json
from .pool import Workers

U0_GRID = tuple(np.round(np.arange(3.0, 12.01, 0.5), 2))
PERIOD_GRID = tuple(np.round(np.arange(0.90, 1.401, 0.02), 3))
AMPLITUDE = 1.0
DURATION = 30.0
#: A walk counts in the u0 range when its steady cycle-period CV is below this.
CONVERGED_CV = 0.01


def _speed(u0: float) -> dict[str, Any]:
    exp = E.from_dict({"name": f"u0-{u0:g}", "duration": DURATION,
                       "start": {"from": "limit_cycle"},
                       "u0": {"course": [[0.0, 6.0], [2.0, 6.0], [4.0, u0]]}})
    p = E.run(exp).summary["perturbed"]
    walks = p["status"] == "walking"
    return {"u0": u0, "status": p["status"], "t_fall": p["t_fall"],
            "speed_mps": p["speed_mps"] if walks else None,
            "cycle_period_s": p["cycle_period_s"] if walks else None,
            "stride_length_m": p["stride_length_m"] if walks else None,
            "cycle_period_cv": p["cycle_period_cv"] if walks else None}


def _entrain(period: float) -> dict[str, Any]:
    exp = E.from_dict({"name": f"entrain-{period:g}", "duration": DURATION,
                       "start": {"from": "limit_cycle"},
                       "periodic": [{"neurons": ["hip_flex_r", "hip_ext_l"], "amplitude": AMPLITUDE,
                                     "period": period, "t_on": 5.0},
                                    {"neurons": ["hip_ext_r", "hip_flex_l"], "amplitude": AMPLITUDE,
                                     "period": period, "phase": math.pi, "t_on": 5.0}]})
    p = E.run(exp).summary["perturbed"]
    return {"input_period_s": period, "status": p["status"], "locked": p.get("locked", False),
            "cycle_period_s": p["final_period_s"] if p["status"] == "walking" else None}


def _job(job):
    kind, x = job
    return kind, (_speed(x) if kind == "speed" else _entrain(x))


def _ranges(xs, ok) -> list[list[float]]:
    """Contiguous runs of grid values where ``ok``, as [first, last]."""
    out, cur = [], None
    for x, o in zip(xs, ok):
        if o:
            cur = [x, x] if cur is None else [cur[0], x]
        elif cur is not None:
            out.append(cur)
            cur = None
    if cur is not None:
        out.append(cur)
    return out


def run(*, jobs: int | None = None, progress: bool = True) -> dict[str, Any]:
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)
    t0 = time.perf_counter()
    todo = [("speed", float(u)) for u in U0_GRID] + [("entrain", float(T)) for T in PERIOD_GRID]
    speed, entrain = [], []
    with Workers(jobs) as workers:
        for i, (kind, r) in enumerate(workers.ordered(_job, todo), 1):
            (speed if kind == "speed" else entrain).append(r)
            say(f"[{i}/{len(todo)} {time.perf_counter() - t0:4.0f} s] {kind} "
                f"{r.get('u0', r.get('input_period_s'))}: {r['status']}"
                + (f", locked {r['locked']}" if kind == "entrain" else ""))
    walking = [r["status"] == "walking" and r["cycle_period_cv"] is not None
               and r["cycle_period_cv"] < CONVERGED_CV for r in speed]
    return {"duration_s": DURATION, "amplitude": AMPLITUDE,
            "speed": speed, "u0_walking_ranges": _ranges([r["u0"] for r in speed], walking),
            "entrainment": entrain,
            "locked_period_ranges": _ranges([r["input_period_s"] for r in entrain],
                                            [r["locked"] for r in entrain]),
            "wall_s": time.perf_counter() - t0}


def plot(result: dict[str, Any], path: Path) -> None:
    import matplotlib          # deferred: loaded only to draw (Agg, no display)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    sp = [r for r in result["speed"] if r["speed_mps"] is not None]
    fell = [r["u0"] for r in result["speed"] if r["speed_mps"] is None]
    u = [r["u0"] for r in sp]
    ax[0].plot(u, [r["speed_mps"] for r in sp], "o-", label="speed [m/s]")
    ax[0].plot(u, [r["stride_length_m"] for r in sp], "s-", label="stride [m]")
    ax[0].plot(fell, [0.0] * len(fell), "kx", label="falls")
    ax[0].set_xlabel("u0")
    ax[0].legend()
    ax[1].plot(u, [r["cycle_period_s"] for r in sp], "o-")
    ax[1].set_xlabel("u0")
    ax[1].set_ylabel("cycle period [s]")
    en = result["entrainment"]
    T = [r["input_period_s"] for r in en]
    ax[2].plot(T, T, "k--", lw=0.8, label="input period")
    for locked, mk, lab in ((True, "o", "locked"), (False, "x", "not locked")):
        pts = [(r["input_period_s"], r["cycle_period_s"]) for r in en
               if r["locked"] == locked and r["cycle_period_s"] is not None]
        if pts:
            ax[2].plot(*zip(*pts), mk, label=lab)
    ax[2].set_xlabel("input period [s]")
    ax[2].set_ylabel("cycle period [s]")
    ax[2].legend()
    fig.suptitle("Speed against u0 (set on the limit cycle) and entrainment by a rhythmic input")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110), suffix=".png")
    plt.close(fig)


def main(out: Path, *, jobs: int | None = None) -> int:
    result = run(jobs=jobs)
    save_json(out / "curves.json", result)
    plot(result, out / "curves.png")
    print(f"walks at u0 in {result['u0_walking_ranges']}; locks to input periods in "
          f"{result['locked_period_ranges']} s")
    print(f"wrote {out / 'curves.json'}, {out / 'curves.png'} ({result['wall_s']:.0f} s)")
    return 0
