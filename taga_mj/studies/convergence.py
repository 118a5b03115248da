"""``taga-mj experiment convergence``: whether walk/fall outcomes converge with the step.

For each scheme (MuJoCo native RK4 and implicitfast, MuJoCo coupled, the reference
engine) and each switching mode (``sim.switching`` held or located), one sweep of a
parameter from list K (:data:`PARAM`, :data:`N_POINTS` values over :data:`RANGE`, the
published values otherwise) at each step of :data:`DTS`, 10 s walks. Outcome: walks
(no fall in 10 s) or falls. Reported per scheme and mode:

* the fraction of points whose outcome at 0.25 ms (and at 0.125 ms) is the one at
  0.0625 ms (the issue's goal: at least 95 % with the default settings);
* the walkers at 0.0625 ms, and whether two schemes' walkers agree;
* the wall time per simulated second of each sweep (this machine at that moment; the
  ratios of ``taga-mj bench`` are the comparable figures).

Every sweep runs on the sweep machinery (:func:`taga_mj.studies.sweep.run_sweep`: each run
written as it finishes, ``--jobs``, ``--resume``); OUT/<scheme>-<mode>/ holds each
sweep's runs and summary, OUT/convergence.json and .md the table.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..files import write_analysis
from ..errors import ConfigError
from ..config.load import load_config
from ..config.params import SWITCHING
from ..sim.engines.factory import Scheme
from .sweep import EXIT_INTERRUPTED, WalkTask, run_sweep

#: The swept parameter, its range and number of points (list K, base configuration
#: ``paper``: the default configuration is one point of it, q6 = 2.7).
PARAM = "sensory.q6"
RANGE = (2.4, 3.2)
N_POINTS = 81
DTS = (0.00025, 0.000125, 0.0000625)
DURATION = 10.0
#: (name, scheme) of the schemes; each runs with either switching (``sim.switching`` in
#: the task's overrides, as the sweeps' records have it).
SCHEMES: tuple[tuple[str, Scheme], ...] = (
    ("native_rk4", Scheme(mode="native")),
    ("coupled", Scheme(mode="coupled")),
    ("reference", Scheme(engine="reference")),
    ("native_implicitfast", Scheme(mode="native", integrator="implicitfast")),
)


def values(n: int = N_POINTS, lo: float = RANGE[0], hi: float = RANGE[1]) -> list[float]:
    """The swept values (rounded to 1e-9, so that ids and files are stable)."""
    return [round(float(v), 9) for v in np.linspace(lo, hi, n)]


def sweep_spec(vals: Sequence[float], dts: Sequence[float] = DTS) -> dict[str, Any]:
    """The grid of one scheme and mode: every value at every step (value slowest)."""
    return {"grid": {PARAM: list(vals), "sim.dt": list(dts)}}


def outcomes(rows: Sequence[dict]) -> dict[float, dict[float, bool]]:
    """{value: {dt: walked 10 s}} from a sweep summary's rows (errors left out)."""
    out: dict[float, dict[float, bool]] = {}
    for r in rows:
        if r.get("status") != "ok":
            continue
        out.setdefault(float(r[PARAM]), {})[float(r["sim.dt"])] = r.get("result.t_fall") is None
    return out


def agreement(res: dict[float, dict[float, bool]], dt: float, ref: float) -> tuple[int, int]:
    """(agreeing, compared): points whose outcome at ``dt`` is the one at ``ref``."""
    both = [v for v in res.values() if dt in v and ref in v]
    return sum(v[dt] == v[ref] for v in both), len(both)


def run(out: Path, *, jobs: int | None = None, resume: bool = False,
        schemes: Sequence[str] | None = None, modes: Sequence[str] = SWITCHING,
        n_points: int = N_POINTS, duration: float = DURATION,
        dts: Sequence[float] = DTS, config: str = "paper",
        sets: Sequence[str] = (), contact: str = "paper") -> dict[str, Any]:
    """Every (scheme, mode) sweep into OUT/<scheme>-<mode>/; returns the table's data.
    ``contact="mujoco"``: the MuJoCo schemes on MuJoCo's own contact (the reference
    engine, which has eq. 11's only, and native with located switching, which mj_step
    cannot split at a crossing, are left out)."""
    names = [n for n, _ in SCHEMES]
    chosen = list(schemes) if schemes else names
    for n in chosen:
        if n not in names:
            raise ConfigError(f"--schemes: {n!r} is not one of {', '.join(names)}")
    for md in modes:
        if md not in SWITCHING:
            raise ConfigError(f"--modes: {md!r} is not one of {', '.join(SWITCHING)}")
    load_config(config, list(sets))                  # a bad --set is refused here
    vals = values(n_points)
    t0 = time.time()
    table: dict[str, Any] = {"param": PARAM, "values": vals, "dts": list(dts),
                             "duration_s": duration, "config": config, "sets": list(sets),
                             "contact": contact, "rows": []}
    walkers: dict[str, list[float]] = {}
    for name, scheme in SCHEMES:
        if name not in chosen or (contact != "paper" and scheme.engine == "reference"):
            continue
        if contact != "paper":
            scheme = dataclasses.replace(scheme, contact=contact)
        for md in modes:
            if contact != "paper" and scheme.mode == "native" and md == "located":
                continue
            task = WalkTask(config=config, duration=duration, scheme=scheme,
                            sets=tuple(sets) + (f"sim.switching={md}",), transient=5.0)
            print(f"convergence: {name}, switching {md}: {len(vals)} x {len(dts)} walks of "
                  f"{duration:g} s", file=sys.stderr)
            summ = run_sweep(task, sweep_spec(vals, dts), out / f"{name}-{md}", jobs=jobs,
                             resume=resume)
            res = outcomes(summ["rows"])
            fine = min(dts)
            row: dict[str, Any] = {"scheme": name, "switching": md}
            for dt in dts:
                if dt == fine:
                    continue
                a, n = agreement(res, dt, fine)
                row[f"agree_{dt * 1e3:g}ms"] = a / n if n else None
                row[f"n_{dt * 1e3:g}ms"] = n
            for dt in dts:
                row[f"walkers_{dt * 1e3:g}ms"] = sum(v.get(dt, False) for v in res.values())
            walk_fine = sorted(k for k, v in res.items() if v.get(fine))
            walkers[f"{name}-{md}"] = walk_fine
            row["wall_per_sim_s"] = {f"{dt * 1e3:g}ms": _wall_per_s(summ["rows"], dt)
                                     for dt in dts}
            row["sim_s"], row["wall_s"] = _totals(summ["rows"])
            table["rows"].append(row)
    keys = sorted(walkers)
    table["walkers_fine"] = walkers
    table["same_walkers_fine"] = {f"{a} | {b}": walkers[a] == walkers[b]
                                  for i, a in enumerate(keys) for b in keys[i + 1:]}
    table["wall_s"] = time.time() - t0
    return table


def _totals(rows: Sequence[dict], dt: float | None = None) -> tuple[float, float]:
    """(simulated s, wall s of the simulations) over the finished runs (at ``dt`` only,
    when given)."""
    ok = [r for r in rows if r.get("status") == "ok"
          and (dt is None or float(r["sim.dt"]) == dt)]
    return (sum((r.get("result.t_end") or 0.0) for r in ok),
            sum((r.get("result.sim_wall_s") or 0.0) for r in ok))


def _wall_per_s(rows: Sequence[dict], dt: float) -> float | None:
    sim, wall = _totals(rows, dt)
    return wall / sim if sim > 0 else None


def markdown(t: dict[str, Any]) -> str:
    """The table: per scheme and mode, agreement with the finest step, walkers, cost."""
    dts = t["dts"]
    fine = min(dts)
    coarse = [d for d in dts if d != fine]
    head = (["scheme", "switching"] + [f"agree {d * 1e3:g} vs {fine * 1e3:g} ms" for d in coarse]
            + [f"walkers at {d * 1e3:g} ms" for d in dts]
            + [f"wall per sim s at {d * 1e3:g} ms" for d in dts])
    lines = [f"{t['param']} from list K over {len(t['values'])} values "
             f"{t['values'][0]:g}..{t['values'][-1]:g} (base `{t['config']}`"
             + (f", {' '.join(t['sets'])}" if t["sets"] else "") + f"), {t['duration_s']:g} s walks.",
             "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in t["rows"]:
        cells = [r["scheme"], r["switching"]]
        for d in coarse:
            a = r.get(f"agree_{d * 1e3:g}ms")
            cells.append("-" if a is None else f"{100 * a:.1f} % of {r[f'n_{d * 1e3:g}ms']}")
        cells += [str(r[f"walkers_{d * 1e3:g}ms"]) for d in dts]
        cells += ["-" if r["wall_per_sim_s"][f"{d * 1e3:g}ms"] is None
                  else f"{r['wall_per_sim_s'][f'{d * 1e3:g}ms']:.3f} s" for d in dts]
        lines.append("| " + " | ".join(cells) + " |")
    same = [k for k, v in t["same_walkers_fine"].items() if v]
    lines += ["", f"Identical walker sets at {fine * 1e3:g} ms: "
              + (", ".join(same) if same else "none")]
    return "\n".join(lines)


def main(out: Path, *, jobs: int | None = None, resume: bool = False,
         sets: Sequence[str] = ()) -> int:
    """``taga-mj experiment convergence``: run, write OUT/convergence.json and .md
    (``sets``: --set overrides applied to every run)."""
    try:
        t = run(out, jobs=jobs, resume=resume, sets=sets)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    write_analysis(out, "convergence", t, markdown(t))
    return 0
