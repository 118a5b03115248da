"""Perturbations as data: what the loop applies, and when.

A :class:`Schedule` is a small frozen record of frozen records; the loop
(:mod:`taga_mj.sim.loop`) reads it as arrays (:func:`compile_schedule`), so a
perturbation costs no Python call per step and an experiment is a file of
numbers. Every entry is checked when the schedule is compiled: a bad value names
the entry and the allowed range.

* :class:`Pulse`: an external force (F_x, F_y) [N] at a segment's centre of mass
  and a clockwise torque M [N m] (the paper's sign of theta), on over
  t_on <= t < t_off. On MuJoCo it is ``xfrc_applied``; on the reference engine a
  term of eq. 10.
* ``u0``: a time course of the tonic input u0 of eq. 8, rows (t, u0),
  piecewise-linear, held before the first and after the last row.
* :class:`PeriodicInput`: amplitude sin(2 pi f t + phase) added to the input of
  the named neurons (eq. 8's Q_i + S_i), over t_on <= t < t_off.
* :class:`ParameterChange`: ``"group.name" = value`` from time t on (any field of
  :data:`taga_mj.config.packing.PACKED_GROUPS`; the derived w0, tau, tau' and C are
  recomputed), at the first step that starts at or after t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.body import segments as B
from . import loop
from ..model.neural.rhythm import NEURONS
from ..errors import ConfigError
from ..config.packing import packed_index, packed_value


@dataclass(frozen=True)
class Pulse:
    """Force (fx, fy) [N] and clockwise torque [N m] on ``segment`` over [t_on, t_off)."""

    segment: str
    t_on: float
    t_off: float
    fx: float = 0.0
    fy: float = 0.0
    torque: float = 0.0

    @property
    def impulse(self) -> tuple[float, float]:
        """(J_x, J_y) [N s]."""
        d = self.t_off - self.t_on
        return self.fx * d, self.fy * d


@dataclass(frozen=True)
class PeriodicInput:
    """amplitude sin(2 pi frequency t + phase) added to each of ``neurons``' input."""

    neurons: tuple[str, ...]
    amplitude: float
    frequency: float
    phase: float = 0.0
    t_on: float = 0.0
    t_off: float = math.inf


@dataclass(frozen=True)
class ParameterChange:
    """``key`` ("group.name") set to ``value`` from time ``t`` on."""

    t: float
    key: str
    value: Any


@dataclass(frozen=True)
class Schedule:
    """Everything applied to a run besides its configuration (see the module notes)."""

    pulses: tuple[Pulse, ...] = ()
    u0: tuple[tuple[float, float], ...] = ()
    periodic: tuple[PeriodicInput, ...] = ()
    changes: tuple[ParameterChange, ...] = ()

    @property
    def empty(self) -> bool:
        return not (self.pulses or self.u0 or self.periodic or self.changes)


def _finite(where: str, **values: float) -> None:
    for k, v in values.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
            raise ConfigError(f"{where}: {k} = {v!r} must be a number")


def compile_schedule(s: Schedule) -> loop.Schedule:
    """The arrays of :class:`taga_mj.sim.loop.Schedule` for ``s`` (checked)."""
    pulses = np.zeros((len(s.pulses), 6))
    for i, p in enumerate(s.pulses):
        where = f"pulse {i + 1}"
        if p.segment not in B.SEGMENTS:
            raise ConfigError(f"{where}: segment {p.segment!r}; choose one of "
                              f"{', '.join(B.SEGMENTS)}")
        _finite(where, t_on=p.t_on, t_off=p.t_off, fx=p.fx, fy=p.fy, torque=p.torque)
        if not p.t_off > p.t_on:
            raise ConfigError(f"{where}: t_off ({p.t_off:g}) must be after t_on ({p.t_on:g})")
        pulses[i, [loop.PULSE_SEGMENT, loop.PULSE_ON, loop.PULSE_OFF, loop.PULSE_FX,
                   loop.PULSE_FY, loop.PULSE_M]] = (B.SEGMENTS.index(p.segment), p.t_on,
                                                    p.t_off, p.fx, p.fy, p.torque)
    u0 = np.array(s.u0, dtype=float).reshape(-1, 2)
    if len(u0):
        if not np.isfinite(u0).all():
            raise ConfigError("u0 time course: every (t, u0) must be finite")
        if np.any(np.diff(u0[:, 0]) <= 0):
            raise ConfigError("u0 time course: times must increase strictly")
    rows = []
    for i, p in enumerate(s.periodic):
        where = f"periodic input {i + 1}"
        _finite(where, amplitude=p.amplitude, frequency=p.frequency, phase=p.phase, t_on=p.t_on)
        if p.frequency < 0:
            raise ConfigError(f"{where}: frequency {p.frequency:g} must be >= 0 Hz")
        for n in p.neurons:
            if n not in NEURONS:
                raise ConfigError(f"{where}: neuron {n!r}; choose from {', '.join(NEURONS)}")
            row = np.empty(6)
            row[[loop.PERIODIC_NEURON, loop.PERIODIC_AMPLITUDE, loop.PERIODIC_FREQUENCY,
                 loop.PERIODIC_PHASE, loop.PERIODIC_ON, loop.PERIODIC_OFF]] = (
                NEURONS.index(n), p.amplitude, p.frequency, p.phase, p.t_on, p.t_off)
            rows.append(row)
    periodic = np.array(rows, dtype=float).reshape(-1, 6)
    ch = []
    for i, c in enumerate(sorted(s.changes, key=lambda c: c.t)):
        _finite(f"parameter change {c.key}", t=c.t)
        row = np.empty(3)
        row[[loop.CHANGE_T, loop.CHANGE_INDEX, loop.CHANGE_VALUE]] = (
            c.t, packed_index(c.key), packed_value(c.key, c.value))
        ch.append(row)
    changes = np.array(ch, dtype=float).reshape(-1, 3)
    return loop.Schedule(pulses=pulses, u0=u0, periodic=periodic, changes=changes)


def impulse_pulse(segment: str, t_on: float, impulse: tuple[float, float],
                  duration: float = 0.1) -> Pulse:
    """A pulse of ``duration`` carrying the impulse (J_x, J_y) [N s]."""
    return Pulse(segment, t_on, t_on + duration, impulse[0] / duration, impulse[1] / duration)

