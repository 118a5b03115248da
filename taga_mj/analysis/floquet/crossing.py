"""Locating a crossing inside its integration step (:mod:`taga_mj.analysis.floquet`,
"The return map" and "Located switches"): the stride stepped to the next right heel
strike, every touchdown and every foot's unloading located and the step grid restarted
there, the state interpolated to the root."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from .. import gait
from ..gait import CONTACT_SIDE, FEET
from ...model.body import segments as B
from ...model.body.ground import ContactLatch
from ...model.functions import RAMP_WIDTH
from ...sim import loop
from ...sim.state import SimState
from .section import HEEL_R, TOE_R, SectionError, point_height


#: How far back before a foot's lift-off its unloading is looked for [steps].
UNLOAD_STEPS = 80


@dataclass(frozen=True)
class Crossing:
    """A touchdown (the right heel strike, for the section) located within its step.

    Attributes:
      state: the interpolated state there, the touching point still free; its ``t`` is
        off the step grid.
      point: the touching point (its index in CONTACTS).
      fraction: where in the step, a in [0, 1].
    """

    state: SimState
    point: int
    fraction: float


def find_crossing(runner, st: SimState, *, t_min: float = 0.2, t_max: float = 3.0,
                  chunk: int = 200, located: bool = True, log: list | None = None) -> Crossing:
    """Step ``st`` (in place, through ``runner``, a :class:`taga_mj.sim.simulate.Runner`)
    to the next right heel strike at least ``t_min`` s later and return it.

    A strike is the heel-first strike of :func:`taga_mj.analysis.gait.foot_events` on the loop's
    latch events with the toe still free: a step after which the right heel is latched
    and the right toe free, both having been free before it (the foot airborne); it is
    located within that step (:func:`interpolate_touchdown`). Steps in chunks of
    ``chunk`` steps, reading the latch events; a chunk with an event to locate is
    re-stepped from its start to the step before it (the loop is deterministic; a chunk
    keeps no intermediate states). ``located``: every touchdown and every foot's
    unloading inside the stride is located too and the step grid restarted there
    (the package docstring, "Located switches"). ``log``: a list to which each located
    switch's (t, what, fraction) is appended. Raises :class:`SectionError` on a fall or
    when no strike comes within ``t_max`` s."""
    return _Stride(runner, st, t_min, t_max, chunk, located, log).run()


class _Stride:
    """The stepping of :func:`find_crossing`."""

    def __init__(self, runner, st, t_min, t_max, chunk, located, log):
        self.runner, self.st, self.chunk, self.located, self.log = runner, st, chunk, located, log
        self.engine, self.dt = runner.engine, runner.engine.dt
        self.t_start, self.t_min, self.t_max = st.t, t_min, t_max
        self.t_restart = st.t
        self.anchors: list[SimState] = []          # chunk starts since the last restart
        self.unloaded = {side: False for side in FEET}

    def run(self) -> Crossing:
        st, dt = self.st, self.dt
        while st.t < self.t_start + self.t_max:
            snap = st.copy()
            self.anchors.append(snap)
            events: list = []
            if self.runner.advance(st, self.chunk, events=events) != loop.RUNNING:
                raise SectionError(f"no right heel strike: the walker fell at t = {st.t:.3f} s")
            t, loaded = _latch_steps(snap, events)
            feet = {side: gait.foot_events(t, loaded, side) for side in FEET}
            r = feet["r"]
            strikes = set(r.strike_idx[r.heel_first & ~loaded[r.strike_idx, TOE_R]].tolist())
            lift_offs = {side: set((ev.toe_off_idx + 1).tolist()) for side, ev in feet.items()}
            for i in range(1, len(t)):                # each step that changed a latch
                te = float(t[i])
                if i in strikes and te >= self.t_start + self.t_min:
                    st0, st1 = self._step_to(snap, te)
                    return interpolate_touchdown(st0, st1, [HEEL_R], self.engine)
                if not self.located:
                    continue
                touched = np.flatnonzero(loaded[i] & ~loaded[i - 1]).tolist()
                for k in touched:
                    self.unloaded[CONTACT_SIDE[k]] = False
                if touched and te > self.t_restart + 1.5 * dt:   # not the restart's own latch
                    self._touchdown(snap, te, touched)
                    break
                lifted = [side for side in FEET
                          if i in lift_offs[side] and not self.unloaded[side]]
                if lifted and self._unloading(te, lifted[0]):
                    break
        raise SectionError(f"no right heel strike within {self.t_max:g} s after "
                           f"t = {self.t_start:.3f} s")

    def _step_to(self, snap: SimState, te: float) -> tuple[SimState, SimState]:
        """Re-step from ``snap`` to the step ending at ``te``: (its start, its end = st)."""
        _restore(self.st, snap.copy())
        self.runner.advance(self.st, int(round((te - snap.t) / self.dt)) - 1, check_fall=False)
        st0 = self.st.copy()
        self.runner.advance(self.st, 1, check_fall=False)
        return st0, self.st

    def _restart(self, state: SimState, what: str, fraction: float) -> None:
        if self.log is not None:
            self.log.append((state.t, what, fraction))
        _restore(self.st, state)
        self.t_restart = state.t
        self.anchors = []

    def _touchdown(self, snap: SimState, te: float, touched: list[int]) -> None:
        """Restart at the first touchdown of ``touched`` inside the step ending at ``te``."""
        td = interpolate_touchdown(*self._step_to(snap, te), touched, self.engine)
        self._restart(td.state, f"touchdown {B.CONTACTS[td.point]}", td.fraction)

    def _unloading(self, te: float, side: str) -> bool:
        """Restart where the foot's vertical force fell through the contact signals'
        ramp width (eq. 24) in the :data:`UNLOAD_STEPS` steps before its lift-off at
        ``te`` (re-stepped from the last chunk start before them); False (``st`` left
        where it was) if it was below it there already."""
        self.unloaded[side] = True
        early = [a for a in self.anchors if a.t <= te - UNLOAD_STEPS * self.dt + 1e-9]
        start = early[-1] if early else self.anchors[0]
        end = self.st.copy()
        _restore(self.st, start.copy())
        steps = int(round((te - start.t) / self.dt))
        skip = max(0, steps - UNLOAD_STEPS)
        self.runner.advance(self.st, skip, check_fall=False)
        prev = self.st.copy()
        f_prev = foot_force(self.runner, prev, side)
        for _ in range(steps - skip):
            self.runner.advance(self.st, 1, check_fall=False)
            f = foot_force(self.runner, self.st, side, prev.latch)   # the step's latches
            if f_prev >= RAMP_WIDTH > f:
                state, a = interpolate_unloading(self.runner, prev, self.st, side)
                self._restart(state, f"unloading {side}", a)
                return True
            if not _same_latch(self.st.latch, prev.latch):
                f = foot_force(self.runner, self.st, side)           # with its own latches
            prev, f_prev = self.st.copy(), f
        _restore(self.st, end)
        return False


def _restore(st: SimState, src: SimState) -> None:
    """Put ``src`` into ``st`` (in place; ``src`` is not used afterwards)."""
    st.t, st.q, st.qd, st.c = src.t, src.q, src.qd, src.c
    st.latch, st.n_steps = src.latch, src.n_steps


def _same_latch(a: ContactLatch, b: ContactLatch) -> bool:
    return bool(np.array_equal(a.engaged, b.engaged) and np.array_equal(a.x_rest, b.x_rest))


def _latch_steps(start: SimState, events: list) -> tuple[np.ndarray, np.ndarray]:
    """(t, loaded) of a chunk stepped from ``start`` with latch ``events`` (t, k, on):
    t (m + 1,) the start's time, then the end of each step that changed a latch;
    loaded (m + 1, 4) bool, the latches there (:func:`taga_mj.analysis.gait.loaded_from_events`:
    a latched point carries load)."""
    ev = np.array(events, dtype=float).reshape(-1, 3)
    t = np.r_[start.t, np.unique(ev[:, 0])]
    return t, gait.loaded_from_events(start.latch.engaged, ev, t)


def _fraction(st0: SimState, st1: SimState, k: int, body, terrain) -> float:
    """Where in the step from ``st0`` to ``st1`` point k's height crosses zero (linear)."""
    h0, h1 = point_height(st0, k, body, terrain), point_height(st1, k, body, terrain)
    if not (h0 >= 0.0 > h1):
        raise SectionError(f"{B.CONTACTS[k]}: heights {h0:g}, {h1:g} m do not bracket a "
                           "touchdown")
    return h0 / (h0 - h1)


def _between(st0: SimState, st1: SimState, engine) -> Callable[[float], SimState]:
    """a -> the state at fraction a of the step from ``st0`` to ``st1`` of ``engine``:
    (qpos, qvel, c) linearly (``engine.coords``), the latches of ``st0``."""
    co, dt = engine.coords, engine.dt
    p0, v0 = co.from_inertial(st0.q, st0.qd)
    p1, v1 = co.from_inertial(st1.q, st1.qd)

    def at(a: float) -> SimState:
        q, qd = co.to_inertial(p0 + a * (p1 - p0), v0 + a * (v1 - v0))
        return SimState(st0.t + a * dt, q, qd, st0.c + a * (st1.c - st0.c), st0.latch.copy(),
                        st0.n_steps)
    return at


def _root(g: Callable[[float], float]) -> float:
    """The a in [0, 1] where g changes sign from + to - (0 or 1 at the ends)."""
    g0 = g(0.0)
    if g0 <= 0.0:
        return 0.0
    if g(1.0) >= 0.0:
        return 1.0
    return float(brentq(g, 0.0, 1.0, xtol=1e-15, rtol=4 * np.finfo(float).eps))


def interpolate_touchdown(st0: SimState, st1: SimState, points, engine) -> Crossing:
    """The first touchdown of the contact points ``points`` (indices in CONTACTS) inside
    the step of ``engine`` from ``st0`` (each above the ground) to ``st1`` (each latched
    by the loop at the step's end): the point whose linear crossing h_0 / (h_0 - h_1)
    comes first, and the state (qpos, qvel, c linear in the step, latches of ``st0``,
    the point free) at the fraction a where its height in it is zero (Brent's method).
    Raises :class:`SectionError` if a point's heights do not bracket a touchdown."""
    body, terrain = engine.cfg.body, engine.terrain
    linear = {k: _fraction(st0, st1, k, body, terrain) for k in points}
    k = min(linear, key=linear.get)
    at = _between(st0, st1, engine)
    a = _root(lambda a: point_height(at(a), k, body, terrain))
    return Crossing(at(a), k, a)


def foot_force(runner, st: SimState, side: str, latch: ContactLatch | None = None) -> float:
    """The vertical ground force on one foot at ``st`` with ``latch`` (default: st's own)
    [N], as the loop evaluates it (:meth:`Runner.evaluate`: eq. 11 into its scratch
    F_g): heel + toe, the force whose ramp 1(.) is the foot's contact signal s_ron or
    s_lon (eq. 24, :func:`taga_mj.model.neural.sensory.contact_signals`), full from
    RAMP_WIDTH on."""
    runner.evaluate(st.t, st.q, st.qd, st.c, st.latch if latch is None else latch)
    heel, toe = FEET[side]
    return float(runner.scratch.F_g[heel, 1] + runner.scratch.F_g[toe, 1])


def interpolate_unloading(runner, st0: SimState, st1: SimState, side: str
                          ) -> tuple[SimState, float]:
    """(state, a): the state inside the step from ``st0`` to ``st1`` (linear, latches of
    ``st0``) where the foot's vertical force (:func:`foot_force`) falls through eq. 24's
    ramp width :data:`~taga_mj.model.functions.RAMP_WIDTH`, its contact signal leaving 1
    (Brent's method on the force: the signal itself is flat at 1 above it)."""
    at = _between(st0, st1, runner.engine)
    a = _root(lambda a: foot_force(runner, at(a), side) - RAMP_WIDTH)
    return at(a), a
