"""The paper's robustness claim (section 5), measured: ``taga-mj experiment robustness``.

Taga (1995) reports that the limit cycle stayed stable when a whole group of
parameters was scaled together: the neural connections J(c) from -50 % to +100 %,
the sensory inputs J(e) -15 % to +35 %, the impedance J(f) -20 % to +50 %, the
rhythmic force coefficients J(d) and the time constants tau, tau' of J(b) +-10 %;
and that it was robust against a small change in the initial conditions.

For each group, scaled by a factor s (every value of the group times s), this
finds the range of s around 1 that still walks (:func:`walks`: no fall in
``horizon`` s and a converged cycle), by expanding outward from 1 until a factor
fails and then bisecting between the last factor that walks and the first that
does not, to :data:`TOLERANCE` (1 % of the published values), on each side and
from two starts:

* ``limit_cycle``: the unchanged gait's state after ``settle`` s from list K; the
  scaled group applies from there on (is the limit cycle maintained?);
* ``list_K``: list K's initial conditions (does the changed model find a gait?).

Bisection assumes one interval. From the limit cycle that holds for every group
tried; from list K the outcome is not monotonic in s (a factor can walk between
two that fall, as the diagnosis of models/README.md found for the contact), so
``list_K``'s range is the interval around 1 that bisection brackets, and the
factors tried are recorded with their outcome in ``robustness.json``.

The initial conditions: ``n`` seeded random perturbations of list K's angles
(N(0, sigma) rad) and angular velocities (N(0, 10 sigma) rad/s) at each stated
sigma; a perturbed start reaches the same cycle when it walks and its period is
within 1 % of the unperturbed start's.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.gait import run_metrics
from ..config.params import Config, apply_overrides
from ..files import write_analysis
from ..model.neural.controller import NeuralController
from ..sim.simulate import settled_state, simulate
from . import common
from .pool import Workers

#: group label -> (configuration group, fields scaled together, the paper's range).
GROUPS: dict[str, tuple[str, tuple[str, ...], tuple[float, float]]] = {
    "connections (c)": ("connections", ("w_hip_lr", "w_knee_lr", "w_ankle_lr", "w_trunk_hip",
                                        "w1", "w2"), (0.5, 2.0)),
    "sensory inputs (e)": ("sensory", tuple(f"q{i}" for i in range(1, 9)), (0.85, 1.35)),
    "impedance (f)": ("impedance", tuple(f"pi{i}" for i in range(1, 8)), (0.8, 1.5)),
    "rhythmic force (d)": ("rhythmic", tuple(f"p{i}" for i in range(1, 19)), (0.9, 1.1)),
    "time constants (b)": ("oscillator", ("tau_trunk", "tau_limb", "tau_prime_trunk",
                                          "tau_prime_limb"), (0.9, 1.1)),
}
STARTS = ("limit_cycle", "list_K")
#: Width of the final bracket, in factor units (1 % of the published values).
TOLERANCE = 0.01
#: Largest factor tried above 1 and smallest below (a bound on the expansion).
FACTOR_MAX, FACTOR_MIN = 8.0, 0.0
#: A walk's cycle-period CV (steady strides) below this counts as converged.
CONVERGED_CV = 0.01
#: Sizes (rad) of the initial-condition perturbations and seeds per size.
IC_SIGMAS = (0.005, 0.01, 0.02, 0.05)
IC_SEEDS = 20


def scaled(cfg: Config, group: str, factor: float) -> Config:
    """``cfg`` with every value of the labelled group times ``factor``."""
    name, fields, _ = GROUPS[group]
    g = getattr(cfg, name)
    return dataclasses.replace(cfg, **{name: dataclasses.replace(
        g, **{f: getattr(g, f) * factor for f in fields})})


@dataclasses.dataclass(frozen=True)
class Setup(common.Setup):
    """What every evaluation shares: :class:`taga_mj.studies.common.Setup` (configuration,
    overrides, scheme, the start ``settle`` s from list K) and the ``horizon`` of each
    walk [s]."""

    horizon: float = 20.0


def walks(cfg: Config, setup: Setup, state=None) -> dict[str, Any]:
    """Run ``setup.horizon`` s from ``state`` (None: list K): no fall, and the strides
    after the first half of the run (at most 10 s) have a CV below CONVERGED_CV."""
    res = simulate(setup.engine(cfg), NeuralController(cfg), setup.horizon, state=state)
    t0 = 0.0 if state is None else state.t
    m = run_metrics(res, transient=t0 + min(10.0, setup.horizon / 2))
    cv = m.get("cycle_period_cv")
    ok = m["status"] == "walking" and cv is not None and math.isfinite(cv) and cv < CONVERGED_CV
    return {"walks": bool(ok), "status": m["status"], "t_fall": res.t_fall,
            "cycle_period_s": m.get("cycle_period_s"), "cycle_period_cv": cv,
            "speed_mps": m.get("speed_mps")}


def limit_cycle_state(setup: Setup):
    """The unchanged gait's state after ``settle`` s from list K."""
    cfg = setup.load()
    return settled_state(setup.engine(cfg), NeuralController(cfg), setup.settle,
                         f"configuration {setup.config!r}")


def bisect_side(job) -> dict[str, Any]:
    """One side of one group from one start: expand from 1 until a factor fails, then
    bisect to TOLERANCE. Returns the bound (the last factor that walks), the first that
    fails (None if none up to the limit) and every factor tried."""
    group, side, start, setup, state = job
    base = setup.load()
    tried: list[dict[str, Any]] = []

    def ok(f: float) -> bool:
        r = walks(scaled(base, group, f), setup, state if start == "limit_cycle" else None)
        tried.append({"factor": f, **r})
        return r["walks"]

    lo, hi = GROUPS[group][2]
    if side == "high":
        good, steps = 1.0, [hi, 1.5 * hi, 2 * hi, 4 * hi, FACTOR_MAX]
    else:
        good, steps = 1.0, [lo, 0.5 * lo, 0.25 * lo, FACTOR_MIN]
    bad = None
    for f in steps:
        if (side == "high" and f <= good) or (side == "low" and f >= good):
            continue
        if ok(f):
            good = f
        else:
            bad = f
            break
    while bad is not None and abs(bad - good) > TOLERANCE:
        mid = 0.5 * (good + bad)
        if ok(mid):
            good = mid
        else:
            bad = mid
    return {"group": group, "side": side, "start": start, "bound": good, "first_fail": bad,
            "tried": tried}


def ic_run(job) -> dict[str, Any]:
    """One seeded perturbation of list K's angles and angular velocities."""
    sigma, seed, setup, period0 = job
    r = walks(perturbed_start(setup.load(), sigma, seed), setup)
    return {"sigma": sigma, "seed": seed, "same_cycle": same_cycle(r, period0), **r}


def perturbed_start(cfg: Config, sigma: float, seed: int) -> Config:
    """``cfg`` with list K's angles + N(0, ``sigma``) rad and angular velocities +
    N(0, 10 ``sigma``) rad/s, seeded by (``seed``, ``sigma``)."""
    rng = np.random.default_rng([seed, int(round(sigma * 1e6))])
    ic = cfg.initial
    over = {}
    for i in range(1, 9):
        over[f"initial.theta{i}"] = getattr(ic, f"theta{i}") + rng.normal(0.0, sigma)
        over[f"initial.dtheta{i}"] = getattr(ic, f"dtheta{i}") + rng.normal(0.0, 10 * sigma)
    return apply_overrides(cfg, over, source=f"initial conditions sigma {sigma} seed {seed}")


def same_cycle(r: dict[str, Any], period0: float) -> bool:
    """Whether the walk ``r`` (:func:`walks`) reached the cycle of period ``period0``
    (it walks, with its period within 1 %)."""
    return bool(r["walks"] and r["cycle_period_s"] is not None
                and abs(r["cycle_period_s"] - period0) <= 0.01 * period0)


def run(setup: Setup = Setup(), *, jobs: int | None = None, progress: bool = True,
        ic_sigmas: tuple[float, ...] = IC_SIGMAS, ic_seeds: int = IC_SEEDS,
        groups: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The robustness table and the initial-condition fractions (module docstring)."""
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)
    t0 = time.perf_counter()
    groups = tuple(GROUPS) if groups is None else groups
    state = limit_cycle_state(setup)
    base = walks(setup.load(), setup)
    if not base["walks"]:
        raise RuntimeError(f"configuration {setup.config!r} does not walk from list K")
    side_jobs = [(g, side, start, setup, state) for g in groups for start in STARTS
                 for side in ("low", "high")]
    ic_jobs = [(s, k, setup, base["cycle_period_s"]) for s in ic_sigmas for k in range(ic_seeds)]
    sides, ics = [], []
    with Workers(jobs) as workers:
        for i, r in enumerate(workers.ordered(bisect_side, side_jobs), 1):
            sides.append(r)
            say(f"[{i}/{len(side_jobs)} {time.perf_counter() - t0:5.0f} s] {r['group']:20s} "
                f"{r['side']:4s} from {r['start']:11s}: walks to x{r['bound']:.3f}"
                + (f", falls at x{r['first_fail']:.3f}" if r["first_fail"] is not None else
                   " (every factor tried)") + f" ({len(r['tried'])} runs)")
        for i, r in enumerate(workers.ordered(ic_run, ic_jobs), 1):
            ics.append(r)
            if i % ic_seeds == 0:
                say(f"initial conditions sigma {r['sigma']:g}: {i}/{len(ic_jobs)} runs")
    table = []
    for g in groups:
        for start in STARTS:
            lo = next(r for r in sides if r["group"] == g and r["start"] == start
                      and r["side"] == "low")
            hi = next(r for r in sides if r["group"] == g and r["start"] == start
                      and r["side"] == "high")
            table.append({"group": g, "start": start, "low": lo["bound"], "high": hi["bound"],
                          "low_first_fail": lo["first_fail"], "high_first_fail": hi["first_fail"],
                          "paper_low": GROUPS[g][2][0], "paper_high": GROUPS[g][2][1],
                          "fields": list(GROUPS[g][1]), "config_group": GROUPS[g][0],
                          "tried": sorted(lo["tried"] + hi["tried"], key=lambda r: r["factor"])})
    ic = [{"sigma_rad": s, "sigma_rate_rad_s": 10 * s, "n": ic_seeds,
           "same_cycle_fraction": float(np.mean([r["same_cycle"] for r in ics
                                                 if r["sigma"] == s])),
           "runs": [r for r in ics if r["sigma"] == s]} for s in ic_sigmas]
    return {"config": setup.config, "sets": list(setup.sets), "horizon_s": setup.horizon, "settle_s": setup.settle,
            "integrator": setup.scheme.integrator, "mode": setup.scheme.mode,
            "scheme": setup.scheme.as_dict(), "tolerance": TOLERANCE,
            "converged_cv": CONVERGED_CV, "unperturbed": base, "groups": table,
            "initial_conditions": ic, "wall_s": time.perf_counter() - t0}


def markdown(result: dict[str, Any]) -> str:
    """The table of the README from a :func:`run` result."""
    lines = ["| group | paper's range | from the limit cycle | from list K |", "|---|---|---|---|"]
    pct = lambda f: f"{(f - 1) * 100:+.0f} %"  # noqa: E731
    for g in dict.fromkeys(r["group"] for r in result["groups"]):
        rows = {r["start"]: r for r in result["groups"] if r["group"] == g}
        p = rows["limit_cycle"]
        cell = lambda r: (f"x{r['low']:.2f} to x{r['high']:.2f} ({pct(r['low'])} .. "  # noqa: E731
                          f"{pct(r['high'])})" + ("" if r["high_first_fail"] is not None
                                                  else ", every factor up to x8 walks"))
        lines.append(f"| {g} | x{p['paper_low']:g} to x{p['paper_high']:g} "
                     f"({pct(p['paper_low'])} .. {pct(p['paper_high'])}) | "
                     f"{cell(rows['limit_cycle'])} | {cell(rows['list_K'])} |")
    lines += ["", "| perturbation of list K (angles, rates) | reach the same cycle |", "|---|---|"]
    for r in result["initial_conditions"]:
        lines.append(f"| sigma {r['sigma_rad']:g} rad, {r['sigma_rate_rad_s']:g} rad/s | "
                     f"{r['same_cycle_fraction']:.0%} of {r['n']} |")
    return "\n".join(lines)


def main(out: Path, *, jobs: int | None = None, config: str = "default") -> int:
    """``taga-mj experiment robustness [--config NAME]``: run, write OUT/robustness.json
    and .md."""
    result = run(Setup(config=config), jobs=jobs)
    write_analysis(out, "robustness", result, markdown(result))
    return 0
