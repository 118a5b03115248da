"""Parameter sweeps: many runs of one task over a grid or seeded random samples, in
parallel, each run written as it finishes, so that an interrupted sweep resumes.

A sweep is data (an experiment's TOML file can hold it):

* ``{"grid": {"sensory.q6": [2.5, 2.7, 2.9], "oscillator.u0": [5.5, 6.0]}}``: the
  Cartesian product, in the order of nested loops over the keys as written (the
  last key varies fastest, as :func:`itertools.product`);
* ``{"random": {"n": 100, "seed": 1, "ranges": {"sensory.q6": [2.0, 3.5],
  "impedance.pi1": [250, 1000]}, "log": ["impedance.pi1"]}}``: ``n`` seeded uniform
  samples, ``U = numpy.random.default_rng(seed).random((n, k))`` over the ``k`` keys
  as written; point i is row i, ``lo + U (hi - lo)``, or log-uniform
  (``exp(log lo + U (log hi - log lo))``) for the keys listed in ``log``. The first m
  points of a sweep of n are those of the same sweep with n = m.

Keys are configuration keys (``group.name``, :mod:`taga_mj.config.params`); an unknown key or
a value outside its range is refused (:class:`~taga_mj.errors.ConfigError` naming the
key) before anything runs. Nested tables (``[sweep.grid.sensory]`` ``q6 = [...]``)
read as their dotted keys. Point i has the id ``run-0007`` (its index, four digits or
more) and its values; the same spec always gives the same points and ids.

:func:`run_sweep` calls ``task(point) -> dict`` for every point: in a local process
pool (``jobs`` workers), in this process (``jobs=1``) or on a Dask cluster
(``dask="tcp://..."`` or a ``distributed.Client``). Output folder ``OUT``:

* ``OUT/sweep.json``: the spec, the task (its type and fields) and the points; a
  resume must match it.
* ``OUT/runs/<id>.json``: one file per finished run, written atomically as soon as it
  finishes: ``id``, ``index``, ``params``, ``status`` (``"ok"``, or ``"error"`` with
  ``error`` and ``traceback``: a failing point does not stop the sweep), ``wall_s``,
  ``worker`` (host:pid) and the task's ``result``.
* ``OUT/summary.csv`` and ``OUT/summary.json``: one row per finished run (``id``, the
  parameters, ``status``, ``error``, ``wall_s``, then the result's scalar fields as
  ``result.<name>``, nested dicts flattened with dots), written at the end and when
  interrupted.

:class:`WalkTask` is the model's task: a walk from list K of a base configuration with
the point's overrides, returning :func:`taga_mj.analysis.gait.run_metrics`'s metrics.

    python -m taga_mj.studies.sweep SWEEP.toml --out DIR [--jobs N | --dask tcp://HOST:8786]
        [--resume]

reads ``[sweep]`` (``grid`` or ``random`` as above) and ``[task]`` (the fields of
:class:`WalkTask`, its scheme by the keys engine, mode, integrator, contact, switching,
rk: :meth:`WalkTask.from_table`) from the file; Ctrl-C keeps every finished run, writes the summary
and exits with status 130.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import itertools
import json
import math
import os
import sys
import time
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..analysis.gait import TRANSIENT_S, nan_to_none, run_metrics
from ..config.load import load_config, read_toml
from ..config.params import apply_overrides, paper_config
from ..errors import ConfigError
from ..files import plain_json, save_json, writable_dir, write_text
from ..model.neural.controller import NeuralController
from ..sim.engines.factory import SCHEME_KEYS, Scheme, record_fields
from ..sim.simulate import simulate
from .pool import Point, add_execution_args, check_execution, run_points
from .progress import Progress

#: Exit status of the command line after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130
_KINDS = ("grid", "random")
_RANDOM_ENTRIES = ("n", "seed", "ranges", "log")


class SweepError(ConfigError):
    """An output folder that cannot take this sweep (another sweep's runs, a different
    spec on resume); the message says what differs and what to do."""


@dataclass(frozen=True)
class Sweep:
    """A sweep's spec (normalised: dotted keys, lists) and its points, in order."""

    spec: Mapping[str, Any]
    points: tuple[Point, ...]

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any], base=None) -> "Sweep":
        """The points of ``spec`` (``{"grid": ...}`` or ``{"random": ...}``, see the
        module docstring), each checked against ``base`` (a
        :class:`~taga_mj.config.params.Config`; default the paper's values)."""
        spec = _normalise(spec)
        kind = next(iter(spec))
        rows = _grid(spec["grid"]) if kind == "grid" else _random(spec["random"])
        width = max(4, len(str(len(rows) - 1)))
        points = tuple(Point(f"run-{i:0{width}d}", i, row) for i, row in enumerate(rows))
        check_points(points, base)
        return cls(spec, points)


def check_points(points: Sequence[Point], base=None) -> None:
    """Refuse (ConfigError naming the key and the point) any point whose overrides do
    not apply to ``base`` (default: the paper's values)."""
    cfg = paper_config() if base is None else base
    for p in points:
        for key in p.params:
            if not isinstance(key, str) or key.count(".") != 1:
                raise ConfigError(f"sweep: key {key!r} must have the form group.name "
                                  "(e.g. sensory.q6)")
        apply_overrides(cfg, p.params, source=f"sweep {p.id}")


def _flat(table: Any, where: str) -> dict[str, Any]:
    """``{"sensory": {"q6": v}}`` or ``{"sensory.q6": v}`` -> ``{"sensory.q6": v}``."""
    if not isinstance(table, Mapping) or not table:
        raise ConfigError(f"sweep {where}: expected a table of group.name = ..., got {table!r}")
    out: dict[str, Any] = {}
    for k, v in table.items():
        if isinstance(v, Mapping):
            out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            out[k] = v
    return out


def _normalise(spec: Mapping[str, Any]) -> dict[str, Any]:
    """The spec with dotted keys and plain lists, every entry checked."""
    if not isinstance(spec, Mapping):
        raise ConfigError(f"sweep: expected a table with 'grid' or 'random', got {spec!r}")
    kinds = [k for k in spec if k in _KINDS]
    other = [k for k in spec if k not in _KINDS]
    if other or len(kinds) != 1:
        raise ConfigError("sweep: give exactly one of 'grid' or 'random'"
                          + (f" (unknown entries: {', '.join(map(str, other))})" if other else ""))
    if kinds[0] == "grid":
        grid = _flat(spec["grid"], "grid")
        for key, values in grid.items():
            if not isinstance(values, (list, tuple)) or not values:
                raise ConfigError(f"sweep grid: {key} must be a non-empty list of values, "
                                  f"got {values!r}")
        return {"grid": {k: list(v) for k, v in grid.items()}}
    rnd = spec["random"]
    if not isinstance(rnd, Mapping):
        raise ConfigError(f"sweep random: expected a table with n, seed, ranges, got {rnd!r}")
    unknown = [k for k in rnd if k not in _RANDOM_ENTRIES]
    if unknown:
        raise ConfigError(f"sweep random: unknown entries {', '.join(unknown)}; "
                          f"entries are {', '.join(_RANDOM_ENTRIES)}")
    for name in ("n", "seed"):
        v = rnd.get(name)
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if name == "n" else 0):
            raise ConfigError(f"sweep random: {name} must be an integer "
                              f"{'>= 1' if name == 'n' else '>= 0'}, got {v!r}")
    ranges = _flat(rnd.get("ranges"), "random.ranges")
    log = rnd.get("log", [])
    if not isinstance(log, (list, tuple)) or any(k not in ranges for k in log):
        raise ConfigError(f"sweep random: log must list keys of ranges ({', '.join(ranges)}), "
                          f"got {log!r}")
    for key, r in ranges.items():
        ok = (isinstance(r, (list, tuple)) and len(r) == 2
              and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                      and math.isfinite(x) for x in r) and r[0] < r[1])
        if not ok:
            raise ConfigError(f"sweep random: {key} must be a range [lo, hi] of two finite "
                              f"numbers with lo < hi, got {r!r}")
        if key in log and r[0] <= 0:
            raise ConfigError(f"sweep random: {key} is sampled log-uniformly, so its range "
                              f"must be > 0, got {list(r)}")
    return {"random": {"n": rnd["n"], "seed": rnd["seed"],
                       "ranges": {k: [float(a), float(b)] for k, (a, b) in ranges.items()},
                       "log": list(log)}}


def _grid(grid: Mapping[str, list]) -> list[dict[str, Any]]:
    keys = list(grid)
    return [dict(zip(keys, values)) for values in itertools.product(*grid.values())]


def _random(rnd: Mapping[str, Any]) -> list[dict[str, Any]]:
    keys = list(rnd["ranges"])
    u = np.random.default_rng(rnd["seed"]).random((rnd["n"], len(keys)))
    cols = []
    for j, key in enumerate(keys):
        lo, hi = rnd["ranges"][key]
        if key in rnd["log"]:
            cols.append(np.exp(math.log(lo) + u[:, j] * (math.log(hi) - math.log(lo))))
        else:
            cols.append(lo + u[:, j] * (hi - lo))
    return [dict(zip(keys, map(float, row))) for row in zip(*cols)]


# -- the model's task ----------------------------------------------------------------

@dataclass(frozen=True)
class WalkTask:
    """Walk the base configuration ``config`` (with the fixed ``sets``, then the point's
    overrides) from list K for ``duration`` s on ``scheme`` and return the gait metrics
    (:func:`taga_mj.analysis.gait.run_metrics`: status, speed, cycle period and CV, heel first,
    state order, ...) with the run's message, ``t_end``, ``t_fall`` and ``sim_wall_s``.
    Picklable; its fields are recorded in ``OUT/sweep.json``, the scheme by its keys
    (engine, mode resolved, integrator, contact, and switching, rk and step where it
    sets them: :func:`taga_mj.sim.engines.factory.record_fields`), as a ``[task]`` table
    gives them (:meth:`from_table`)."""

    config: str = "default"
    duration: float = 20.0
    scheme: Scheme = Scheme()
    sets: tuple[str, ...] = ()
    transient: float = TRANSIENT_S

    def __post_init__(self):
        if not isinstance(self.config, str):
            raise ConfigError(f"task config: {self.config!r} must be a configuration's name "
                              "or a TOML file")
        if not isinstance(self.sets, (list, tuple)) or not all(isinstance(x, str)
                                                                for x in self.sets):
            raise ConfigError(f"task sets: {self.sets!r} must be a list of "
                              "'group.name=value' strings")
        object.__setattr__(self, "sets", tuple(self.sets))
        if not (isinstance(self.transient, (int, float)) and not isinstance(self.transient, bool)
                and math.isfinite(self.transient) and self.transient >= 0):
            raise ConfigError(f"task transient: {self.transient!r} must be a number >= 0 s")
        if not isinstance(self.scheme, Scheme):
            raise ConfigError(f"task scheme: {self.scheme!r} is not a Scheme")
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration)
                and self.duration > 0):
            raise ConfigError(f"task duration: {self.duration!r} must be a number > 0 s")

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "task") -> "WalkTask":
        """The task of a sweep file's ``[task]`` table: the fields, and the scheme by its
        keys (:data:`taga_mj.sim.engines.factory.SCHEME_KEYS`); an unknown key is refused
        naming it."""
        if not isinstance(table, Mapping):
            raise ConfigError(f"{where}: expected a table, got {type(table).__name__} {table!r}")
        names = [f.name for f in dataclasses.fields(cls) if f.name != "scheme"]
        bad = [k for k in table if k not in names and k not in SCHEME_KEYS]
        if bad:
            raise ConfigError(f"{where}: unknown {', '.join(bad)}; fields are "
                              f"{', '.join(sorted(names + list(SCHEME_KEYS)))}")
        scheme = Scheme.from_dict({k: v for k, v in table.items() if k in SCHEME_KEYS}, where)
        return cls(**{k: v for k, v in table.items() if k in names}, scheme=scheme)

    def base(self):
        """The base configuration (``config`` with ``sets``, then the scheme's
        switching, rk and step)."""
        return load_config(self.config, [*self.sets, *self.scheme.sets()])

    def check(self, points: Sequence[Point]) -> None:
        """Refuse, before anything runs, a point that does not apply to the base
        configuration or sets what the scheme sets (its switching or rk, which apply
        last), or a scheme that the configuration cannot run."""
        cfg = self.base()
        check_points(points, cfg)
        fixed = {s.split("=")[0] for s in self.scheme.sets()}
        for p in points:
            both = sorted(fixed & set(p.params))
            if both:
                raise ConfigError(f"sweep {p.id}: {', '.join(both)} is the task's scheme's "
                                  f"({self.scheme.words()}); leave it to the configuration "
                                  "(no switching or rk in [task]) to sweep it")
        try:
            self.scheme.make_engine(cfg)
        except ValueError as e:
            s = self.scheme
            raise ConfigError(f"task: engine {s.engine}, mode {s.mode}, integrator "
                              f"{s.integrator}, contact {s.contact}: {e}") from None

    def __call__(self, point: Point) -> dict[str, Any]:
        cfg = self.scheme.configure(apply_overrides(self.base(), point.params,
                                                    source=f"sweep {point.id}"))
        engine = self.scheme.make_engine(cfg)
        res = simulate(engine, NeuralController(cfg), self.duration,
                       record_dt=cfg.sim.record_dt)
        m = nan_to_none(run_metrics(res, transient=self.transient))
        return {"status": m.pop("status"), "message": res.message, "t_fall": res.t_fall,
                **m, "sim_wall_s": res.wall_s}


# -- running -------------------------------------------------------------------------

def run_sweep(task: Callable[[Point], Mapping], sweep: Sweep | Mapping[str, Any],
              out: str | os.PathLike, *, jobs: int | None = None, dask: Any = None,
              resume: bool = False, retry_errors: bool = False,
              progress: bool = True) -> dict[str, Any]:
    """Run ``task`` at every point of ``sweep`` and write ``out`` (see the module
    docstring for the layout).

    Args:
      task: ``task(point) -> dict``, picklable for a pool or a cluster (a module-level
        function or an instance such as :class:`WalkTask`). A task with a
        ``check(points)`` method has it called first (it raises ConfigError). A task
        is known again on resume by its name, and a dataclass task also by its fields:
        give a task with settings as a dataclass (not a ``functools.partial``).
      sweep: a :class:`Sweep` or its spec (``{"grid": ...}`` / ``{"random": ...}``).
      jobs: local worker processes (default ``os.cpu_count()``); ``1`` runs every point
        in this process, without a pool.
      dask: a scheduler address (``"tcp://host:8786"``) or a ``distributed.Client``;
        the runs go to that cluster instead of local processes (not with ``jobs``).
      resume: skip the points whose run file exists and reads back (a half-written or
        unreadable one is run again); ``out`` must hold this same sweep.
      retry_errors: with ``resume``, run again the points recorded as errors.
      progress: a one-line progress bar on stderr.
    Returns:
      The summary (what ``OUT/summary.json`` holds).
    Raises:
      SweepError: ``out`` holds another sweep, or this one without ``resume``.
      KeyboardInterrupt: after Ctrl-C, once the finished runs and the summary are written.
    """
    if not isinstance(sweep, Sweep):
        sweep = Sweep.from_spec(sweep)
    check_execution(jobs, dask)
    check = getattr(task, "check", None)
    if callable(check):
        check(sweep.points)
    out = Path(out)
    runs = out / "runs"
    _claim(out, _record_of(sweep, task), resume)
    finished = _finished(sweep.points, runs, retry_errors) if resume else {}
    todo = [p for p in sweep.points if p.id not in finished]
    bar = Progress(len(sweep.points), len(finished), enabled=progress)
    bar.show()
    results = run_points(task, todo, jobs=jobs, dask=dask)
    try:
        for rec in results:
            save_json(runs / f"{rec['id']}.json", rec)
            finished[rec["id"]] = rec
            bar.update(rec["status"] == "error")
    except KeyboardInterrupt:
        bar.close()
        results.close()
        _summarise(out, sweep, finished)
        left = len(sweep.points) - len(finished)
        print(f"sweep interrupted: {len(finished)} of {len(sweep.points)} runs done, in {out}; "
              f"run it again with --resume (resume=True) to finish the other {left}",
              file=sys.stderr, flush=True)
        raise
    except BaseException:
        bar.close()
        results.close()
        _summarise(out, sweep, finished)
        raise
    bar.close()
    return _summarise(out, sweep, finished)


# -- the output folder ---------------------------------------------------------------

def _task_record(task) -> dict[str, Any]:
    """What identifies a task in ``sweep.json``: the function's name, or the object's
    type and, for a dataclass, its fields (a scheme by its keys)."""
    if isinstance(task, (types.FunctionType, types.BuiltinFunctionType)):
        return {"type": f"{task.__module__}.{task.__qualname__}"}
    rec: dict[str, Any] = {"type": f"{type(task).__module__}.{type(task).__qualname__}"}
    if dataclasses.is_dataclass(task):
        rec["fields"] = record_fields(task)
    return rec


def _record_of(sweep: Sweep, task) -> dict[str, Any]:
    rec = {"spec": sweep.spec, "task": _task_record(task),
           "points": [{"id": p.id, "params": dict(p.params)} for p in sweep.points]}
    return plain_json(rec)


def _differences(old: Any, new: Any, path: str, out: list[str]) -> None:
    if isinstance(old, dict) and isinstance(new, dict):
        for k in list(old) + [k for k in new if k not in old]:
            where = f"{path}.{k}" if path else str(k)
            if k not in old:
                out.append(f"{where}: absent in sweep.json, {new[k]!r} now")
            elif k not in new:
                out.append(f"{where}: {old[k]!r} in sweep.json, absent now")
            else:
                _differences(old[k], new[k], where, out)
    elif (isinstance(old, list) and isinstance(new, list) and len(old) == len(new)
          and all(isinstance(x, dict) for x in old + new)):
        for i, (a, b) in enumerate(zip(old, new)):
            _differences(a, b, f"{path}[{i}]", out)
    elif isinstance(old, list) and isinstance(new, list) and len(old) != len(new) \
            and all(isinstance(x, dict) for x in old + new):
        out.append(f"{path}: {len(old)} in sweep.json, {len(new)} now")
    elif old != new:
        out.append(f"{path}: {old!r} in sweep.json, {new!r} now")


def _claim(out: Path, record: dict[str, Any], resume: bool) -> None:
    """Make ``out`` this sweep's folder: write ``sweep.json``, or check the one there."""
    meta = out / "sweep.json"
    runs = out / "runs"
    if not meta.exists():
        if runs.is_dir() and any(runs.glob("*.json")):
            raise SweepError(f"{runs} holds run files but {meta} is missing; give another "
                             "output folder")
        save_json(meta, record)
        return
    try:
        old = json.loads(meta.read_text())
    except (OSError, ValueError) as e:
        raise SweepError(f"{meta} cannot be read ({e}); give another output folder") from None
    diffs: list[str] = []
    for part in ("spec", "task"):
        _differences(old.get(part), record[part], part, diffs)
    if not diffs:
        _differences(old.get("points"), record["points"], "points", diffs)
    if diffs:
        more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
        raise SweepError(f"{out} holds another sweep: {'; '.join(diffs[:3])}{more}. "
                         + ("Resume it with the spec and task it was started with, or give "
                            "another output folder" if resume else "Give another output folder"))
    n = sum(1 for _ in runs.glob("*.json")) if runs.is_dir() else 0
    if n and not resume:
        raise SweepError(f"{out} already holds {n} of {len(record['points'])} runs of this "
                         "sweep; pass --resume (resume=True) to finish it, or give another "
                         "output folder")


def read_run(path: Path) -> dict[str, Any] | None:
    """A run record, or None where the file is missing, half-written or unreadable."""
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or rec.get("status") not in ("ok", "error") \
            or rec.get("id") != path.stem:
        return None
    return rec


def _finished(points: Sequence[Point], runs: Path, retry_errors: bool) -> dict[str, dict]:
    """The readable run records of ``points`` in ``runs`` (errors left out with
    ``retry_errors``); stale temporary files of a killed write are removed."""
    for tmp in runs.glob(".run-*.json.*"):
        tmp.unlink(missing_ok=True)
    out = {}
    for p in points:
        rec = read_run(runs / f"{p.id}.json")
        if rec is not None and not (retry_errors and rec["status"] == "error"):
            out[p.id] = rec
    return out


_SCALARS = (str, int, float, bool, type(None))


def _flatten(d: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(_flatten(v, f"{prefix}{k}."))
        elif isinstance(v, _SCALARS):
            out[f"{prefix}{k}"] = v
    return out


def _summarise(out: Path, sweep: Sweep, finished: Mapping[str, dict]) -> dict[str, Any]:
    """Write ``summary.csv`` and ``summary.json`` over the finished runs, in point
    order; returns the summary."""
    rows = []
    for p in sweep.points:
        rec = finished.get(p.id)
        if rec is None:
            continue
        row = {"id": p.id, **dict(p.params), "status": rec["status"],
               "error": rec.get("error"), "wall_s": rec.get("wall_s")}
        row.update(_flatten(rec.get("result") or {}, "result."))
        rows.append(row)
    columns = list(dict.fromkeys(k for r in rows for k in r))
    n_err = sum(r["status"] == "error" for r in rows)
    summary = {"n_points": len(sweep.points), "n_done": len(rows), "n_ok": len(rows) - n_err,
               "n_error": n_err, "columns": columns, "rows": rows}
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text(out / "summary.csv", buf.getvalue())
    save_json(out / "summary.json", summary)
    return summary


# -- command line --------------------------------------------------------------------

def read_sweep_file(path: str | os.PathLike) -> tuple[dict[str, Any], dict[str, Any]]:
    """(``[sweep]``, ``[task]``) of a sweep file."""
    data, src = read_toml(str(path), what="sweep")
    unknown = [k for k in data if k not in ("sweep", "task")]
    if unknown or "sweep" not in data:
        raise ConfigError(f"{src}: expected the tables [sweep] and (optionally) [task]"
                          + (f"; unknown: {', '.join(unknown)}" if unknown else ""))
    for k in ("sweep", "task"):
        if k in data and not isinstance(data[k], dict):
            raise ConfigError(f"{src}: [{k}] must be a table, got {type(data[k]).__name__}")
    return data["sweep"], data.get("task", {})


def main(argv: Sequence[str] | None = None, *, task: Callable | None = None) -> int:
    """``python -m taga_mj.studies.sweep FILE --out DIR``; ``task`` replaces the file's
    ``[task]`` (a :class:`WalkTask`). Returns the exit status: 0, 2 for a refused
    input, 130 after Ctrl-C."""
    ap = argparse.ArgumentParser(prog="taga-mj sweep",
                                 description="Run a parameter sweep of taga-mj walks.")
    ap.add_argument("file", metavar="SWEEP.toml",
                    help="[sweep] grid or random, [task] the WalkTask fields and scheme")
    ap.add_argument("--out", default=None, metavar="DIR", help="where the runs go (required "
                    "unless --check)")
    ap.add_argument("--check", action="store_true",
                    help="check the file (every key, the grid, the task) and stop: nothing runs "
                         "or is written")
    add_execution_args(ap)
    ap.add_argument("--resume", action="store_true", help="finish an interrupted sweep in DIR")
    ap.add_argument("--retry-errors", action="store_true",
                    help="with --resume, run again the points recorded as errors")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    try:
        if args.out is None and not args.check:
            raise ConfigError("--out DIR is required (or --check)")
        spec, task_fields = read_sweep_file(args.file)
        if task is None:
            task = WalkTask.from_table(task_fields, f"{args.file} [task]")
        sweep = Sweep.from_spec(spec, task.base() if isinstance(task, WalkTask) else None)
        if args.check:
            if hasattr(task, "check"):
                task.check(sweep.points)
            print(f"{args.file}: valid ({len(sweep.points)} points)")
            return 0
        writable_dir(args.out)
        t0 = time.perf_counter()
        summary = run_sweep(task, sweep, args.out, jobs=args.jobs, dask=args.dask,
                            resume=args.resume, retry_errors=args.retry_errors,
                            progress=not args.quiet)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except (ConfigError, ValueError) as e:
        print(f"taga-mj sweep: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"taga-mj sweep: {e}", file=sys.stderr)
        return 1
    print(f"sweep done: {summary['n_done']} runs ({summary['n_ok']} ok, {summary['n_error']} "
          f"errors) in {time.perf_counter() - t0:.1f} s; wrote {Path(args.out) / 'summary.csv'}")
    return 0


if __name__ == "__main__":
    # through the module's import name, so that pickled tasks and sweep.json name
    # taga_mj.studies.sweep.WalkTask, not __main__.WalkTask
    from taga_mj.studies.sweep import main as _main
    sys.exit(_main())
