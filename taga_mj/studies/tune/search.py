"""The CMA-ES search (:mod:`taga_mj.studies.tune`, "Search" and "Resume"), the one driver
of the model's parameters and of the protocols (:class:`Problem`, :func:`search`): whole
generations of candidates asked of cma, evaluated, told back, checkpointed, until the
budget or cma's own stopping rules end it; Ctrl-C keeps what is done. :func:`tune`
makes the problem of an objective."""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .. import sweep
from ...config.load import load_config
from ...errors import ConfigError
from ...files import save_json, writable_dir
from ...sim.engines.factory import Scheme, record_fields
from ..pool import Point, Workers, check_execution
from ..progress import Progress
from ..protocols import Box
from .checkpoint import (CHECKPOINT, CHECKPOINT_VERSION, load_checkpoint, save_checkpoint,
                         setting_differences)
from .objectives import CRITERIA, FAIL, distance, objective_of
from .outputs import generation_stats, write_best, write_history, write_plot
from .protocol import PROTOCOL_OBJECTIVES, box_of, protocol_start, protocol_task
from .space import DEFAULT_GROUPS, RANGES, SearchSpace, published
from .summary import config_summary
from .task import DEFAULT_DURATION, KEPT, TuneTask, evaluate

EXIT_INTERRUPTED = sweep.EXIT_INTERRUPTED
#: The budget of evaluations, and the initial step in log-factor units, by default.
DEFAULT_EVALUATIONS = 300
DEFAULT_SIGMA0 = 0.1
#: ``converge``: a run of CMA-ES has stalled when its best objective so far fell by less
#: than STALL_IMPROVEMENT of its value over the last STALL_GENERATIONS generations.
STALL_GENERATIONS = 10
STALL_IMPROVEMENT = 0.01
#: The restart regimes (:func:`next_restart`), and where a restart starts from.
REGIMES = ("ipop", "bipop")
RESTART_FROM = ("start", "best")


class Randn:
    """cma's ``randn(lam, n)`` option from a seeded ``numpy.random.Generator`` (its state
    is pickled with the search)."""

    def __init__(self, seed: int | Sequence[int]):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def _default_popsize(n: int) -> int:
    return 4 + int(3 * math.log(n))


def stalled(bests: Sequence[float], generations: int = STALL_GENERATIONS,
            improvement: float = STALL_IMPROVEMENT) -> bool:
    """Whether a run whose generations' best objectives are ``bests`` has stalled: its
    best so far fell by at most ``improvement`` of its value over the last
    ``generations`` generations, and it is a walker's (below FAIL; a run still among
    the penalties does not stall by this rule)."""
    b = np.minimum.accumulate(np.asarray(bests, dtype=float))
    if len(b) <= generations or b[-1] >= FAIL:
        return False
    then = b[-1 - generations]
    return bool(then - b[-1] <= improvement * abs(then))


def next_restart(restarts: Sequence[Mapping[str, Any]], regime: str, popsize: int,
                 sigma0: float, seed: int) -> dict[str, Any]:
    """The next run of a restarted search after ``restarts`` (each: ``regime``,
    ``popsize``, ``evaluations`` used; the first is the search's own run, popsize
    ``popsize``, step ``sigma0``).

    ``ipop`` (Auger & Hansen 2005): each restart doubles the population of the last,
    with the initial step sigma0. ``bipop`` (Hansen 2009): the large regime doubles
    the last large population (sigma0); the small one, while the evaluations spent in
    small runs are fewer than in large ones, draws U, V uniform in [0, 1) and runs
    popsize floor(lambda_def (lambda_large / (2 lambda_def))^(U^2)) (at least 2) with
    step sigma0 10^(-2 V), for at most half the evaluations of the last large run.
    Every restart starts from the search's initial mean (as cma's ``fmin`` does), or with
    :func:`search`'s ``restart_from`` "best" from the best so far; its random numbers are
    seeded by (``seed``, restart number)."""
    if regime not in REGIMES:
        raise ConfigError(f"tune --restart-regime: {regime!r}; allowed: {', '.join(REGIMES)}")
    r = len(restarts)
    large = [x for x in restarts if x["regime"] != "small"]
    lam_large = int(large[-1]["popsize"])
    out = {"restart": r, "regime": "large", "popsize": 2 * lam_large, "sigma0": sigma0,
           "budget": None}
    if regime == "bipop":
        spent_small = sum(x["evaluations"] for x in restarts if x["regime"] == "small")
        spent_large = sum(x["evaluations"] for x in large)
        if spent_small < spent_large:
            u, v = np.random.default_rng([seed, r, 1]).random(2)
            lam = int(math.floor(popsize * (lam_large / (2.0 * popsize)) ** (u * u)))
            out.update(regime="small", popsize=max(2, lam), sigma0=float(sigma0 * 10 ** (-2 * v)),
                       budget=int(large[-1]["evaluations"]) // 2)
    return out


def settings_of(objective: str, space, *, seed: int, popsize: int, sigma0: float,
                start: str | None, x0: np.ndarray, task) -> dict[str, Any]:
    """What identifies a search (a resume must match it)."""
    if isinstance(space, Box):
        return {"objective": objective, **space.settings(), "seed": seed, "popsize": popsize,
                "sigma0": sigma0, "start": start, "x0": [float(v) for v in x0],
                "task": record_fields(task)}
    out = {"objective": objective, "keys": list(space.keys),
           "published": list(space.published), "bound": space.bound, "seed": seed,
           "popsize": popsize, "sigma0": sigma0, "start": start,
           "x0": [float(v) for v in x0], "task": record_fields(task)}
    if space.linear:                    # the ranges of the linear keys (space.RANGES)
        out["ranges"] = {k: list(RANGES[k]) for k in space.linear}
    return out


def command_of(settings: Mapping[str, Any], out: str | os.PathLike, evaluations: int,
               groups: str | None, task=None) -> str:
    """The command line that makes this search (a protocol's: its ``task``'s options)."""
    if settings["objective"] in PROTOCOL_OBJECTIVES:
        cmd = (f"taga-mj tune {settings['objective']} --out {out} --evaluations {evaluations} "
               f"--seed {settings['seed']} --popsize {settings['popsize']} --sigma0 "
               f"{settings['sigma0']:g}{task.options()}")
        feet = bool(getattr(task, "feet", False))
        wide = settings["hi"] != list(box_of(settings["objective"], feet=feet).hi)
        cmd += " --wide" if wide else ""
        return cmd + (f" --start {settings['start']}" if settings["start"] else "")
    cmd = (f"taga-mj tune {settings['objective']} --out {out} --evaluations {evaluations} "
           f"--seed {settings['seed']} --groups {groups} --popsize {settings['popsize']} "
           f"--sigma0 {settings['sigma0']:g} --duration {settings['task']['duration']:g}")
    cmd += f" --start {settings['start']}" if settings["start"] != "paper" else ""
    integrator = settings["task"].get("integrator", "rk4")
    cmd += " --robust" if settings["task"].get("robust") else ""
    return cmd + (f" --integrator {integrator}" if integrator != "rk4" else "")


@dataclass
class Problem:
    """What one CMA-ES search searches (:func:`search`): the coordinates (``space``: a
    :class:`~taga_mj.studies.tune.space.SearchSpace` of the model's parameters or a
    protocol's :class:`~taga_mj.studies.protocols.Box`; its ``values(x)``, ``keys``,
    ``n``, ``published``, ``describe()`` and ``cma_bounds()``), the initial mean ``x0``,
    the picklable ``task`` that evaluates a :class:`~taga_mj.studies.pool.Point`, the
    ``settings`` a resume must match and the ``command`` that makes it; ``kept``, the
    history's columns; ``with_distance``, the distance to the published values in each
    entry; ``best_keys``, what ``tune.json``'s best adds; ``write_best(path, best,
    command, n)``, the best's file; ``fine(path, task, folder)``, the best's final
    analysis (None: none); ``fail_line``, the penalty's start on the plot."""

    space: Any
    x0: np.ndarray
    task: Any
    settings: dict[str, Any]
    command: str
    kept: tuple[str, ...]
    write_best: Callable[[Path, Mapping[str, Any], str, int], None]
    with_distance: bool = True
    best_keys: tuple[str, ...] = ()
    fine: Callable | None = None
    fail_line: bool = True


def _new_search(x0: np.ndarray, sigma0: float, popsize: int, seed, space):
    try:
        import cma          # deferred: needed by the search alone (an optional dependency)
    except ImportError:
        raise ImportError("taga-mj tune needs the cma package: pip install 'cma>=3.3'") from None
    opts = {"popsize": popsize, "bounds": space.cma_bounds(), "randn": Randn(seed),
            "seed": float("nan"), "verbose": -9}
    return cma.CMAEvolutionStrategy(list(x0), sigma0, opts)


def entry(generation: int, rec: Mapping[str, Any], x: Sequence[float],
          kept: Sequence[str] = KEPT, with_distance: bool = True) -> dict[str, Any]:
    """One evaluation of the history, from its run record and coordinates x (the
    distance only for a search of the model's parameters)."""
    res = rec.get("result") or {}
    return {"generation": generation, "eval": rec["index"], "id": rec["id"],
            "objective": objective_of(rec), "walks": bool(res.get("walks", False)),
            "status": res.get("status") if rec.get("status") == "ok" else "error",
            "misses": res.get("misses", list(CRITERIA)),
            "distance": distance(x) if with_distance else None,
            **{k: res.get(k) for k in kept if k != "status"},
            "terms": res.get("terms"), "error": rec.get("error"),
            "params": dict(rec["params"]), "x": [float(v) for v in x],
            "wall_s": rec.get("wall_s")}


def best_of(history: Sequence[Mapping[str, Any]]) -> Mapping[str, Any] | None:
    """The evaluation with the lowest objective (the first of equals), or None."""
    return min(history, key=lambda e: (e["objective"], e["eval"])) if history else None


def _search_state(generation: int, best: Mapping[str, Any] | None) -> str:
    """What the progress bar adds: the generation and the best objective so far."""
    return f"  gen {generation}" + ("" if best is None else f"  best {best['objective']:.6g}")


def tune(objective: str, out: str | os.PathLike, *, groups: str | Sequence[str] = DEFAULT_GROUPS,
         evaluations: int = DEFAULT_EVALUATIONS, seed: int = 1, jobs: int | None = None,
         dask: Any = None, resume: bool = False, popsize: int | None = None,
         sigma0: float = DEFAULT_SIGMA0, duration: float | None = None,
         start: str | None = None, integrator: str = "rk4", switching: str = "located",
         step: str = "fixed", progress: bool = True, final: bool = True,
         protocol: Mapping[str, Any] | None = None, converge: bool = False,
         restarts: int = 0, regime: str = "ipop", robust: bool = False,
         restart_from: str = "start") -> dict[str, Any]:
    """Run (or resume) a CMA-ES search; see the package docstring (taga_mj.studies.tune).

    Args:
      objective: ``"paper"`` or ``"human"`` (the model's parameters), or a protocol
        objective, ``"initiation"`` or ``"stop"`` (:mod:`taga_mj.studies.tune.protocol`).
      out: the output folder.
      groups: the searched groups and values (``"d,e"``; the package docstring).
      evaluations: the budget: whole generations of ``popsize`` while they fit in it.
      seed: the seed of CMA-ES's random numbers.
      jobs, dask: where candidates run (:func:`evaluate`).
      resume: continue the search in ``out`` from its checkpoint.
      popsize: candidates per generation (default 4 + 3 ln n; a protocol's 8).
      sigma0: the initial step, in log-factor units (a protocol's: unit-cube units).
      duration: each candidate's walk [s] (default 60; a protocol's runs: 15, a stop's
        13 after its onset).
      start: the configuration whose searched values are the initial mean (default
        ``paper``); for a protocol objective a protocol's JSON (default the box's centre).
      integrator: MuJoCo's integrator for the candidates' walks, ``"rk4"`` (the
        default, as ``taga-mj walk``) or ``"implicitfast"`` (about 2.5x faster a step;
        check the result on RK4 with ``taga-mj walk --config best.toml``).
      switching, step: the candidates' ``sim.switching`` and ``sim.step``.
      progress: the progress bar on stderr.
      final: walk the best again and analyse it finely (``best/``, ``best.json``).
      converge: end a run when it has stalled (:func:`stalled`: the best so far fell by
        at most 1 % over 10 generations), and the search when a restart does not lower
        the best by 1 % (:func:`search`).
      restarts, regime: up to ``restarts`` restarts where a run ends, ``"ipop"`` or
        ``"bipop"`` (:func:`next_restart`); ``restart_from`` each from ``"start"`` (the
        initial mean) or ``"best"`` (the best so far).
      robust: the human objective's robustness term (:mod:`taga_mj.studies.tune.robust`).
      protocol: a protocol objective's settings, its task's fields
        (:class:`~taga_mj.studies.tune.protocol.InitiationTask`,
        :class:`~taga_mj.studies.tune.protocol.StopTask`: setting, spreads, spread_seed,
        time_spread, resample and the family's own) and ``wide`` (the initiation's box);
        ``groups``, ``integrator``, ``switching`` and ``step`` do not apply to it.
    Returns:
      The summary (what ``tune.json`` holds).
    Raises:
      ConfigError: a bad setting, or ``out`` holds another search (or this one without
        ``resume``); KeyboardInterrupt after Ctrl-C, once checkpoint and history are
        written.
    """
    if objective in PROTOCOL_OBJECTIVES:
        opts = dict(protocol or {})
        space = box_of(objective, bool(opts.pop("wide", False)), bool(opts.get("feet")))
        x0 = protocol_start(space, start)
        what = "the protocol's box (--wide widens the initiation's)"
        popsize = 8 if popsize is None else popsize
    else:
        if protocol:
            raise ConfigError(f"tune {objective}: the protocol options are for a protocol "
                              f"objective ({', '.join(PROTOCOL_OBJECTIVES)})")
        start = "paper" if start is None else start
        space = SearchSpace.parse(groups)
        x0 = space.coordinates({k: published(k, load_config(start)) for k in space.keys})
        what = (f"the bound of the search (factors 1/{math.exp(space.bound):g} .. "
                f"{math.exp(space.bound):g} of the published values, or the search range of "
                "an extension, space.RANGES)")
        popsize = _default_popsize(space.n) if popsize is None else popsize
    outside = [k for k, v, lo, hi in zip(space.keys, x0, space.lower, space.upper)
               if not lo <= v <= hi]
    if outside:
        raise ConfigError(f"tune --start {start}: {', '.join(outside)} lie beyond {what}")
    if isinstance(popsize, bool) or not isinstance(popsize, int) or popsize < 2:
        raise ConfigError(f"tune --popsize: {popsize!r} must be an integer >= 2")
    if objective in PROTOCOL_OBJECTIVES:
        task = protocol_task(objective, popsize=popsize, **opts,
                             **({} if duration is None else {"duration": duration}))
    else:
        task = TuneTask(objective, DEFAULT_DURATION if duration is None else duration,
                        scheme=Scheme(integrator=integrator, switching=switching,
                                      step=None if step == "fixed" else step,
                                      where="tune --"), robust=robust)
    units = "(unit-cube units)" if isinstance(space, Box) else "(log-factor units)"
    if not (isinstance(sigma0, (int, float)) and math.isfinite(sigma0) and 0 < sigma0 <= space.bound):
        raise ConfigError(f"tune --sigma0: {sigma0!r} must be > 0 and <= {space.bound:.3g} "
                          + units)
    if isinstance(evaluations, bool) or not isinstance(evaluations, int) or evaluations < popsize:
        raise ConfigError(f"tune --evaluations: {evaluations!r} is less than one generation "
                          f"(popsize {popsize}); give more, or a smaller --popsize")
    if isinstance(restarts, bool) or not isinstance(restarts, int) or not 0 <= restarts <= 20:
        raise ConfigError(f"tune --restarts: {restarts!r} must be an integer in 0..20")
    if regime not in REGIMES:
        raise ConfigError(f"tune --restart-regime: {regime!r}; allowed: {', '.join(REGIMES)}")
    if restart_from not in RESTART_FROM:
        raise ConfigError(f"tune --restart-from: {restart_from!r}; allowed: "
                          f"{', '.join(RESTART_FROM)}")
    if robust and objective != "human":
        raise ConfigError(f"tune {objective} --robust: the robustness term is the human "
                          "objective's")
    try:
        check_execution(jobs, dask)
    except ValueError as e:
        raise ConfigError(f"tune: {e}") from None
    settings = settings_of(objective, space, seed=seed, popsize=popsize, sigma0=float(sigma0),
                           start=start, x0=x0, task=task)
    if converge or restarts:        # (absent otherwise: a search without them resumes as it was)
        settings["restarts"] = {"converge": bool(converge), "n": restarts, "regime": regime}
        if restart_from != "start":
            settings["restarts"]["from"] = restart_from
    if isinstance(space, Box):
        problem = Problem(space, x0, task, settings,
                          command_of(settings, out, evaluations, None, task), task.KEPT,
                          task.write_best, with_distance=False,
                          best_keys=("reached", "n_spreads", "mean_score"), fail_line=False)
    else:
        group_text = groups if isinstance(groups, str) else ",".join(groups)

        def best_file(path, best, command, n):
            write_best(path, best, space, command, n)

        problem = Problem(space, x0, task, settings,
                          command_of(settings, out, evaluations, group_text), KEPT, best_file,
                          fine=config_summary)
    restart = settings.get("restarts")
    if restart:
        problem.command += ((" --converge" if converge else "")
                            + (f" --restarts {restarts} --restart-regime {regime}"
                               if restarts else "")
                            + (f" --restart-from {restart_from}"
                               if restarts and restart_from != "start" else ""))
    return search(problem, out, evaluations=evaluations, popsize=popsize,
                  sigma0=float(sigma0), seed=seed, jobs=jobs, dask=dask, resume=resume,
                  progress=progress, final=final, converge=converge, restarts=restarts,
                  regime=regime, restart_from=restart_from)


def search(problem: Problem, out: str | os.PathLike, *, evaluations: int, popsize: int,
           sigma0: float, seed: int, jobs: int | None = None, dask: Any = None,
           resume: bool = False, progress: bool = True, final: bool = True,
           converge: bool = False, restarts: int = 0, regime: str = "ipop",
           restart_from: str = "start") -> dict[str, Any]:
    """The one CMA-ES driver, of the model's parameters and of the protocols: whole
    generations of candidates of ``problem`` asked of cma (seeded by ``seed``, initial
    step ``sigma0``, ``popsize`` a generation), evaluated on the sweep's machinery
    (``jobs``, ``dask``), told back, checkpointed and written to the history after each,
    while they fit in ``evaluations``; a run ends by cma's own stopping rules or, with
    ``converge``, when it has :func:`stalled`. Up to ``restarts`` restarts follow
    (:func:`next_restart`, ``regime`` ipop or bipop; each from ``restart_from``: "start",
    the initial mean, or "best", the best so far); with ``converge`` the search ends
    converged when a restart (bipop: of the large regime) ends without lowering the best
    so far by STALL_IMPROVEMENT of it. Then the history, the best's file, the plot and
    ``tune.json`` (with ``final``, the best's fine analysis). ``resume`` continues the
    search in ``out``; Ctrl-C keeps what is done (the package docstring, "Resume").
    Returns the summary."""
    t_start = time.perf_counter()
    space, settings = problem.space, problem.settings
    out = writable_dir(out)
    ck_path = out / CHECKPOINT
    first = {"restart": 0, "regime": "first", "popsize": popsize, "sigma0": sigma0,
             "budget": None, "first_eval": 0, "first_generation": 0, "evaluations": 0,
             "best_before": None, "stopped": None}
    if ck_path.exists() and resume:
        ck = load_checkpoint(ck_path)
        diffs = setting_differences(ck["settings"], settings)
        if diffs:
            more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
            raise ConfigError(f"{out} holds another search: {'; '.join(diffs[:3])}{more}. "
                              "Resume it with the settings it was started with, or give "
                              "another output folder")
        es, history, generation = ck["es"], list(ck["history"]), int(ck["generation"])
        runs = [dict(r) for r in ck.get("restarts", [{**first, "evaluations": len(history)}])]
        t_start -= float(ck.get("wall_s", 0.0))        # wall time counts over the sessions
    else:
        held = ck_path.exists() or any((out / "runs").glob("*.json"))
        if held and not resume:
            raise ConfigError(f"{out} already holds a search; pass --resume to continue it, "
                              "or give another output folder")
        es, history, generation = _new_search(problem.x0, sigma0, popsize, seed, space), [], 0
        runs = [first]
    meta = {"command": problem.command, "settings": settings, "evaluations": evaluations,
            "searched": space.describe()}
    total = evaluations if restarts else popsize * (evaluations // popsize)
    bar = Progress(total, len(history), label="tune", per_tenth=False, enabled=progress)
    best = best_of(history)
    stop: dict[str, Any] = dict(runs[-1]["stopped"] or {})
    workers = Workers(jobs, dask)       # one pool (or client) for every generation

    def state() -> str:
        return _search_state(generation, best) + (f"  restart {len(runs) - 1}"
                                                  if len(runs) > 1 else "")

    def checkpoint() -> None:
        save_checkpoint(ck_path, {"version": CHECKPOINT_VERSION, "settings": settings,
                                   "es": es, "history": history, "generation": generation,
                                   "restarts": runs, "wall_s": time.perf_counter() - t_start})

    try:
        while True:
            run = runs[-1]
            lam = int(run["popsize"])
            while len(history) + lam <= evaluations and not stop:
                X = es.ask()
                n0 = len(history)
                points = [Point(f"eval-{n0 + k:05d}", n0 + k, space.values(x))
                          for k, x in enumerate(X)]
                recs = evaluate(problem.task, points, out / "runs", workers=workers,
                                on_result=lambda r: bar.update(r.get("status") != "ok",
                                                               state()))
                es.tell(X, [objective_of(r) for r in recs])
                history += [{**entry(generation, r, x, problem.kept, problem.with_distance),
                             "restart": run["restart"]} for r, x in zip(recs, X)]
                generation += 1
                run["evaluations"] += len(X)
                best = best_of(history)
                stop = dict(es.stop())
                if converge and not stop and stalled(generation_stats(
                        [e for e in history if e.get("restart", 0) == run["restart"]])["best"]):
                    stop = {"stalled": f"the best fell by at most {STALL_IMPROVEMENT:.0%} "
                                       f"over {STALL_GENERATIONS} generations"}
                if not stop and run["budget"] is not None and run["evaluations"] >= run["budget"]:
                    stop = {"small_budget": run["budget"]}
                run["stopped"] = {k: str(v) for k, v in stop.items()} or None
                checkpoint()
                write_history(out, history, space, problem.kept)
                bar.log(state())
            if not stop or len(runs) > restarts:
                break                                   # the budget, or no restart left
            if converge and run["restart"] > 0 and run["regime"] != "small":
                before, now = run["best_before"], best["objective"]
                if before is not None and before - now <= STALL_IMPROVEMENT * abs(before):
                    stop = {**stop, "converged": "a restart did not lower the best by "
                                                 f"{STALL_IMPROVEMENT:.0%}"}
                    break
            nxt = next_restart(runs, regime, popsize, sigma0, seed)
            if len(history) + nxt["popsize"] > evaluations:
                break
            runs.append({**nxt, "first_eval": len(history), "first_generation": generation,
                         "evaluations": 0, "best_before": best["objective"] if best else None,
                         "stopped": None})
            x0 = problem.x0 if restart_from == "start" else np.asarray(best["x"])
            es = _new_search(x0, nxt["sigma0"], nxt["popsize"], [seed, nxt["restart"]], space)
            stop = {}
            checkpoint()
            bar.log(f"restart {nxt['restart']} ({nxt['regime']}): popsize {nxt['popsize']}, "
                    f"sigma0 {nxt['sigma0']:.3g}")
    except KeyboardInterrupt:
        workers.stop()              # the runs in flight are not waited for
        bar.close()
        _finish(problem, out, history, meta, t_start, {"interrupted": True}, False, runs)
        kept = (f"{len(history)} evaluations in {generation} generations kept in {out} "
                f"({CHECKPOINT})" if history else f"no generation finished; the finished runs "
                f"are kept in {out / 'runs'}")
        print(f"tune interrupted: {kept}; run it again with --resume to go on", file=sys.stderr,
              flush=True)
        raise
    finally:
        workers.close()
    bar.close()
    reason = stop or {"evaluations": evaluations}
    return _finish(problem, out, history, meta, t_start, reason, final, runs)


def _finish(problem: Problem, out: Path, history: list, meta: dict, t_start: float,
            reason: Mapping, final: bool, runs: Sequence[Mapping[str, Any]] = ()) -> dict[str, Any]:
    """Write history, the best's file (``best.toml``), the plot and tune.json (and, with
    ``final``, the best's fine analysis)."""
    write_history(out, history, problem.space, problem.kept)
    best = best_of(history)
    summary: dict[str, Any] = {**meta, "n_evaluations": len(history),
                               "n_generations": (history[-1]["generation"] + 1) if history else 0,
                               "n_walking": sum(e["walks"] for e in history),
                               "wall_s": time.perf_counter() - t_start,
                               "stopped": {k: str(v) for k, v in reason.items()}}
    if len(runs) > 1 or "restarts" in meta["settings"]:
        summary["restarts"] = [dict(r) for r in runs]
    if best is not None:
        keys = ("eval", "id", "generation", "objective", "walks", "distance", "params")
        summary["best"] = {k: best[k] for k in keys + problem.best_keys}
        problem.write_best(out / "best.toml", best, meta["command"], len(history))
        write_plot(out / "convergence.png", history, fail_line=problem.fail_line)
        if final and problem.fine is not None and best["walks"]:
            summary["best_fine"] = problem.fine(out / "best.toml", problem.task, out / "best")
            save_json(out / "best.json", summary["best_fine"])
    save_json(out / "tune.json", summary)
    return summary
