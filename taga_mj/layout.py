"""Named layouts of the loop's packed arrays: each field a name, a shape and its columns.

The compiled loop writes its records into one float row per record, and keeps its
counters and clock in small int and float arrays, because numba passes plain arrays
cheaply. A :class:`Layout` names what each position holds, once: the loop's column
constants (``loop.R_Q`` ...) are generated from it, the writer fills the row by them, and
the reader (:meth:`Layout.read`) cuts the fields back out by name, so the three cannot
drift apart (the same idea as the parameters' field indices of
:mod:`taga_mj.config.packing`).
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np


class Layout:
    """Fields packed one after another along the last axis of an array.

    ``fields``: (name, shape) in order; a shape of ``()`` is one number. ``start[name]``,
    ``stop[name]`` and ``shape[name]`` say where each lies; ``width`` is the row's length.
    """

    def __init__(self, fields: Iterable[tuple[str, tuple[int, ...]]]):
        self.fields = tuple((name, tuple(shape)) for name, shape in fields)
        self.start: dict[str, int] = {}
        self.stop: dict[str, int] = {}
        self.shape: dict[str, tuple[int, ...]] = {}
        at = 0
        for name, shape in self.fields:
            if name in self.start:
                raise ValueError(f"field {name!r} twice in a layout")
            size = math.prod(shape)
            self.start[name], self.stop[name], self.shape[name] = at, at + size, shape
            at += size
        self.width = at

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.fields)

    def view(self, rows: np.ndarray, name: str) -> np.ndarray:
        """Field ``name`` of ``rows`` (..., width), shaped (..., *shape): a view where the
        rows allow it."""
        a, b = self.start[name], self.stop[name]
        return rows[..., a:b].reshape(rows.shape[:-1] + self.shape[name])

    def read(self, rows: np.ndarray, name: str) -> np.ndarray:
        """:meth:`view`, copied."""
        return np.array(self.view(rows, name), copy=True)

    def __repr__(self) -> str:
        return "Layout(" + ", ".join(f"{n}{list(s) if s else ''}" for n, s in self.fields) + ")"
