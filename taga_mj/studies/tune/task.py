"""One evaluation of the search (:mod:`taga_mj.studies.tune`, "Evaluation"): a
candidate walked from list K and scored (:class:`TuneTask`, a sweep task), and a
generation's candidates run on the sweep's machinery, each record written as it
finishes (:func:`evaluate`)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping, Sequence

import numpy as np

from .. import sweep
from ...analysis.gait import TRANSIENT_S, run_metrics
from ...analysis.gait_analysis import analyse
from ...analysis.run import Run
from ...config.params import Config, apply_overrides, paper_config
from ...errors import ConfigError
from ...files import plain_json, save_json
from ...model.neural.controller import NeuralController
from ...sim.engines.factory import Scheme
from ...sim.simulate import simulate
from ..pool import Point, Workers, run_points
from .objectives import (OBJECTIVES, distance, human_objective, human_terms, misses,
                         paper_objective)
from .robust import robustness_terms
from .space import coordinates

#: Each candidate's walk from list K [s].
DEFAULT_DURATION = 60.0
#: The gait metrics kept in an evaluation's result.
KEPT = ("status", "t_end", "speed_mps", "cycle_period_s", "cycle_period_cv", "n_strides",
        "stride_length_m", "stance_fraction", "double_support_fraction",
        "cadence_steps_per_min", "heel_first", "state_sequence_ok")


@dataclass(frozen=True)
class TuneTask:
    """One evaluation (a :mod:`taga_mj.studies.sweep` task): the published values with the
    point's overrides, walked ``duration`` s from list K, scored by ``objective``.
    Returns the gait metrics, ``walks``, ``misses``, ``distance``, ``objective`` and, for
    a walking candidate of the human objective, the human terms (``terms``)."""

    objective: str
    duration: float = DEFAULT_DURATION
    #: how the candidates walk (their switching located unless it says otherwise)
    scheme: Scheme = Scheme(switching="located")
    transient: float = TRANSIENT_S
    #: the human objective's robustness terms (:mod:`taga_mj.studies.tune.robust`)
    robust: bool = False

    #: the options a search's settings record only when set (record_fields)
    RECORD_WHEN_SET: ClassVar[tuple[str, ...]] = ("robust",)

    def __post_init__(self):
        if self.objective not in OBJECTIVES:
            raise ConfigError(f"tune: unknown objective {self.objective!r}; objectives are "
                              f"{', '.join(OBJECTIVES)}")
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration)
                and self.duration > 0):
            raise ConfigError(f"tune --duration: {self.duration!r} must be a number > 0 s")
        if not isinstance(self.scheme, Scheme):
            raise ConfigError(f"tune: scheme {self.scheme!r} is not a Scheme")

    def walk(self, cfg: Config):
        """The :class:`~taga_mj.sim.simulate.SimResult` of ``cfg`` (with the scheme's
        switching and rk) walked from list K (Ctrl-C raises KeyboardInterrupt from
        :func:`~taga_mj.sim.simulate.simulate`: an interrupted walk is no result)."""
        cfg = self.scheme.configure(cfg)
        return simulate(self.scheme.make_engine(cfg), NeuralController(cfg), self.duration,
                        record_dt=cfg.sim.record_dt)

    def __call__(self, point: Point) -> dict[str, Any]:
        cfg = self.scheme.configure(apply_overrides(paper_config(), point.params,
                                                    source=f"tune {point.id}"))
        res = self.walk(cfg)
        m = run_metrics(res, transient=self.transient)
        miss = misses(m)
        x = coordinates(point.params)
        out: dict[str, Any] = {k: m.get(k) for k in KEPT}
        out.update(message=res.message, walks=not miss, misses=miss, distance=distance(x),
                   sim_wall_s=res.wall_s)
        if self.objective == "paper":
            out["objective"] = paper_objective(m, x, self.duration)
        else:
            terms = None
            if not miss:
                terms = human_terms(analyse(Run(res.arrays(), m, cfg, None), fine=False))
                if self.robust:
                    terms.update(robustness_terms(cfg, self.scheme, res,
                                                  float(m["cycle_period_s"])))
                out["terms"] = terms
            out["objective"] = human_objective(m, terms, self.duration)
        return finite(out)


def finite(v: Any) -> Any:
    """``v`` with every non-finite float (in dicts and lists too) as None (JSON-safe)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, Mapping):
        return {k: finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [finite(x) for x in v]
    return v


def evaluate(task: Callable, points: Sequence[Point], runs: str | os.PathLike, *,
             jobs: int | None = None, dask: Any = None, workers: Workers | None = None,
             on_result: Callable[[dict], None] | None = None) -> list[dict[str, Any]]:
    """Run ``task`` at every point with :mod:`taga_mj.studies.sweep`'s execution and return the
    run records in the order of ``points``.

    In this process (``jobs=1``), a spawned pool of ``jobs`` processes (default one per
    core) or on a Dask cluster (``dask``: an address or a Client), or on open
    ``workers`` (:class:`taga_mj.studies.pool.Workers`, whose processes stay up for the next
    call: :func:`tune` keeps one for all its generations); each record is
    written atomically to ``runs/<id>.json`` as it finishes. A record already there
    with the same params is reused (a resumed generation). ``on_result(record)`` is
    called for each record as it comes. Ctrl-C (KeyboardInterrupt) stops the workers;
    the finished records stay written.
    """
    runs = Path(runs)
    done: dict[str, dict] = {}
    for p in points:
        rec = sweep.read_run(runs / f"{p.id}.json")
        if rec is not None and rec.get("params") == plain_json(dict(p.params)):
            done[p.id] = rec
    todo = [p for p in points if p.id not in done]
    results = (workers.map(task, todo) if workers is not None
               else run_points(task, todo, jobs=jobs, dask=dask))
    for p in points:
        if p.id in done and on_result is not None:
            on_result(done[p.id])
    try:
        for rec in results:
            save_json(runs / f"{rec['id']}.json", rec)
            done[rec["id"]] = rec
            if on_result is not None:
                on_result(rec)
    finally:
        results.close()
    return [done[p.id] for p in points]
