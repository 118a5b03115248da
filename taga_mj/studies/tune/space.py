"""The search space (:mod:`taga_mj.studies.tune`, "Search space"): the searched
values named by ``--groups`` (the paper's lists, configuration groups, single values),
their published values, and a point of the space as coordinates on them: log-factors,
or linear steps for the values of :data:`RANGES` (the extensions, whose published 0 no
factor moves)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ...config.params import (GROUPS, Config, ConnectionParams, ImpedanceParams,
                              OscillatorParams, RhythmicParams, SensoryParams, apply_overrides,
                              paper_config)
from ...errors import ConfigError
from .objectives import FAIL

#: What ``--groups`` searches by default: the paper's lists (d) and (e).
DEFAULT_GROUPS = "d,e"
#: Bound on every log-factor: factors from 1/3 to 3 of the published value.
BOUND = math.log(3.0)

#: The values searched linearly, with the range [low, high] searched: the extensions
#: (:class:`taga_mj.config.params.ExtensionParams`, not in Taga 1995), whose
#: published value is 0 (off) or a set angle. A coordinate x moves such a value by
#: x (high - low) / (2 BOUND) from the published one (:meth:`SearchSpace.values`), so
#: that the whole range spans 2 BOUND, as factors 1/3 .. 3 do for a log-factor; x is
#: bounded to the range. The ranges are stated, not fitted: gains up to a few times the
#: ones that change the gait by hand (ext. 1 at k 20 N m/rad lifts the swing ankle 12
#: deg), set angles over the human range of the joint in that phase, the heel pad to 2 cm.
RANGES: dict[str, tuple[float, float]] = {
    "extensions.k_swing_ankle": (0.0, 100.0),      # [N m/rad]
    "extensions.b_swing_ankle": (0.0, 10.0),       # [N m s/rad]
    "extensions.swing_ankle_angle": (0.40, 0.90),  # [rad] published 0.576 (0 deg clinical)
    "extensions.k_swing_hip": (0.0, 200.0),
    "extensions.b_swing_hip": (0.0, 20.0),
    "extensions.swing_hip_angle": (-0.2, 0.8),     # [rad] hip flexion
    "extensions.k_stance_knee": (0.0, 500.0),
    "extensions.b_stance_knee": (0.0, 50.0),
    "extensions.stance_knee_angle": (-0.6, 0.0),   # [rad] knee flexion negative
    "extensions.heel_pad_depth": (0.0, 0.02),      # [m]
}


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
    """Why ``key`` cannot be searched (by a log-factor, or linearly over its
    :data:`RANGES` entry), or None."""
    group, name = key.split(".")
    if _field(group, name).metadata["kind"] != "real":
        return "it is a choice, not a number"
    if published(key) == 0 and key not in RANGES:
        return "its published value is 0, which no factor moves (and it has no search range)"
    return None


def _scale(key: str, bound: float) -> float | None:
    """The linear step of ``key``'s coordinate (value per unit of x), or None for a
    log-factor."""
    if key not in RANGES:
        return None
    lo, hi = RANGES[key]
    return (hi - lo) / (2.0 * bound)


def coordinates(params: Mapping[str, float], bound: float = BOUND) -> np.ndarray:
    """The coordinates of every value in ``params`` (``{key: value}``) against the
    published values: log(value / published), or (value - published) / step for a key of
    :data:`RANGES` (:class:`SearchSpace`)."""
    out = []
    for k, v in params.items():
        p, s = float(published(k)), _scale(k, bound)
        if s is None and p == 0:
            raise ConfigError(f"{k} = {v!r}: no log-factor on the published 0 reaches it "
                              "(and it has no search range)")
        if s is None and not float(v) / p > 0:
            raise ConfigError(f"{k} = {v!r} has not the sign of the published {p:g}; a "
                              "log-factor cannot reach it")
        out.append((float(v) - p) / s if s is not None else math.log(float(v) / p))
    return np.array(out)


def _keys_of(name: str) -> list[str]:
    if name in PAPER_LISTS:
        group, fields = PAPER_LISTS[name]
        return [f"{group}.{f}" for f in fields]
    if name in GROUPS:
        keys = [f"{name}.{f.name}" for f in dataclasses.fields(getattr(paper_config(), name))]
        keys = [k for k in keys if _searchable(k) is None]
        if not keys:
            raise ConfigError(f"tune --groups: group {name!r} has no value a log-factor can "
                              "search (only choices and zeros without a search range)")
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
    a point of the space is x, (n,), the coordinates on the published values: the
    log-factor log(v / published) in [-bound, bound], or for a key of :data:`RANGES`
    the linear step (v - published) / step with step = (high - low) / (2 bound),
    bounded so that v stays in [low, high] (:attr:`lower`, :attr:`upper`)."""

    keys: tuple[str, ...]
    published: tuple[float, ...]
    bound: float = BOUND

    @classmethod
    def parse(cls, groups: str | Sequence[str] = DEFAULT_GROUPS, *,
              bound: float = BOUND) -> "SearchSpace":
        """The space of ``groups`` ("d,e" or a list; the package docstring, "Search space").
        ConfigError names a name that is not a group or a searchable value."""
        names = groups.split(",") if isinstance(groups, str) else list(groups)
        names = [n.strip() for n in names if n.strip()]
        if not names:
            raise ConfigError("tune --groups: give at least one group (e.g. d,e)")
        keys = list(dict.fromkeys(k for n in names for k in _keys_of(n)))
        space = cls(tuple(keys), tuple(float(published(k)) for k in keys), bound)
        if float(np.sum(np.maximum(space.lower ** 2, space.upper ** 2))) >= FAIL:
            raise ConfigError(f"tune --groups: {len(keys)} values are too many (the distance "
                              f"could reach {FAIL:g}, where the penalty starts)")
        return space

    @property
    def n(self) -> int:
        return len(self.keys)

    @property
    def linear(self) -> tuple[str, ...]:
        """The keys searched linearly (:data:`RANGES`)."""
        return tuple(k for k in self.keys if k in RANGES)

    @property
    def lower(self) -> np.ndarray:
        """The lower bound of each coordinate: -bound, or a range's low end."""
        return np.array([-self.bound if _scale(k, self.bound) is None
                         else (RANGES[k][0] - p) / _scale(k, self.bound)
                         for k, p in zip(self.keys, self.published)])

    @property
    def upper(self) -> np.ndarray:
        """The upper bound of each coordinate: bound, or a range's high end."""
        return np.array([self.bound if _scale(k, self.bound) is None
                         else (RANGES[k][1] - p) / _scale(k, self.bound)
                         for k, p in zip(self.keys, self.published)])

    def cma_bounds(self) -> list:
        """cma's ``bounds`` option: [-bound, bound], or each coordinate's own bounds when
        a key is searched linearly."""
        if not self.linear:
            return [-self.bound, self.bound]
        return [self.lower.tolist(), self.upper.tolist()]

    def values(self, x: Sequence[float]) -> dict[str, float]:
        """``{key: published * exp(x_k)}`` (``published + step x_k`` for a key of
        :data:`RANGES`): the configuration overrides of x."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,):
            raise ValueError(f"x has shape {x.shape}, the space {self.n} values")
        out = {}
        for k, p, xi in zip(self.keys, self.published, x):
            s = _scale(k, self.bound)
            out[k] = float(p * math.exp(xi)) if s is None else float(p + s * xi)
        return out

    def coordinates(self, values: Mapping[str, float]) -> np.ndarray:
        """x, (n,), of the values of every key (a mapping ``{key: value}``;
        :func:`coordinates`)."""
        missing = [k for k in self.keys if k not in values]
        if missing:
            raise ConfigError(f"no value for {missing[0]}")
        return coordinates({k: values[k] for k in self.keys}, self.bound)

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


def changed_values(cfg: Config) -> dict[str, float]:
    """The numeric values of the model in ``cfg`` that differ from the published ones (the
    numerics, ``sim``, and MuJoCo's own contact, ``mujoco_contact``, are not the paper's
    model: left out)."""
    paper = paper_config()
    out = {}
    for g in GROUPS:
        if g in ("sim", "mujoco_contact"):
            continue
        for f in dataclasses.fields(getattr(cfg, g)):
            v, p = getattr(getattr(cfg, g), f.name), getattr(getattr(paper, g), f.name)
            if f.metadata["kind"] == "real" and v != p:
                out[f"{g}.{f.name}"] = float(v)
    return out
