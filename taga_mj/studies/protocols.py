"""A protocol's search space: its named numbers in a box, searched in the unit cube.

A protocol of descending commands (the start from standing of
:mod:`taga_mj.studies.initiation`, the stop of :mod:`taga_mj.studies.stopping`) is a
few named numbers, each between its low and high end (:class:`Box`). Its search
(``taga-mj tune initiation``, ``taga-mj tune stop``: :mod:`taga_mj.studies.tune`, the
one CMA-ES driver of the model's parameters and of the protocols) moves a point x of
the unit cube, x = (v - low) / (high - low), bounded to [0, 1]; :func:`protocol_of`
reads a protocol back from a file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError


@dataclass(frozen=True)
class Box:
    """The protocol's named numbers (``keys``) and their ranges [``lo``, ``hi``]; a point
    x is in the unit cube (the search's coordinates, as
    :class:`taga_mj.studies.tune.space.SearchSpace`'s are log-factors)."""

    keys: tuple[str, ...]
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    #: the coordinates' half-range (sigma0's upper bound): the unit cube
    bound: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "keys", tuple(self.keys))
        object.__setattr__(self, "lo", tuple(float(v) for v in self.lo))
        object.__setattr__(self, "hi", tuple(float(v) for v in self.hi))
        if not len(self.keys) == len(self.lo) == len(self.hi):
            raise ValueError(f"a box of {len(self.keys)} names has {len(self.lo)} low and "
                             f"{len(self.hi)} high ends")
        bad = [k for k, a, b in zip(self.keys, self.lo, self.hi) if not a < b]
        if bad:
            raise ValueError(f"the box's {bad[0]}: its low end must be below its high end")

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
        """cma's ``bounds`` option: the unit cube."""
        return [0.0, 1.0]

    def values(self, x: Sequence[float]) -> dict[str, float]:
        """The protocol at x (the unit cube; clipped to it)."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,):
            raise ValueError(f"x has shape {x.shape}, the protocol {self.n} numbers")
        lo, hi = np.array(self.lo), np.array(self.hi)
        return dict(zip(self.keys, (lo + np.clip(x, 0, 1) * (hi - lo)).tolist()))

    def coordinates(self, values: Mapping[str, float]) -> np.ndarray:
        """The unit-cube point of the protocol ``values`` (beyond the cube when a number
        lies beyond its range)."""
        missing = [k for k in self.keys if k not in values]
        if missing:
            raise ConfigError(f"tune --start: the protocol has no {missing[0]}")
        lo, hi = np.array(self.lo), np.array(self.hi)
        return (np.array([float(values[k]) for k in self.keys]) - lo) / (hi - lo)

    def settings(self) -> dict[str, Any]:
        """What identifies the box in a search's settings."""
        return {"keys": list(self.keys), "lo": list(self.lo), "hi": list(self.hi)}

    def describe(self) -> str:
        return f"the protocol's {self.n} numbers ({', '.join(self.keys)})"


def protocol_of(path_or_json: str) -> dict[str, float]:
    """A protocol from a JSON file or text: a dict of its numbers, a check's record of it
    (its ``protocol``), or a search's (a ``best`` with its ``protocol``, or with its
    ``params`` as ``tune.json`` holds it)."""
    text = path_or_json.strip()
    d = json.loads(text if text.startswith("{") else Path(text).read_text())
    if isinstance(d.get("protocol"), dict):
        return dict(d["protocol"])
    if "best" in d:
        b = d["best"]
        return dict(b["protocol"] if "protocol" in b else b["params"])
    return dict(d)


def engine_rows(scheme) -> str:
    """An experiment file's ``[engine]`` rows for a protocol setting's ``scheme``
    (a :class:`taga_mj.sim.engines.factory.Scheme`): MuJoCo's own contact, native
    ``mj_step``; none for eq. 11's contact (the experiment's own scheme)."""
    return '[engine]\nmode = "native"\ncontact = "mujoco"\n' if scheme.contact == "mujoco" else ""
