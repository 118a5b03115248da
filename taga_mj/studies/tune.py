"""Tuning at scale: CMA-ES over the model's parameters (``taga-mj tune OBJECTIVE --out DIR``).

The paper (section 4.6) tuned the rhythmic force coefficients (d) and the sensory
input strengths (e) "through a trial-and-error process", with the initial conditions
(list K) and (a), (b), (c), (f) fixed. This module makes that procedure, and a fit of
the gait to the human data shipped in the package, a search.

Search space
    The log-factors x_k = log(v_k / v_k^paper) of the searched values v_k against the
    published ones (:func:`taga_mj.config.params.paper_config`); every other value is the
    published one. ``--groups`` names what is searched, comma-separated: the paper's
    lists ``b`` (list J(b), the oscillator: tau, tau', w_flex_ext, beta, u0), ``c``
    (connections), ``d`` (rhythmic p1..p18), ``e`` (sensory q1..q8), ``f`` (impedance
    pi1..pi7); a configuration group (``body``, ``passive``, ...: its real-valued fields
    whose published value is not 0; a log-factor cannot move a 0); or single values
    ``group.name``. Each x_k is bounded to [-log 3, log 3] (factors 1/3 .. 3, cma's
    BoundTransform). A candidate outside a field's allowed range (a foot angle beyond
    pi) is an evaluation error, ranked below every walk (below).

Walking (the constraint of both objectives)
    A candidate *walks* when its walk of ``--duration`` s from list K (MuJoCo native,
    RK4 or ``--integrator implicitfast``, the paper's contact) does not fall, is not stalled, has a converged cycle
    (cycle-period CV of the last 10 steady strides below :data:`CONVERGED_CV`, 0.5 %),
    strikes heel first and visits the global states of Fig. 3 in order in every steady
    cycle (:func:`taga_mj.analysis.gait.run_metrics`). A candidate that does not walk scores
    :data:`FAIL` (1000) plus a grade, so that every walking candidate ranks above
    (lower than) every other one (CMA-ES uses only the ranks):

    * it survived the whole walk but misses criteria: ``FAIL + misses / 5`` (0.2 .. 0.8);
    * it fell (or diverged) at t: ``FAIL + 1 + (1 - t / duration)``, so a longer
      survival ranks better (the signal that leads a search from the published values,
      which fall at 1.23 s, to walkers);
    * the evaluation failed (a value out of range, an exception): ``FAIL + 3``.

Objectives (lower is better; for walking candidates)
    ``paper``: the paper's procedure, the configuration nearest the published values
    that walks: the distance ``sum_k x_k^2`` (sum of squared log-ratios; the default
    configuration's one change, q6 x 0.9, is at 0.0111).

    ``human``: the gait as close as the model allows to the human data
    (:mod:`taga_mj.analysis.human`), the weighted sum of (weights :data:`HUMAN_WEIGHTS`):

    * ``hip``, ``knee``, ``ankle`` (weight 1 each): the RMS over 0..100 % of the cycle of
      (model - human mean) / human SD, the right side's mean steady cycle against the
      9-subject group's mean and SD at each percent; 1 means one SD off on average;
    * ``grf_vertical`` (weight 1): the RMS difference of the right foot's vertical GRF
      over the whole cycle [BW], divided by :data:`GRF_SCALE_BW` (0.1 BW; WBDS01 is one
      subject, so the data give no spread and this scale stands in for one);
    * ``stance_fraction``, ``double_support_fraction``, ``speed_mps``,
      ``cadence_steps_per_min`` (weight 1/4 each): |model - human value| divided by
      the half-width of the normative range (:func:`taga_mj.analysis.human.normative`; 1 = at
      the range's edge).

    The walking candidates' objective is capped just below FAIL. The search reads the
    walk's own 5 ms record (:func:`taga_mj.analysis.gait_analysis.analyse` with ``fine=False``); the
    best candidate is walked again at the end and analysed with the 0.25 ms GRF cycles
    (``OUT/best.json``).

Search
    CMA-ES (the ``cma`` package) from the mean ``--start`` (default: the published
    values, x = 0) with step ``--sigma0`` (in log units: 0.1 is about 10 %) and
    population ``--popsize`` (default cma's 4 + 3 ln n); whole generations while the
    budget ``--evaluations`` allows, or until cma's own stopping rules end it. Its
    random numbers come from a ``numpy.random.Generator`` seeded with ``--seed`` (cma's
    ``randn`` option), never from numpy's global state, and travel with the pickled
    search state: the same seed gives the same search, resumed or not.

Evaluation
    The candidates of a generation are points of :mod:`taga_mj.studies.sweep` (id
    ``eval-00042``, the evaluation's index; params the absolute values) run by its
    machinery: in this process (``--jobs 1``), a spawned process pool (``--jobs N``,
    default one per core) or a Dask cluster (``--dask ADDR``); each run record is
    written atomically to ``OUT/runs/<id>.json`` as it finishes (:func:`evaluate`).

Output folder ``OUT``
    * ``checkpoint.pkl``: after every generation, atomically: the settings, the
      generation, the CMA-ES state (pickled) and every evaluation so far;
    * ``history.csv`` / ``history.json``: every evaluation: generation, index, id,
      objective, walks, status, the criteria missed, distance, gait metrics, the human
      terms, and the searched values (``history.json`` also the log-factors);
    * ``best.toml``: the best configuration (``base = "paper"`` and the searched
      values), for ``--config OUT/best.toml``;
    * ``convergence.png``: the best and median objective per generation and the best so
      far;
    * ``tune.json``: settings, budget, evaluations, wall time (over every session of a
      resumed search), the best, why it stopped;
    * ``best/`` and ``best.json`` (when the best walks): its walk again, written as
      ``taga-mj walk`` writes a run (so ``taga-mj report --run OUT/best`` works), and its
      objective terms and human comparison from the fine analysis.

Resume
    ``--resume`` continues from ``checkpoint.pkl`` (a larger ``--evaluations`` extends a
    finished search); the run files of the generation that was interrupted are reused,
    so no finished walk is run again. Any other setting that differs is refused,
    naming it. Without ``--resume`` a folder holding a search is refused. Ctrl-C stops
    the workers, keeps the checkpoint of the last whole generation and the finished
    runs, writes history, best and plot, and exits with status 130.

::

    python -m taga_mj.studies.tune paper --out renders/tune-paper --evaluations 600
    python -m taga_mj.studies.tune human --out renders/tune-human --start default --sigma0 0.15
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
import os
import pickle
import sys
import tempfile
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from . import sweep
from ..analysis import human
from ..analysis.comparison import compare_curve, human_comparison, scalar_comparison
from ..analysis.gait import TRANSIENT_S, run_metrics
from ..analysis.gait_analysis import analyse
from ..analysis.run import Run, load_run
from ..config.load import load_config
from ..config.params import (GROUPS, SWITCHING, Config, ConnectionParams, ImpedanceParams,
                             OscillatorParams, RhythmicParams, SensoryParams, apply_overrides,
                             paper_config)
from ..errors import ConfigError
from ..files import atomic_write, plain_json, save_json, writable_dir, write_text
from ..model.neural.controller import NeuralController
from ..sim.engines.factory import Scheme, record_fields
from ..sim.engines.mujoco import INTEGRATORS
from ..sim.simulate import simulate
from .experiment import Experiment, write_run
from .pool import Point, Workers, add_execution_args, check_execution, run_points
from .progress import Progress

EXIT_INTERRUPTED = sweep.EXIT_INTERRUPTED
OBJECTIVES = ("paper", "human")
DEFAULT_GROUPS = "d,e"
DEFAULT_DURATION = 60.0
DEFAULT_EVALUATIONS = 300
DEFAULT_SIGMA0 = 0.1
#: Bound on every log-factor: factors from 1/3 to 3 of the published value.
BOUND = math.log(3.0)
#: A walk's cycle-period CV (last 10 steady strides) below this counts as converged.
CONVERGED_CV = 0.005
#: Every candidate that does not walk scores at least this (see the module docstring).
FAIL = 1000.0
#: The objective of an evaluation that failed (an exception, a value out of range).
ERROR_OBJECTIVE = FAIL + 3.0
#: The walking criteria, in the order they are checked.
CRITERIA = ("survives", "walking", "converged", "heel_first", "state_order")
#: Weights of the human objective's terms (module docstring).
HUMAN_WEIGHTS: dict[str, float] = {
    "hip": 1.0, "knee": 1.0, "ankle": 1.0, "grf_vertical": 1.0,
    "stance_fraction": 0.25, "double_support_fraction": 0.25, "speed_mps": 0.25,
    "cadence_steps_per_min": 0.25,
}
#: The scale of the vertical-GRF term [BW] (one subject's data carry no spread).
GRF_SCALE_BW = 0.1
#: The joints of the angle terms: (model profile, human curve).
ANGLE_TERMS = (("hip", "hip_r"), ("knee", "knee_r"), ("ankle", "ankle_r"))
SCALAR_TERMS = ("stance_fraction", "double_support_fraction", "speed_mps",
                "cadence_steps_per_min")
CHECKPOINT = "checkpoint.pkl"
_CHECKPOINT_VERSION = 1


# -- the search space -------------------------------------------------------------------

def _names(cls, keep: Callable[[str], bool] = lambda n: True) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls) if keep(f.name))


def _numbers(cls, keep: Callable[[str], bool] = lambda n: True) -> tuple[str, ...]:
    """The real-valued fields of ``cls`` (a paper list's numbers; its readings, choice
    fields of :mod:`taga_mj.studies.readings`, are not searched)."""
    return tuple(f.name for f in dataclasses.fields(cls)
                 if keep(f.name) and f.metadata.get("kind") == "real")


#: The paper's lists J(b)-(f) by letter: (configuration group, fields).
PAPER_LISTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "b": ("oscillator", _numbers(OscillatorParams)),
    "c": ("connections", _numbers(ConnectionParams)),
    "d": ("rhythmic", _numbers(RhythmicParams)),
    "e": ("sensory", _numbers(SensoryParams, lambda n: n.startswith("q"))),
    "f": ("impedance", _numbers(ImpedanceParams)),
}


def published(key: str, cfg: Config | None = None) -> Any:
    """The value of ``"group.name"`` in ``cfg`` (default: the published values)."""
    group, name = key.split(".")
    return getattr(getattr(paper_config() if cfg is None else cfg, group), name)


def _field(group: str, name: str) -> dataclasses.Field:
    return {f.name: f for f in dataclasses.fields(getattr(paper_config(), group))}[name]


def _searchable(key: str) -> str | None:
    """Why ``key`` cannot be searched by a log-factor, or None."""
    group, name = key.split(".")
    if _field(group, name).metadata["kind"] != "real":
        return "it is a choice, not a number"
    if published(key) == 0:
        return "its published value is 0, which no factor moves"
    return None


def _keys_of(name: str) -> list[str]:
    if name in PAPER_LISTS:
        group, fields = PAPER_LISTS[name]
        return [f"{group}.{f}" for f in fields]
    if name in GROUPS:
        keys = [f"{name}.{f.name}" for f in dataclasses.fields(getattr(paper_config(), name))]
        keys = [k for k in keys if _searchable(k) is None]
        if not keys:
            raise ConfigError(f"tune --groups: group {name!r} has no value a log-factor can "
                              "search (only choices and zeros)")
        return keys
    group, dot, field_name = name.partition(".")
    if dot and group in GROUPS:
        fields = _names(type(getattr(paper_config(), group)))
        if field_name not in fields:
            raise ConfigError(f"tune --groups: unknown value {name!r}; {group} has "
                              f"{', '.join(fields)}")
        why = _searchable(name)
        if why:
            raise ConfigError(f"tune --groups: {name} cannot be searched: {why}")
        return [name]
    raise ConfigError(f"tune --groups: unknown group {name!r}; give the paper's lists "
                      f"{', '.join(PAPER_LISTS)}, a configuration group ({', '.join(GROUPS)}) "
                      "or one value as group.name (e.g. sensory.q6)")


@dataclass(frozen=True)
class SearchSpace:
    """The searched values (``keys``, ``"group.name"``) and their published values;
    a point of the space is x, (n,), the log-factors on the published values, each in
    [-bound, bound]."""

    keys: tuple[str, ...]
    published: tuple[float, ...]
    bound: float = BOUND

    @classmethod
    def parse(cls, groups: str | Sequence[str] = DEFAULT_GROUPS, *,
              bound: float = BOUND) -> "SearchSpace":
        """The space of ``groups`` ("d,e" or a list; see the module docstring).
        ConfigError names a name that is not a group or a searchable value."""
        names = groups.split(",") if isinstance(groups, str) else list(groups)
        names = [n.strip() for n in names if n.strip()]
        if not names:
            raise ConfigError("tune --groups: give at least one group (e.g. d,e)")
        keys = list(dict.fromkeys(k for n in names for k in _keys_of(n)))
        if len(keys) * bound ** 2 >= FAIL:
            raise ConfigError(f"tune --groups: {len(keys)} values are too many (the distance "
                              f"could reach {FAIL:g}, where the penalty starts)")
        return cls(tuple(keys), tuple(float(published(k)) for k in keys), bound)

    @property
    def n(self) -> int:
        return len(self.keys)

    def values(self, x: Sequence[float]) -> dict[str, float]:
        """``{key: published * exp(x_k)}``: the configuration overrides of x."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,):
            raise ValueError(f"x has shape {x.shape}, the space {self.n} values")
        return {k: float(p * math.exp(xi)) for k, p, xi in zip(self.keys, self.published, x)}

    def log_factors(self, values: Mapping[str, float]) -> np.ndarray:
        """x, (n,), of the values of every key (a mapping ``{key: value}``)."""
        out = np.empty(self.n)
        for i, (k, p) in enumerate(zip(self.keys, self.published)):
            if k not in values:
                raise ConfigError(f"no value for {k}")
            ratio = float(values[k]) / p
            if not ratio > 0:
                raise ConfigError(f"{k} = {values[k]!r} has not the sign of the published "
                                  f"{p:g}; a log-factor cannot reach it")
            out[i] = math.log(ratio)
        return out

    def config(self, x: Sequence[float], base: Config | None = None) -> Config:
        """The published values (or ``base``) with the values of x."""
        return apply_overrides(paper_config() if base is None else base, self.values(x),
                               source="tune")

    def describe(self) -> str:
        """"rhythmic.p1..p18, sensory.q1..q8"-style summary of the keys."""
        by: dict[str, list[str]] = {}
        for k in self.keys:
            g, n = k.split(".")
            by.setdefault(g, []).append(n)
        return ", ".join(f"{g}.{v[0]}..{v[-1]}" if len(v) > 2 else ", ".join(f"{g}.{n}" for n in v)
                         for g, v in by.items())


def distance(x: Sequence[float]) -> float:
    """The distance to the published values, sum_k x_k^2 (squared log-ratios)."""
    x = np.asarray(x, dtype=float)
    return float(x @ x)


def log_ratios(params: Mapping[str, float]) -> np.ndarray:
    """log(value / published) of every override in ``params``."""
    return np.array([math.log(float(v) / float(published(k))) for k, v in params.items()])


# -- walking and the objectives ------------------------------------------------------

def misses(m: Mapping[str, Any]) -> list[str]:
    """The walking criteria (:data:`CRITERIA`) that gait metrics ``m``
    (:func:`taga_mj.analysis.gait.run_metrics`) miss; [] for a walking candidate."""
    out = []
    if m.get("status") in ("fell", "diverged"):
        out.append("survives")
    elif m.get("status") != "walking":
        out.append("walking")
    cv = m.get("cycle_period_cv")
    if cv is None or not cv < CONVERGED_CV:
        out.append("converged")
    if not m.get("heel_first"):
        out.append("heel_first")
    if not m.get("state_sequence_ok"):
        out.append("state_order")
    return out


def penalty(m: Mapping[str, Any], duration: float) -> float:
    """0 for a walking candidate, else FAIL plus the grade of the module docstring."""
    miss = misses(m)
    if not miss:
        return 0.0
    if "survives" in miss:
        t = float(m.get("t_end") or 0.0)
        return FAIL + 1.0 + (1.0 - min(max(t / duration, 0.0), 1.0))
    return FAIL + len(miss) / len(CRITERIA)


def paper_objective(m: Mapping[str, Any], x: Sequence[float], duration: float) -> float:
    """The ``paper`` objective: :func:`distance` of x for a walking candidate, else
    :func:`penalty`."""
    p = penalty(m, duration)
    return distance(x) if p == 0.0 else p


def human_objective(m: Mapping[str, Any], terms: Mapping[str, float] | None,
                    duration: float) -> float:
    """The ``human`` objective: sum of HUMAN_WEIGHTS x terms for a walking candidate
    (capped below FAIL; a non-finite term counts as the cap), else :func:`penalty`."""
    p = penalty(m, duration)
    if p != 0.0:
        return p
    cap = FAIL - 1.0
    total = sum(w * float(terms[k]) for k, w in HUMAN_WEIGHTS.items())
    return min(total, cap) if math.isfinite(total) else cap


def human_terms(ga) -> dict[str, float]:
    """The human objective's terms (:data:`HUMAN_WEIGHTS`) of a gait analysis
    (:class:`taga_mj.analysis.gait_analysis.GaitAnalysis`), and for the record each
    joint's RMS [deg], r and the fraction of the cycle within one SD (``<joint>_rms_deg``,
    ``<joint>_r``, ``<joint>_within_1sd``), the GRF's RMS [BW] and r."""
    H, N = human.curves(), human.normative()
    out: dict[str, float] = {}
    for joint, prof in ANGLE_TERMS:
        h, mean = H[joint], ga.profiles[prof].mean
        z = h.sd_units(mean)
        out[joint] = float(np.sqrt(np.mean(z * z)))
        out[f"{joint}_within_1sd"] = float(np.mean(np.abs(z) <= 1.0))
        out[f"{joint}_rms_deg"], out[f"{joint}_r"] = compare_curve(mean, h.mean)
    rms, r = compare_curve(ga.profiles["grf_vertical"].mean, H["grf_vertical"].mean)
    out["grf_vertical"] = rms / GRF_SCALE_BW
    out["grf_vertical_rms_bw"], out["grf_vertical_r"] = rms, r
    for k in SCALAR_TERMS:
        n = N[k]
        out[k] = abs(float(ga.scalars[k]) - n.value) / (0.5 * (n.high - n.low))
    return out


#: The gait metrics kept in an evaluation's result.
_KEPT = ("status", "t_end", "speed_mps", "cycle_period_s", "cycle_period_cv", "n_strides",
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
        x = log_ratios(point.params)
        out: dict[str, Any] = {k: m.get(k) for k in _KEPT}
        out.update(message=res.message, walks=not miss, misses=miss, distance=distance(x),
                   sim_wall_s=res.wall_s)
        if self.objective == "paper":
            out["objective"] = paper_objective(m, x, self.duration)
        else:
            terms = None
            if not miss:
                terms = human_terms(analyse(Run(res.arrays(), m, cfg, None), fine=False))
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


def objective_of(rec: Mapping[str, Any]) -> float:
    """The objective of a run record (:func:`taga_mj.studies.pool.execute`'s): the task's, or
    ERROR_OBJECTIVE for an evaluation that failed."""
    if rec.get("status") != "ok":
        return ERROR_OBJECTIVE
    v = (rec.get("result") or {}).get("objective")
    return float(v) if v is not None else ERROR_OBJECTIVE


# -- evaluating points on the sweep's machinery ----------------------------------------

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


# -- the search ------------------------------------------------------------------------

class Randn:
    """cma's ``randn(lam, n)`` option from a seeded ``numpy.random.Generator`` (its state
    is pickled with the search)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def _default_popsize(n: int) -> int:
    return 4 + int(3 * math.log(n))


def settings_of(objective: str, space: SearchSpace, *, seed: int, popsize: int,
                sigma0: float, start: str, x0: np.ndarray, task: TuneTask) -> dict[str, Any]:
    """What identifies a search (a resume must match it)."""
    return {"objective": objective, "keys": list(space.keys),
            "published": list(space.published), "bound": space.bound, "seed": seed,
            "popsize": popsize, "sigma0": sigma0, "start": start,
            "x0": [float(v) for v in x0], "task": record_fields(task)}


def command_of(settings: Mapping[str, Any], out: str | os.PathLike, evaluations: int,
               groups: str) -> str:
    """The command line that makes this search."""
    cmd = (f"taga-mj tune {settings['objective']} --out {out} --evaluations {evaluations} "
           f"--seed {settings['seed']} --groups {groups} --popsize {settings['popsize']} "
           f"--sigma0 {settings['sigma0']:g} --duration {settings['task']['duration']:g}")
    cmd += f" --start {settings['start']}" if settings["start"] != "paper" else ""
    integrator = settings["task"].get("integrator", "rk4")
    return cmd + (f" --integrator {integrator}" if integrator != "rk4" else "")


def _new_search(x0: np.ndarray, sigma0: float, popsize: int, seed: int, bound: float):
    try:
        import cma          # deferred: needed by the search alone (an optional dependency)
    except ImportError:
        raise ImportError("taga-mj tune needs the cma package: pip install 'cma>=3.3'") from None
    opts = {"popsize": popsize, "bounds": [-bound, bound], "randn": Randn(seed),
            "seed": float("nan"), "verbose": -9}
    return cma.CMAEvolutionStrategy(list(x0), sigma0, opts)


def _load_checkpoint(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            ck = pickle.load(fh)
    except Exception as e:            # a damaged or foreign file, a missing class
        raise ConfigError(f"{path} cannot be read ({type(e).__name__}: {e}); give another "
                          "output folder") from None
    if not isinstance(ck, dict) or ck.get("version") != _CHECKPOINT_VERSION:
        raise ConfigError(f"{path} is not a checkpoint of this taga-mj tune; give another "
                          "output folder")
    return ck


def _save_checkpoint(path: Path, ck: Mapping[str, Any]) -> None:
    def w(tmp):
        with open(tmp, "wb") as fh:
            pickle.dump(dict(ck), fh, protocol=pickle.HIGHEST_PROTOCOL)
    atomic_write(path, w, suffix=".pkl")


def _differences(old: Mapping, new: Mapping) -> list[str]:
    """The settings that differ between a checkpoint's and these, one phrase each."""
    out = []
    for k in list(old) + [k for k in new if k not in old]:
        a, b = old.get(k), new.get(k)
        if json.dumps(a) == json.dumps(b):
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            out += [f"{k}.{d}" for d in _differences(a, b)]
        elif isinstance(a, list) and isinstance(b, list) and len(a) + len(b) > 8:
            out.append(f"{k}: {len(a)} values in the checkpoint, {len(b)} now"
                       if len(a) != len(b) else f"{k}: other values than in the checkpoint")
        else:
            out.append(f"{k}: {a!r} in the checkpoint, {b!r} now")
    return out


def entry(generation: int, rec: Mapping[str, Any], x: Sequence[float]) -> dict[str, Any]:
    """One evaluation of the history, from its run record and log-factors x."""
    res = rec.get("result") or {}
    return {"generation": generation, "eval": rec["index"], "id": rec["id"],
            "objective": objective_of(rec), "walks": bool(res.get("walks", False)),
            "status": res.get("status") if rec.get("status") == "ok" else "error",
            "misses": res.get("misses", list(CRITERIA)), "distance": distance(x),
            **{k: res.get(k) for k in _KEPT if k != "status"},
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
         sigma0: float = DEFAULT_SIGMA0, duration: float = DEFAULT_DURATION,
         start: str = "paper", integrator: str = "rk4", switching: str = "located",
         progress: bool = True,
         final: bool = True) -> dict[str, Any]:
    """Run (or resume) a CMA-ES search; see the module docstring.

    Args:
      objective: ``"paper"`` or ``"human"``.
      out: the output folder.
      groups: the searched groups and values (``"d,e"``; module docstring).
      evaluations: the budget: whole generations of ``popsize`` while they fit in it.
      seed: the seed of CMA-ES's random numbers.
      jobs, dask: where candidates run (:func:`evaluate`).
      resume: continue the search in ``out`` from its checkpoint.
      popsize: candidates per generation (default 4 + 3 ln n).
      sigma0: the initial step, in log-factor units.
      duration: each candidate's walk [s].
      start: the configuration whose searched values are the initial mean.
      integrator: MuJoCo's integrator for the candidates' walks, ``"rk4"`` (the
        default, as ``taga-mj walk``) or ``"implicitfast"`` (about 2.5x faster a step;
        check the result on RK4 with ``taga-mj walk --config best.toml``).
      progress: the progress bar on stderr.
      final: walk the best again and analyse it finely (``best/``, ``best.json``).
    Returns:
      The summary (what ``tune.json`` holds).
    Raises:
      ConfigError: a bad setting, or ``out`` holds another search (or this one without
        ``resume``); KeyboardInterrupt after Ctrl-C, once checkpoint and history are
        written.
    """
    t_start = time.perf_counter()
    task = TuneTask(objective, duration, scheme=Scheme(integrator=integrator, switching=switching,
                                                       where="tune --"))
    space = SearchSpace.parse(groups)
    group_text = groups if isinstance(groups, str) else ",".join(groups)
    x0 = space.log_factors({k: published(k, load_config(start)) for k in space.keys})
    outside = [k for k, v in zip(space.keys, x0) if abs(v) > space.bound]
    if outside:
        raise ConfigError(f"tune --start {start}: {', '.join(outside)} lie beyond the bound "
                          f"of the search (factors 1/{math.exp(space.bound):g} .. "
                          f"{math.exp(space.bound):g} of the published values)")
    popsize = _default_popsize(space.n) if popsize is None else popsize
    if isinstance(popsize, bool) or not isinstance(popsize, int) or popsize < 2:
        raise ConfigError(f"tune --popsize: {popsize!r} must be an integer >= 2")
    if not (isinstance(sigma0, (int, float)) and math.isfinite(sigma0) and 0 < sigma0 <= space.bound):
        raise ConfigError(f"tune --sigma0: {sigma0!r} must be > 0 and <= {space.bound:.3g} "
                          "(log-factor units)")
    if isinstance(evaluations, bool) or not isinstance(evaluations, int) or evaluations < popsize:
        raise ConfigError(f"tune --evaluations: {evaluations!r} is less than one generation "
                          f"(popsize {popsize}); give more, or a smaller --popsize")
    try:
        check_execution(jobs, dask)
    except ValueError as e:
        raise ConfigError(f"tune: {e}") from None
    settings = settings_of(objective, space, seed=seed, popsize=popsize, sigma0=float(sigma0),
                           start=start, x0=x0, task=task)
    out = writable_dir(out)
    ck_path = out / CHECKPOINT
    if ck_path.exists() and resume:
        ck = _load_checkpoint(ck_path)
        diffs = _differences(ck["settings"], settings)
        if diffs:
            more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
            raise ConfigError(f"{out} holds another search: {'; '.join(diffs[:3])}{more}. "
                              "Resume it with the settings it was started with, or give "
                              "another output folder")
        es, history, generation = ck["es"], list(ck["history"]), int(ck["generation"])
        t_start -= float(ck.get("wall_s", 0.0))        # wall time counts over the sessions
    else:
        held = ck_path.exists() or any((out / "runs").glob("*.json"))
        if held and not resume:
            raise ConfigError(f"{out} already holds a search; pass --resume to continue it, "
                              "or give another output folder")
        es, history, generation = _new_search(x0, float(sigma0), popsize, seed, space.bound), [], 0
    command = command_of(settings, out, evaluations, group_text)
    meta = {"command": command, "settings": settings, "evaluations": evaluations,
            "searched": space.describe()}
    bar = Progress(popsize * (evaluations // popsize), len(history), label="tune",
                   per_tenth=False, enabled=progress)
    best = best_of(history)
    stop: dict[str, Any] = {}
    workers = Workers(jobs, dask)       # one pool (or client) for every generation
    try:
        while len(history) + popsize <= evaluations and not stop:
            X = es.ask()
            n0 = len(history)
            points = [Point(f"eval-{n0 + k:05d}", n0 + k, space.values(x))
                      for k, x in enumerate(X)]
            recs = evaluate(task, points, out / "runs", workers=workers,
                            on_result=lambda r: bar.update(
                                r.get("status") != "ok", _search_state(generation, best)))
            es.tell(X, [objective_of(r) for r in recs])
            history += [entry(generation, r, x) for r, x in zip(recs, X)]
            generation += 1
            best = best_of(history)
            _save_checkpoint(ck_path, {"version": _CHECKPOINT_VERSION, "settings": settings,
                                       "es": es, "history": history, "generation": generation,
                                       "wall_s": time.perf_counter() - t_start})
            write_history(out, history, space)
            bar.log(_search_state(generation, best))
            stop = dict(es.stop())
    except KeyboardInterrupt:
        bar.close()
        _finish(out, history, space, meta, t_start, {"interrupted": True}, False)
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
    return _finish(out, history, space, meta, t_start, reason, final, task)


def _finish(out: Path, history: list, space: SearchSpace, meta: dict, t_start: float,
            reason: Mapping, final: bool, task: TuneTask | None = None) -> dict[str, Any]:
    """Write history, best.toml, the plot and tune.json (and, with ``final``, the best's
    fine analysis)."""
    write_history(out, history, space)
    best = best_of(history)
    summary: dict[str, Any] = {**meta, "n_evaluations": len(history),
                               "n_generations": (history[-1]["generation"] + 1) if history else 0,
                               "n_walking": sum(e["walks"] for e in history),
                               "wall_s": time.perf_counter() - t_start,
                               "stopped": {k: str(v) for k, v in reason.items()}}
    if best is not None:
        write_best(out / "best.toml", best, space, meta["command"], len(history))
        summary["best"] = {k: best[k] for k in ("eval", "id", "generation", "objective", "walks",
                                                "distance", "params")}
        write_plot(out / "convergence.png", history)
        if final and task is not None and best["walks"]:
            summary["best_fine"] = config_summary(out / "best.toml", task, out / "best")
            save_json(out / "best.json", summary["best_fine"])
    save_json(out / "tune.json", summary)
    return summary


# -- outputs ---------------------------------------------------------------------------

_TERM_COLUMNS = tuple(HUMAN_WEIGHTS) + ("hip_rms_deg", "knee_rms_deg", "ankle_rms_deg",
                                        "hip_within_1sd", "knee_within_1sd", "ankle_within_1sd",
                                        "grf_vertical_rms_bw")


def write_history(out: Path, history: Sequence[Mapping[str, Any]], space: SearchSpace) -> None:
    """``history.json`` (every entry) and ``history.csv`` (one row per evaluation)."""
    save_json(out / "history.json", {"keys": list(space.keys), "published": list(space.published),
                                     "evaluations": list(history)})
    head = ["generation", "eval", "id", "objective", "walks", "status", "misses", "distance",
            *[k for k in _KEPT if k != "status"]]
    with_terms = any(e.get("terms") for e in history)
    cols = head + ([f"term.{k}" for k in _TERM_COLUMNS] if with_terms else []) + list(space.keys)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for e in history:
        row = [e[k] if k != "misses" else "+".join(e["misses"]) for k in head]
        if with_terms:
            row += [(e.get("terms") or {}).get(k) for k in _TERM_COLUMNS]
        row += [e["params"][k] for k in space.keys]
        w.writerow(["" if v is None else repr(v) if isinstance(v, float) else v for v in row])
    write_text(out / "history.csv", buf.getvalue())


def write_best(path: Path, best: Mapping[str, Any], space: SearchSpace, command: str,
               n: int) -> None:
    """The best evaluation as a configuration file (``base = "paper"``, the searched
    values), with where it came from in comments."""
    walks = "walks" if best["walks"] else f"does NOT walk (misses {', '.join(best['misses'])})"
    text = (f"The best of {n} evaluations of the search (taga_mj/studies/tune.py): {best['id']}, "
            f"generation {best['generation']}, objective {best['objective']:.6g}; {walks} from "
            f"list K; distance to the published values sum(log^2) = {best['distance']:.6g}. "
            f"Searched: {space.describe()} (log-factors on the published values); every other "
            "value as published.")
    lines = [f"# {command}"]
    lines += [f"# {line}" for line in textwrap.wrap(text, 86, break_on_hyphens=False)]
    lines += ['base = "paper"', ""]
    by: dict[str, list[str]] = {}
    for k in space.keys:
        g, name = k.split(".")
        by.setdefault(g, []).append(f"{name} = {float(best['params'][k])!r}")
    for g, rows in by.items():
        lines += [f"[{g}]", *rows, ""]
    write_text(path, "\n".join(lines))


def generation_stats(history: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
    """Per generation: ``generation``, ``best`` and ``median`` objective, and the best
    so far (``best_so_far``), each (g,)."""
    gens = sorted({e["generation"] for e in history})
    f = [[e["objective"] for e in history if e["generation"] == g] for g in gens]
    best = np.array([min(v) for v in f])
    return {"generation": np.array(gens), "best": best,
            "median": np.array([float(np.median(v)) for v in f]),
            "best_so_far": np.minimum.accumulate(best)}


def write_plot(path: Path, history: Sequence[Mapping[str, Any]]) -> None:
    """``convergence.png``: best and median objective per generation, best so far; the
    penalty's start (FAIL) marked."""
    import matplotlib          # deferred: loaded only to draw (Agg, no display)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    s = generation_stats(history)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(s["generation"], s["median"], "o-", ms=3, label="median of the generation")
    ax.plot(s["generation"], s["best"], "o-", ms=3, label="best of the generation")
    ax.plot(s["generation"], s["best_so_far"], "k--", lw=1, label="best so far")
    ax.axhline(FAIL, color="r", lw=0.8, ls=":", label=f"{FAIL:g}: not walking above")
    ax.set_yscale("log")
    ax.set_xlabel("generation")
    ax.set_ylabel("objective (lower is better)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120), suffix=".png")
    plt.close(fig)


# -- a configuration's gait against the human data -----------------------------------

def config_summary(config: str | os.PathLike, task: TuneTask | None = None,
                   out: str | os.PathLike | None = None) -> dict[str, Any]:
    """A configuration (name or file) walked as ``task`` walks (default: 60 s, MuJoCo
    native RK4) and analysed finely (GRF from 0.25 ms cycles): distance to the published
    values (over every numeric value that differs), the walking criteria, both
    objectives' values, the human terms, every curve's RMS and r
    (:func:`taga_mj.analysis.comparison.human_comparison`) and the scalar metrics. With ``out``,
    the walk is written there as ``taga-mj walk`` writes it."""
    task = TuneTask("human") if task is None else task
    # the configuration's own switching (and rk): the file's walk, whatever the search's
    task = dataclasses.replace(task, scheme=dataclasses.replace(task.scheme, switching=None,
                                                                rk=None))
    cfg = load_config(str(config))
    diff = _changed(cfg)
    x = log_ratios(diff)
    res = task.walk(cfg)
    exp = Experiment(name=f"tune {Path(str(config)).stem}", duration=task.duration,
                     config=str(config), scheme=task.scheme)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(out) if out is not None else Path(tmp)
        write_run(res, exp, writable_dir(folder))
        run = load_run(folder)
        m = dict(run.metrics)
        miss = misses(m)
        summary: dict[str, Any] = {
            "config": str(config), "changed": diff, "distance": distance(x),
            "duration_s": task.duration, "engine": res.engine, "walks": not miss,
            "misses": miss, "metrics": {k: m.get(k) for k in _KEPT},
            "objective_paper": paper_objective(m, x, task.duration)}
        if not miss:
            ga = analyse(run, fine=True)
            terms = human_terms(ga)
            summary.update(
                objective_human=human_objective(m, terms, task.duration), terms=terms,
                grf_source=ga.grf_source,
                curves={c.model: {"label": c.label, "rms": c.rms, "r": c.r, "unit": c.unit,
                                  "rms_no_collision": c.rms_no_collision}
                        for c in human_comparison(ga)},
                scalars={s.metric: {"model": s.model, "human": s.human, "low": s.low,
                                    "high": s.high, "within": s.within}
                         for s in scalar_comparison(ga)})
    return finite(summary)


def _changed(cfg: Config) -> dict[str, float]:
    """The numeric values of ``cfg`` that differ from the published ones."""
    paper = paper_config()
    out = {}
    for g in GROUPS:
        for f in dataclasses.fields(getattr(cfg, g)):
            v, p = getattr(getattr(cfg, g), f.name), getattr(getattr(paper, g), f.name)
            if f.metadata["kind"] == "real" and v != p:
                out[f"{g}.{f.name}"] = float(v)
    return out


# -- command line ------------------------------------------------------------------------

def main(argv: Sequence[str] | None = None) -> int:
    """``taga-mj tune OBJECTIVE --out DIR ...``; returns the exit status: 0, 2 for a
    refused input, 1 when a worker died, 130 after Ctrl-C."""
    ap = argparse.ArgumentParser(
        prog="taga-mj tune",
        description="CMA-ES search of the model's parameters from list K: 'paper', the "
                    "configuration nearest the published values that walks; 'human', the "
                    "walking gait nearest the human data (see taga_mj/studies/tune.py).")
    ap.add_argument("objective", choices=OBJECTIVES)
    ap.add_argument("--out", required=True, metavar="DIR")
    ap.add_argument("--evaluations", type=int, default=DEFAULT_EVALUATIONS, metavar="N",
                    help=f"budget: whole generations while they fit (default "
                         f"{DEFAULT_EVALUATIONS})")
    ap.add_argument("--seed", type=int, default=1, metavar="S",
                    help="seed of CMA-ES's random numbers (default 1)")
    ap.add_argument("--groups", default=DEFAULT_GROUPS, metavar="G,G",
                    help=f"searched values: the paper's lists {', '.join(PAPER_LISTS)}, "
                         f"configuration groups or group.name (default {DEFAULT_GROUPS})")
    add_execution_args(ap)
    ap.add_argument("--resume", action="store_true", help="continue the search in DIR")
    ap.add_argument("--popsize", type=int, default=None, metavar="P",
                    help="candidates per generation (default 4 + 3 ln n)")
    ap.add_argument("--sigma0", type=float, default=DEFAULT_SIGMA0, metavar="X",
                    help=f"initial step in log-factor units (default {DEFAULT_SIGMA0:g})")
    ap.add_argument("--integrator", choices=tuple(INTEGRATORS), default="rk4",
                    help="MuJoCo's integrator for the candidates (default rk4; implicitfast "
                         "is about 2.5x faster a step: check the best on rk4)")
    ap.add_argument("--duration", type=float, default=DEFAULT_DURATION, metavar="SECONDS",
                    help=f"each candidate's walk from list K (default {DEFAULT_DURATION:g} s)")
    ap.add_argument("--start", default="paper", metavar="NAME|FILE",
                    help="configuration whose searched values are the initial mean "
                         "(default paper)")
    ap.add_argument("--switching", choices=SWITCHING, default="located",
                    help="the candidates' sim.switching (taga_mj.sim.switching; default located)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    try:
        s = tune(args.objective, args.out, groups=args.groups, evaluations=args.evaluations,
                 seed=args.seed, jobs=args.jobs, dask=args.dask, resume=args.resume,
                 popsize=args.popsize, sigma0=args.sigma0, duration=args.duration,
                 integrator=args.integrator, switching=args.switching,
                 start=args.start, progress=not args.quiet)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except (ConfigError, ValueError) as e:
        print(f"taga-mj tune: error: {e}", file=sys.stderr)
        return 2
    except (RuntimeError, ImportError) as e:
        print(f"taga-mj tune: {e}", file=sys.stderr)
        return 1
    b = s.get("best") or {}
    print(f"tune done: {s['n_evaluations']} evaluations in {s['n_generations']} generations, "
          f"{s['n_walking']} walking, {s['wall_s']:.1f} s; best {b.get('id')} objective "
          f"{b.get('objective', float('nan')):.6g} ({'walks' if b.get('walks') else 'does not walk'}"
          f", distance {b.get('distance', float('nan')):.4g}); wrote "
          f"{Path(args.out) / 'best.toml'}, history.csv, convergence.png")
    return 0


if __name__ == "__main__":
    # through the module's import name, so that pickled tasks name taga_mj.studies.tune.TuneTask
    from taga_mj.studies.tune import main as _main
    sys.exit(_main())
