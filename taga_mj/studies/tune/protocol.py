"""Protocol objectives of the search (:mod:`taga_mj.studies.tune`, "Protocol objectives"):
``taga-mj tune initiation`` and ``taga-mj tune stop`` search the numbers of a protocol
of descending commands, not the model's parameters. The model is the setting's
configuration, unchanged; what is searched is how it is commanded.

Search space
    The protocol's named numbers in their box (:class:`taga_mj.studies.protocols.Box`:
    ``initiation``, :func:`taga_mj.studies.initiation.box`, ``--wide`` its wider upper
    ends; ``stop``, :data:`taga_mj.studies.stopping.BOX`, with ``--feet`` ``BOX_TRAIL``),
    as coordinates in the unit cube, bounded to [0, 1]. ``--start FILE`` gives the initial
    mean (a JSON dict of the numbers, or a search's record of its best: ``tune.json``, a
    ``search.json``); without it the box's centre.

Evaluation (:class:`InitiationTask`, :class:`StopTask`)
    One candidate is the protocol run from ``--spreads`` N spreads on the setting
    ``--setting`` (the family's ``SETTINGS``: scheme, step, configuration), seeded by
    ``--spread-seed``, the same for every candidate (common random numbers; spread 0 is
    the nominal protocol); with ``--resample`` drawn anew each generation (seed
    ``spread_seed + 1000 g``, no nominal), so that no fixed set of spreads is fitted.

    * ``initiation`` (:class:`taga_mj.studies.initiation.Spreading`): from quiet
      standing, each run ``--duration`` s (default 15); the standing posture's cog_ahead
      uniform in +-``--cog-spread`` m and every number x (1 + N(0, ``--time-spread``));
      ``--rest`` starts from the closed loop's rest, ``--lean-from nominal`` makes the
      lean an absolute target; ``--timing`` the numbers spread (``initiation.TIMINGS``:
      every time from t = 0, or the release and inputs from the rhythm's onset; ``both``,
      the odd spreads relative and the even ones absolute). The run score is
      :func:`taga_mj.studies.initiation.judge`'s (in [0, 3]: 2 + (1 - k / 15) for a run
      up at the end in the default's cycle k strides after the first toe-off, else a
      progress score below 1; ``--stride-goal G``: 3 within G strides); a spread
      *reaches* when it is in the cycle. The cycle is reached when the periods are within
      ``--stride-tolerance`` of its period (default 1 %, the check's); a search at a
      tighter one seeks a margin that the check's 1 % then has.
    * ``stop`` (:class:`taga_mj.studies.stopping.Spreads`): from the limit cycle, each run
      ``--duration`` s after the protocol's onset (default 13); the onset's phase uniform
      in +-``--phase-spread`` cycles and every other number x (1 + N(0,
      ``--time-spread``)). The run score is :func:`taga_mj.studies.stopping.judge`'s (2 +
      max(0, 1 - steps / 12) for a run that stands, below 2 otherwise; ``--tiebreak``
      adds up to 0.1 for standing sooner at rest with the feet closer); a spread
      *reaches* when it stands. ``--feet``: the box gains the trailing leg's last step
      (:data:`taga_mj.studies.stopping.BOX_TRAIL`; a ``--start`` without it starts with
      it off, ``TRAIL_OFF``), a standing run is scored by its steps and how far apart
      its feet stand, and a spread reaches when it ends with the feet together
      (``FEET_TOGETHER``, in at most ``FEET_MAX_STEPS`` steps).

Objective (lower is better)
    :attr:`~SpreadTask.top` (3; 3.1 for a stop with ``--tiebreak``) minus the mean over
    the spreads of the run score. A candidate whose nominal run falls early (the
    family's ``NOMINAL_CUTOFF``: within 3 s of the initiation's start, 2 s of the stop's
    onset; fixed spreads only) is not spread: every spread counts at its score. A
    candidate *walks* when every spread reaches; ``reached`` counts them. The best
    protocol is written as an experiment file (``best.toml``, ``taga-mj experiment
    best.toml``).

Check and experiment file (``--check PROTOCOL``, ``--toml PROTOCOL``)
    ``--check`` runs a protocol over ``--spreads`` spreads of ``--spread-seed`` (no
    nominal among them) and nominal on each of ``--settings`` (:func:`check`: the
    family's ``check``, writing ``OUT/check.json``); ``--toml`` writes a protocol as the
    experiment file ``OUT/NAME.toml`` on ``--setting`` (:func:`write_toml`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping, Sequence

import numpy as np

from ...errors import ConfigError
from ...files import write_text
from .. import initiation as I
from .. import stopping as St
from ..pool import Point
from ..protocols import Box, engine_rows, protocol_of
from .task import finite

#: A protocol run's length [s] by default (a stop's: after its onset), by objective.
PROTOCOL_DURATION = {"initiation": I.DURATION, "stop": St.RUN_AFTER}


@dataclass(frozen=True)
class SpreadTask:
    """One evaluation of a protocol objective (the module docstring): the protocol
    ``point.params`` over the spreads on ``setting``; picklable, so that it runs on the
    sweep's process pool (each worker makes its starts once). The families'
    :class:`InitiationTask` and :class:`StopTask` give the runs."""

    objective: str = ""
    setting: str = "coupled"
    spreads: int = 5
    spread_seed: int = 2026
    time_spread: float = 0.01
    resample: bool = False
    popsize: int = 8
    duration: float = 15.0

    #: the family's module; the history's columns after the objective (the first
    #: three the evaluation's, the others its nominal run's); a run record's keys; what a
    #: spread that does not reach misses
    family: ClassVar[Any] = None
    KEPT: ClassVar[tuple[str, ...]] = ()
    RUN_KEYS: ClassVar[tuple[str, ...]] = ()
    REACHES: ClassVar[str] = ""

    def __post_init__(self):
        o = self.objective
        if self.setting not in self.family.SETTINGS:
            raise ConfigError(f"tune {o} --setting: {self.setting!r}; allowed: "
                              f"{', '.join(self.family.SETTINGS)}")
        if isinstance(self.spreads, bool) or not isinstance(self.spreads, int) or not (
                1 <= self.spreads <= 100):
            raise ConfigError(f"tune --spreads: {self.spreads!r} must be an integer in 1..100")
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration)
                and 3.0 <= self.duration <= 120.0):
            raise ConfigError(f"tune --duration: {self.duration!r} must be 3..120 s for a "
                              "protocol (its outcome is judged over the run)")
        try:
            self.spreads_of(0)
        except ValueError as e:
            raise ConfigError(f"tune: {e}") from None

    @property
    def top(self) -> float:
        """The run score's upper end (the objective is it minus the mean score)."""
        return 3.0

    def names_of(self, p: Mapping[str, float]) -> tuple[str, ...]:
        """The numbers of the protocol ``p`` (a check's or an experiment file's)."""
        return self.family.NAMES

    @property
    def reaching(self) -> str:
        """What the spreads that reach do (the best's note)."""
        return "reach the cycle" if self.objective == "initiation" else "stand"

    def spreads_of(self, index: int):
        """The spreads of the evaluation ``index`` (its generation's, with ``resample``)."""
        if not self.resample:
            return self._spreads(self.spreads, self.spread_seed, True)
        return self._spreads(self.spreads, self.spread_seed + 1000 * (index // self.popsize),
                             False)

    def __call__(self, point: Point) -> dict[str, Any]:
        p = {k: float(point.params[k]) for k in self.names_of(point.params)}
        sp = self.spreads_of(point.index)
        runs = []
        for i in range(sp.n):
            j = self._run(sp, i, p)
            runs.append(j)
            if i == 0 and not self.resample and self._loser(j):
                break                   # a loser: its nominal falls early (the docstring)
        scores = [j["score"] for j in runs] + [runs[0]["score"]] * (sp.n - len(runs))
        reached = sum(self._reaches(j) for j in runs)
        first = runs[0]
        out = {"objective": self.top - float(np.mean(scores)),
               "mean_score": float(np.mean(scores)),
               "reached": int(reached), "n_spreads": sp.n, "walks": reached == sp.n,
               "misses": [] if reached == sp.n else [self.REACHES], "distance": None,
               **{k: first.get(k) for k in self.KEPT[3:]}, **self._reference_keys(),
               "runs": [{k: j.get(k) for k in self.RUN_KEYS} for j in runs]}
        return finite(out)

    def options(self) -> str:
        """This task's own options on the command line (:func:`command_of`)."""
        return (f" --duration {self.duration:g} --setting {self.setting} --spreads "
                f"{self.spreads} --spread-seed {self.spread_seed} --time-spread "
                f"{self.time_spread:g}" + (" --resample" if self.resample else ""))

    def write_best(self, path, best: Mapping[str, Any], command: str, n: int) -> None:
        """The best protocol as an experiment file, with where it came from."""
        note = (f"{command}\nThe best of {n} evaluations (taga_mj/studies/tune/protocol.py): "
                f"{best['id']}, generation {best['generation']}, objective "
                f"{best['objective']:.6g} ({self.top:g} - the mean run score); "
                f"{best.get('reached')} of {best.get('n_spreads')} spreads "
                f"{self.reaching}.")
        write_text(path, self.toml(dict(best["params"]), f"{self.objective}-tuned", note))


#: The timings of a search's spreads: initiation.TIMINGS, or "both" (alternating).
SEARCH_TIMINGS = (*I.TIMINGS, "both")

_REFS: dict = {}
_STARTS: dict = {}


@dataclass(frozen=True)
class InitiationTask(SpreadTask):
    """``tune initiation``: the protocol of :mod:`taga_mj.studies.initiation` from quiet
    standing (the module docstring)."""

    objective: str = "initiation"
    duration: float = I.DURATION
    time_spread: float = I.TIME_SPREAD
    cog_spread: float = I.COG_SPREAD
    lean_from: str = "own"
    rest: bool = False
    stride_goal: int = 0
    stride_tolerance: float = I.TOLERANCE
    timing: str = "absolute"

    family: ClassVar[Any] = I
    KEPT: ClassVar[tuple[str, ...]] = ("reached", "n_spreads", "mean_score", "status",
                                       "t_end", "strides_to_cycle", "t_first_toe_off")
    RUN_KEYS: ClassVar[tuple[str, ...]] = ("status", "t_end", "strides_to_cycle", "score")
    REACHES: ClassVar[str] = "reaches_cycle"
    RECORD_WHEN_SET: ClassVar[tuple[str, ...]] = ("timing",)

    def __post_init__(self):
        super().__post_init__()
        g = self.stride_goal
        if isinstance(g, bool) or not isinstance(g, int) or not 0 <= g <= 20:
            raise ConfigError(f"tune initiation --stride-goal: {g!r} must be an integer in "
                              "1..20 (0: none)")
        tol = self.stride_tolerance
        if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (
                0.001 <= tol <= 0.05):
            raise ConfigError(f"tune initiation --stride-tolerance: {tol!r} must be in "
                              "0.001..0.05 (the periods' relative distance from the cycle's)")
        if self.timing not in SEARCH_TIMINGS:
            raise ConfigError(f"tune initiation --timing: {self.timing!r}; allowed: "
                              f"{', '.join(SEARCH_TIMINGS)}")

    def timing_of(self, i: int) -> str:
        """The timing of spread ``i``: the task's, or with "both" relative for the odd
        spreads and absolute for the even ones (spread 0, the nominal, absolute)."""
        if self.timing != "both":
            return self.timing
        return "relative" if i % 2 else "absolute"

    @property
    def spreading(self) -> I.Spreading:
        return I.Spreading(cog_spread=self.cog_spread, time_spread=self.time_spread,
                           lean_from=self.lean_from, rest=self.rest)

    def _spreads(self, n: int, seed: int, nominal: bool) -> I.Spreads:
        return I.Spreads(n, seed, nominal=nominal, spreading=self.spreading)

    def reference(self) -> float:
        """The steady period of the setting's configuration (once per process)."""
        key = (self.objective, self.setting)
        if key not in _REFS:
            _, scheme, dt, config, _ = I.SETTINGS[self.setting]
            _REFS[key] = I.steady_period(config, scheme, dt)
        return _REFS[key]

    def start(self, c: float):
        """The standing start of the spread ``c`` (once per process for each)."""
        _, scheme, dt, config, cog0 = I.SETTINGS[self.setting]
        key = (self.setting, self.spreading, float(c))
        if key not in _STARTS:
            if len(_STARTS) > 64:
                _STARTS.clear()
            _STARTS[key] = self.spreading.start(scheme, cog0, float(c), dt, config)
        return _STARTS[key]

    def _run(self, sp: I.Spreads, i: int, p: dict[str, float]) -> dict:
        return I.run_one(self.start(sp.cog[i]), sp.apply_timed(i, p, self.timing_of(i)),
                         self.duration, self.reference(), record_dt=0.05,
                         stride_goal=self.stride_goal, tol=self.stride_tolerance)[1]

    def _loser(self, j: dict) -> bool:
        return j["status"] != "completed" and j["t_end"] < I.NOMINAL_CUTOFF

    def _reaches(self, j: dict) -> bool:
        return j.get("strides_to_cycle") is not None

    def _reference_keys(self) -> dict:
        return {"reference_period_s": self.reference()}

    def options(self) -> str:
        return (super().options() + f" --cog-spread {self.cog_spread:g} --lean-from "
                f"{self.lean_from}" + (" --rest" if self.rest else "")
                + (f" --stride-goal {self.stride_goal}" if self.stride_goal else "")
                + (f" --stride-tolerance {self.stride_tolerance:g}"
                   if self.stride_tolerance != I.TOLERANCE else "")
                + (f" --timing {self.timing}" if self.timing != "absolute" else ""))

    def toml(self, p: dict[str, float], name: str, note: str = "") -> str:
        """The protocol ``p`` as an experiment file from this task's start."""
        _, scheme, dt, config, cog0 = I.SETTINGS[self.setting]
        a0 = (I.rest_start(scheme, cog0, 0.0, dt, config)[3] if self.rest
              else I.set_angle(config, cog0))
        return I.experiment_toml(p, a0, name, note, settle=self.spreading.settle,
                                 rest=self.rest, config=config, cog_ahead=cog0,
                                 engine=engine_rows(scheme))

    def check(self, p: dict[str, float], n: int, seed: int, settings: Sequence[str],
              path: Path, say: Callable[[str], None], timing: str = "absolute") -> dict:
        return I.check(p, n, seed, tuple(settings), self.spreading, timing, path=path,
                       say=say)


@dataclass(frozen=True)
class StopTask(SpreadTask):
    """``tune stop``: the protocol of :mod:`taga_mj.studies.stopping` from the limit
    cycle (the module docstring); ``duration`` is each run's length after its onset."""

    objective: str = "stop"
    spreads: int = 4
    duration: float = St.RUN_AFTER
    time_spread: float = St.TIME_SPREAD
    phase_spread: float = St.PHASE_SPREAD
    tiebreak: bool = False
    feet: bool = False

    family: ClassVar[Any] = St
    KEPT: ClassVar[tuple[str, ...]] = ("reached", "n_spreads", "mean_score", "status",
                                       "t_end", "steps", "t_last_step", "t_rest")
    RUN_KEYS: ClassVar[tuple[str, ...]] = ("status", "t_end", "steps", "stands", "stance_m",
                                           "together", "score")
    REACHES: ClassVar[str] = "stands"
    RECORD_WHEN_SET: ClassVar[tuple[str, ...]] = ("feet",)

    def __post_init__(self):
        super().__post_init__()
        if self.feet and self.tiebreak:
            raise ConfigError("tune stop --feet --tiebreak: a stop is scored with one of them")

    @property
    def top(self) -> float:
        return 3.0 + (2 * St.TIEBREAK if self.tiebreak else 0.0)

    def names_of(self, p: Mapping[str, float]) -> tuple[str, ...]:
        return St.NAMES + St.TRAIL if self.feet or any(k in p for k in St.TRAIL) else St.NAMES

    @property
    def reaching(self) -> str:
        return "stand with the feet together" if self.feet else "stand"

    def _spreads(self, n: int, seed: int, nominal: bool) -> St.Spreads:
        return St.Spreads(n, seed, nominal=nominal, phase_spread=self.phase_spread,
                          time_spread=self.time_spread)

    def reference(self) -> St.LimitCycleStart:
        """The setting's limit-cycle start and its reference cycle (once per process)."""
        key = (self.objective, self.setting)
        if key not in _REFS:
            _, scheme, dt, config = St.SETTINGS[self.setting]
            _REFS[key] = St.limit_cycle_start(scheme, dt, config)
        return _REFS[key]

    def _run(self, sp: St.Spreads, i: int, p: dict[str, float]) -> dict:
        return St.run_one(self.reference(), sp.apply(i, p), self.duration,
                          tiebreak=self.tiebreak, feet=self.feet)[1]

    def _loser(self, j: dict) -> bool:
        return j["status"] != "completed" and j["t_end"] - j["t0"] < St.NOMINAL_CUTOFF

    def _reaches(self, j: dict) -> bool:
        return bool(j.get("together" if self.feet else "stands"))

    def _reference_keys(self) -> dict:
        ref = self.reference()
        return {"t_hs": ref.t_hs, "reference_period_s": ref.period}

    def options(self) -> str:
        return (super().options() + f" --phase-spread {self.phase_spread:g}"
                + (" --tiebreak" if self.tiebreak else "") + (" --feet" if self.feet else ""))

    def toml(self, p: dict[str, float], name: str, note: str = "") -> str:
        """The protocol ``p`` as an experiment file on this task's setting."""
        return St.experiment_toml(p, self.reference(), name, note, setting=self.setting)

    def check(self, p: dict[str, float], n: int, seed: int, settings: Sequence[str],
              path: Path, say: Callable[[str], None], without: str = "") -> dict:
        return St.check(St.without(p, without), n, seed, tuple(settings),
                        phase_spread=self.phase_spread, time_spread=self.time_spread,
                        path=path, say=say)


#: The protocol objectives and their tasks.
PROTOCOL_TASKS = {"initiation": InitiationTask, "stop": StopTask}
PROTOCOL_OBJECTIVES = tuple(PROTOCOL_TASKS)


def protocol_task(objective: str, **options) -> SpreadTask:
    """The task of ``objective`` with ``options`` (its fields), refused naming a field
    the objective does not have."""
    cls = PROTOCOL_TASKS[objective]
    try:
        return cls(**options)
    except TypeError as e:
        raise ConfigError(f"tune {objective}: {e}") from None


def box_of(objective: str, wide: bool = False, feet: bool = False) -> Box:
    """The protocol's box (``wide``: the initiation's wider one; ``feet``: the stop's with
    the trailing step)."""
    if objective == "initiation":
        return I.box(wide)
    if wide:
        raise ConfigError(f"tune {objective} --wide: only the initiation has a wider box")
    return St.BOX_TRAIL if feet else St.BOX


def protocol_start(space: Box, start: str | None) -> np.ndarray:
    """The initial mean: the box's centre, or the protocol of ``start`` (a JSON file or
    text: a dict of the numbers, a search's record of its best)."""
    if start is None:
        return np.full(space.n, 0.5)
    p = read_protocol(start, "--start")
    if space is St.BOX_TRAIL and not any(k in p for k in St.TRAIL):
        p = {**p, **St.TRAIL_OFF}           # a stop without the step: the step off
    return space.coordinates(p)


def read_protocol(source: str, option: str) -> dict[str, float]:
    """The protocol of a JSON file or text (:func:`taga_mj.studies.protocols.protocol_of`),
    refused naming ``option``."""
    try:
        return protocol_of(source)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(f"tune {option} {source}: not a protocol ({e})") from None


def _complete(task: SpreadTask, p: Mapping[str, float], option: str) -> dict[str, float]:
    names = task.names_of(p)
    missing = [k for k in names if k not in p]
    if missing:
        raise ConfigError(f"tune {task.objective} {option}: the protocol has no "
                          f"{missing[0]} (its numbers: {', '.join(names)})")
    return {k: float(p[k]) for k in names}


def check(task: SpreadTask, source: str, out: Path, settings: Sequence[str],
          say: Callable[[str], None], **extra) -> dict:
    """``--check``: the protocol of ``source`` over the task's spreads (``spreads``,
    ``spread_seed``, no nominal among them) on each of ``settings``; writes
    ``out/check.json``."""
    bad = [s for s in settings if s not in task.family.SETTINGS]
    if bad or not settings:
        raise ConfigError(f"tune {task.objective} --settings: {bad[0] if bad else '(none)'!r}; "
                          f"allowed, comma-separated: {', '.join(task.family.SETTINGS)}")
    p = _complete(task, read_protocol(source, "--check"), "--check")
    try:
        return task.check(p, task.spreads, task.spread_seed, settings, out / "check.json",
                          say, **extra)
    except ValueError as e:
        raise ConfigError(f"tune {task.objective}: {e}") from None


def write_toml(task: SpreadTask, source: str, out: Path, name: str, note: str = "") -> Path:
    """``--toml``: the protocol of ``source`` as the experiment file ``out/NAME.toml``
    (named ``name``, ``note`` its head comment) on the task's setting."""
    p = _complete(task, read_protocol(source, "--toml"), "--toml")
    path = out / f"{name}.toml"
    write_text(path, task.toml(p, name, note))
    return path
