"""Protocol objectives of the search (:mod:`taga_mj.studies.tune`, "Protocol objectives"):
``taga-mj tune initiation`` searches the numbers of a protocol of descending
commands, not the model's parameters. The model is the configuration's (default:
``default``), unchanged; what is searched is how it is commanded.

Search space (:class:`ProtocolSpace`)
    The protocol's named numbers (``initiation``: :data:`taga_mj.studies.initiation.NAMES`)
    in their box (:func:`taga_mj.studies.initiation.box`, ``--wide`` its wider upper
    ends), as coordinates in the unit cube: x = (v - low) / (high - low), bounded to
    [0, 1]. ``--start FILE`` gives the initial mean (a JSON dict of the numbers, or a
    ``search.json`` / ``history.json`` best); without it the box's centre.

Evaluation (:class:`ProtocolTask`)
    One candidate is the protocol run from ``--spreads`` N standing starts on the setting
    ``--setting`` (:data:`taga_mj.studies.initiation.SETTINGS`: scheme, step,
    configuration), each ``--duration`` s (default 15). The spreads
    (:class:`taga_mj.studies.initiation.Spreading`): the standing posture's cog_ahead
    uniform in +-``--cog-spread`` m and every number x (1 + N(0, ``--time-spread``)),
    seeded by ``--spread-seed``, the same for every candidate (common random numbers;
    spread 0 is the nominal protocol); with ``--resample`` drawn anew each generation
    (seed ``spread_seed + 1000 g``, no nominal), so that no fixed set of spreads is
    fitted. ``--rest`` starts from the closed loop's rest, ``--lean-from nominal`` makes
    the lean an absolute target.

Objective (lower is better)
    3 minus the mean over the spreads of the run score of
    :func:`taga_mj.studies.initiation.judge` (in [0, 3]: 2 + (1 - k / 15) for a run up at
    the end in the default's cycle k strides after the first toe-off, else a progress
    score below 1). A candidate whose nominal run falls within :data:`NOMINAL_CUTOFF` s
    is not spread (fixed spreads only): every spread counts at its score. A candidate
    *walks* when every spread reaches the cycle; ``reached`` counts them. The best protocol is written as an experiment file (``best.toml``,
    ``taga-mj experiment best.toml``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ...errors import ConfigError
from ...files import write_text
from .. import initiation as I
from ..pool import Point
from ..protocols import Box, protocol_of
from .task import finite

#: The protocol objectives, and their families' modules.
PROTOCOL_OBJECTIVES = ("initiation",)
#: What a protocol evaluation keeps (the history's columns, after the objective).
PROTOCOL_KEPT = ("reached", "n_spreads", "mean_score", "status", "t_end",
                 "strides_to_cycle", "t_first_toe_off")
#: A protocol run's length [s] by default.
PROTOCOL_DURATION = I.DURATION
#: A candidate whose nominal run (spread 0, fixed spreads only) falls within this many
#: seconds is not spread: every spread counts at the nominal's score (it saves the runs
#: of a loser; as scripts/initiation_robust.py).
NOMINAL_CUTOFF = 3.0


@dataclass(frozen=True)
class ProtocolSpace:
    """The protocol's numbers (``keys``) in the box [``lo``, ``hi``]; a point x is in
    the unit cube (the module docstring)."""

    keys: tuple[str, ...]
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    #: the coordinates' half-range (sigma0's upper bound): the unit cube
    bound: float = 1.0

    @classmethod
    def of(cls, objective: str, wide: bool = False) -> "ProtocolSpace":
        b = I.box(wide)
        return cls(tuple(b.names), tuple(map(float, b.lo)), tuple(map(float, b.hi)))

    @property
    def box(self):
        return Box(self.keys, np.array(self.lo), np.array(self.hi))

    @property
    def n(self) -> int:
        return len(self.keys)

    @property
    def published(self) -> tuple[float, ...]:
        """No published values: a protocol is not in the paper (the history lists the
        box's low ends here)."""
        return self.lo

    @property
    def lower(self) -> np.ndarray:
        return np.zeros(self.n)

    @property
    def upper(self) -> np.ndarray:
        return np.ones(self.n)

    def cma_bounds(self) -> list:
        return [0.0, 1.0]

    def values(self, x: Sequence[float]) -> dict[str, float]:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,):
            raise ValueError(f"x has shape {x.shape}, the protocol {self.n} numbers")
        return self.box.params(x)

    def coordinates(self, values: Mapping[str, float]) -> np.ndarray:
        missing = [k for k in self.keys if k not in values]
        if missing:
            raise ConfigError(f"tune --start: the protocol has no {missing[0]}")
        return self.box.x_of(values)

    def settings(self) -> dict[str, Any]:
        """What identifies the space in a search's settings."""
        return {"keys": list(self.keys), "lo": list(self.lo), "hi": list(self.hi)}

    def describe(self) -> str:
        return f"the protocol's {self.n} numbers ({', '.join(self.keys)})"


@dataclass(frozen=True)
class ProtocolTask:
    """One evaluation of a protocol objective (the module docstring): the protocol
    ``point.params`` over the spreads on ``setting``; picklable, so that it runs on the
    sweep's process pool (each worker makes its standing starts once)."""

    objective: str = "initiation"
    setting: str = "coupled"
    spreads: int = 5
    spread_seed: int = 2026
    cog_spread: float = I.COG_SPREAD
    time_spread: float = I.TIME_SPREAD
    lean_from: str = "own"
    rest: bool = False
    resample: bool = False
    popsize: int = 8
    duration: float = PROTOCOL_DURATION

    def __post_init__(self):
        if self.objective not in PROTOCOL_OBJECTIVES:
            raise ConfigError(f"tune: {self.objective!r} is not a protocol objective "
                              f"({', '.join(PROTOCOL_OBJECTIVES)})")
        if self.setting not in I.SETTINGS:
            raise ConfigError(f"tune --setting: {self.setting!r}; allowed: "
                              f"{', '.join(I.SETTINGS)}")
        if isinstance(self.spreads, bool) or not isinstance(self.spreads, int) or not (
                1 <= self.spreads <= 100):
            raise ConfigError(f"tune --spreads: {self.spreads!r} must be an integer in 1..100")
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration)
                and 3.0 <= self.duration <= 120.0):
            raise ConfigError(f"tune --duration: {self.duration!r} must be 3..120 s for a "
                              "protocol (its cycle is judged over the run)")
        try:
            self.spreading
        except ValueError as e:
            raise ConfigError(f"tune: {e}") from None

    @property
    def spreading(self) -> I.Spreading:
        return I.Spreading(cog_spread=self.cog_spread, time_spread=self.time_spread,
                           lean_from=self.lean_from, rest=self.rest)

    def spreads_of(self, index: int) -> I.Spreads:
        """The spreads of the evaluation ``index`` (its generation's, with ``resample``)."""
        if not self.resample:
            return I.Spreads(self.spreads, self.spread_seed, spreading=self.spreading)
        g = index // self.popsize
        return I.Spreads(self.spreads, self.spread_seed + 1000 * g, nominal=False,
                         spreading=self.spreading)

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

    def __call__(self, point: Point) -> dict[str, Any]:
        p = {k: float(point.params[k]) for k in I.NAMES}
        ref = self.reference()
        sp = self.spreads_of(point.index)
        runs = []
        for i in range(sp.n):
            _, j = I.run_one(self.start(sp.cog[i]), sp.apply(i, p), self.duration, ref,
                             record_dt=0.05)
            runs.append(j)
            if (i == 0 and not self.resample and j["status"] != "completed"
                    and j["t_end"] < NOMINAL_CUTOFF):
                break                   # a loser: its nominal falls early (the docstring)
        scores = [j["score"] for j in runs] + [runs[0]["score"]] * (sp.n - len(runs))
        reached = sum(j.get("strides_to_cycle") is not None for j in runs)
        first = runs[0]
        out = {"objective": 3.0 - float(np.mean(scores)), "mean_score": float(np.mean(scores)),
               "reached": int(reached), "n_spreads": sp.n, "walks": reached == sp.n,
               "misses": [] if reached == sp.n else ["reaches_cycle"], "distance": None,
               "status": first["status"], "t_end": first["t_end"],
               "strides_to_cycle": first.get("strides_to_cycle"),
               "t_first_toe_off": first.get("t_first_toe_off"),
               "reference_period_s": ref,
               "runs": [{k: j.get(k) for k in ("status", "t_end", "strides_to_cycle", "score")}
                        for j in runs]}
        return finite(out)

    def write_best(self, path, best: Mapping[str, Any], command: str, n: int) -> None:
        """The best protocol as an experiment file, with where it came from."""
        _, _, _, config, cog0 = I.SETTINGS[self.setting]
        note = (f"{command}\nThe best of {n} evaluations (taga_mj/studies/tune/protocol.py): "
                f"{best['id']}, generation {best['generation']}, objective "
                f"{best['objective']:.6g} (3 - the mean run score); "
                f"{best.get('reached')} of {best.get('n_spreads')} spreads reach the cycle.")
        _, scheme, dt, _, _ = I.SETTINGS[self.setting]
        a0 = (I.rest_start(scheme, cog0, 0.0, dt, config)[3] if self.rest
              else I.set_angle(config, cog0))
        text = I.experiment_toml(dict(best["params"]), a0,
                                 f"{self.objective}-tuned", note, settle=self.spreading.settle,
                                 rest=self.rest)
        if config != "default":
            text = text.replace('config = "default"', f'config = "{config}"', 1)
        if cog0:
            text = text.replace("[start]\n", f"[start]\ncog_ahead = {cog0!r}\n", 1)
        write_text(path, text)


_REFS: dict = {}
_STARTS: dict = {}


def protocol_start(space: ProtocolSpace, start: str | None) -> np.ndarray:
    """The initial mean: the box's centre, or the protocol of ``start`` (a JSON file or
    text: a dict of the numbers, a search.json's best)."""
    if start is None:
        return np.full(space.n, 0.5)
    try:
        p = protocol_of(start)
    except (OSError, ValueError) as e:
        raise ConfigError(f"tune --start {start}: not a protocol ({e})") from None
    return space.coordinates(p)
