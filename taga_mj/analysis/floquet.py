"""Limit-cycle stability: the walk's periodic orbit, its Floquet multipliers, and the
decay of a small perturbation (``taga-mj experiment floquet``; :func:`main`).

The section. The Poincare section is the **right heel strike**: the right heel's height
above the ground, h = y_heel_r - y_g(x_heel_r), crossing zero downward, the heel landing
alone: the heel-first right strike of :func:`taga_mj.analysis.gait.foot_events` on the loop's
latch events (the whole right foot free, heel and toe unlatched, before the step; the
right heel latched by the loop at its end with the right toe still free: a step that
latches heel and toe together is no strike), located within that integration step.

The coordinates z on it (:class:`Section`), 19 + 28 + n_latched of them:

* ``qpos[1:]`` (9,): MuJoCo's minimal coordinates of the body (:mod:`taga_mj.model.body.coords`:
  rootz, rooty and the 7 joint hinges) without the forward position rootx = the pelvis
  x; ``qvel`` (10,): all of MuJoCo's velocities, the forward speed included. The 24
  inertial coordinates of :class:`~taga_mj.sim.state.SimState` are a function of these
  (eq. 13), so nothing of the body is lost (for the reference engine, which integrates
  the 24 directly, its constraint drift of eq. 13 is dropped).
* ``c`` (28,): the controller's whole state, u_1..u_14 then v_1..v_14. The sensory
  state is not a state: the loop evaluates it from the body and the latches at each step.
* for each heel or toe latched on the section, its rest point x_ft - x_pelvis (eq. 11),
  relative to the body. The latch pattern is part of the section and must be the same
  at every crossing (:meth:`Section.to_z` refuses another one); for the default gait it
  is {toe_l}: the left toe, the left heel having lifted off before the strike.

Dropped, and why: the pelvis x (on flat ground the closed loop is invariant under a
translation of the body with its rest points; keeping it would add a multiplier 1 that
says nothing about stability), the time (no perturbation schedule: the loop is
autonomous), the step count, and the rest points of free points (no force depends on
them; :meth:`Section.from_z` puts them at the point's own x).

**The right heel is free on the section** (the state just before its latch), not
latched at its crossing x. The contact signals s_ron, s_lon of eq. 24 are the ramp 1(x)
of the foot's vertical force, full strength at 0.01 N; a heel latched at the crossing
with the O(dt^2), or for a perturbed z O(1e-6) m, penetration that the interpolation
leaves produces a force of that order (b_g |ydot| pen / 0.01 = 0.01 N at pen = 6e-8 m),
and P then switches steeply on a sliver of z: finite differences fail. Free, the heel
carries no force over the first step whatever its height; the loop latches it at the
end of that step, at its x there, as it latches every point. So z has no rest point of
the right heel.

The return map (:class:`ReturnMap`). P(z): the state made from z (pelvis at x = 0,
t = 0) is stepped through the one loop (:class:`taga_mj.sim.simulate.Runner`, the engine of
:func:`taga_mj.sim.engines.factory.make_engine`) to the next right heel strike. The loop
latches the heel at the end of the step in which it went below the ground; the crossing
is placed inside that step: (qpos, qvel, c) interpolated linearly between the step's
ends, at the fraction a of the step at which the heel's height in that state is zero
(Brent's method; it starts from the linear interpolation h_0 / (h_0 - h_1) of the two
heights, which alone would leave h = O(dt^2)), with the latches of the step's start.
The crossing time t_0 + a dt is off the step grid; P restarts its grid there.

**Located switches.** The loop evaluates the ground force and the controller at the
step's start and holds them over the step (MuJoCo native scheme), and the contact
signals switch within 0.01 N (eq. 24): a contact signal, hence the global states that
gate the rhythmic torques (eq. 25, 29), switches at a step boundary. When a perturbation
moves a touchdown or a foot's lift-off across a boundary, a whole step of torques
switches with it: P jumps, by up to ~5e-3 of a coordinate's range along the orbit for
the default gait, on a sliver of z ~1e-7 wide; the step-end latch of x_ft adds jumps of
v_x dt (the heel strikes sliding back at ~2.7 m/s). With the loop as it is (``located=
False``), P is a sawtooth at that scale: no finite-difference step resolves a Jacobian
(central differences at steps of 1e-8 ... 1e-3 of the ranges disagree by O(1) and
more), Newton does not converge, and the loop's strikes started at the fixed point stay
0.5-2 % (scaled 2-norm; ``raw_loop`` in floquet.json) away from it: the cycle-period
jitter of the 60 s walk (0.06 %). So the return map of this module
(``located=True``, the default) steps the same loop but restarts the step grid at every
such switch inside the stride, located as the strike is:

* every touchdown (a point latched by the loop): the state interpolated to where the
  point's height is zero, the point left free there; the loop latches it at the end of
  the next step (as at the strike);
* every foot's unloading before its lift-off: the state interpolated to where the
  foot's vertical force (heel + toe, eq. 11, as the loop evaluates it: :func:`foot_force`)
  falls through eq. 24's ramp width 0.01 N (:data:`taga_mj.model.functions.RAMP_WIDTH`;
  Brent's method), from which on its contact signal s_ron or s_lon leaves 1.

Between switches the dynamics are the loop's own; the switches are timed to the root
instead of to the step. The orbit is the same to O(dt): the period is 1.12893 s here,
1.1297 s for the 60 s walk; on it P is smooth (central differences at 1e-6 and 1e-7 of
the ranges agree to 1e-6; at 1e-5 to ~0.1 in the worst entry, of the hip_r column, a
kink of an unlocated ramp corner), Newton converges quadratically and iterating P
converges to the fixed point. What remains unlocated: the corners of the
other ramps (the global angle's 0.01 rad, the heels' 1 cm of eq. 24, eq. 11's 1 cm),
which the loop resolves over several steps: kinks, not jumps.

The orbit: Newton's method on F(z) = P(z) - z (:func:`fixed_point`) with DP by central
differences, from the right heel strike after a walk from list K. Coordinates are
scaled by their range along one stride of the orbit (:func:`orbit_scales`); the
finite-difference step is ``fd_step`` (1e-6) times that range: large against the
rounding of P (~1e-13 of the ranges, giving derivative errors ~1e-7) and small against
its curvature and the unlocated kinks (steps of 1e-7 give the same DP to 1e-6).
:func:`run` checks DP at 10 x the step as well.

The multipliers: the eigenvalues of DP at the fixed point, all of them (nothing is
excluded). The section removes the flow direction: every image of P lies on the section
(the heel's height is zero to rounding), so the section's normal n = dh/dz (exact,
through the coordinate Jacobian: :func:`heel_gradient`) is a left null vector of DP and
one multiplier is 0, the time shift's (:func:`normal_gain` measures |n^T DP| / |n|,
~1e-9). DP f, the image of the flow vector, is not 0: a start moved along the orbit
off the section still has its heel latched one step after the start, so P is not
invariant along the flow there; in a basis of the section's tangent plane and f, DP is
block triangular, and its eigenvalues are those of the map on the section and that 0.
For the default gait the smallest |multipliers| are ~1e-10 (that 0 among them, and
neurons whose output f(u) = max(0, u) stays 0 for much of the stride, so that their
states decay as exp(-t / tau)); the largest is a complex pair, |lambda| ~ 0.6, turning
~100 degrees per stride.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from . import gait
from .gait import CONTACT_SIDE, FEET
from ..config.load import load_config
from ..config.params import Config, apply_overrides
from ..errors import ConfigError
from ..files import save_json
from ..model.body import coords as C
from ..model.body import segments as B
from ..model.body.ground import ContactLatch
from ..model.functions import RAMP_WIDTH
from ..model.neural.controller import NeuralController
from ..model.neural.rhythm import NEURONS
from ..sim import loop
from ..sim.engines.factory import Scheme
from ..sim.simulate import Runner, fall_reason, settled_state
from ..sim.state import SimState

#: The right heel and toe (the section's foot): their indices in CONTACTS
#: (:data:`taga_mj.analysis.gait.FEET`, each side's heel and toe).
HEEL_R, TOE_R = FEET["r"]
#: The body part of z: qpos without rootx, then qvel.
QPOS_KEPT: tuple[int, ...] = tuple(i for i in range(C.NQ) if i != C.IX)
N_BODY = len(QPOS_KEPT) + C.NQ
#: How far back before a foot's lift-off its unloading is looked for [steps].
UNLOAD_STEPS = 80
#: Output file of :func:`run`.
RESULT_FILE = "floquet.json"
#: Defaults of the analysis (see :func:`run`).
WALK_S = 60.0
FD_STEP = 1e-6
TOL = 1e-9
N_STRIDES = 25
PERTURBATION = 1e-4
FIRST_STRIDE = 5
RAW_STRIDES = 10


class SectionError(RuntimeError):
    """The orbit does not cross the section as expected (a fall, no heel strike, another
    latch pattern)."""


# -- the section's coordinates ------------------------------------------------------------

class Section:
    """The coordinates z of the right-heel-strike section (module docstring).

    Args:
      engine: the engine the loop steps (:func:`taga_mj.sim.engines.factory.make_engine`): its
        ``cfg``, its coordinate map ``coords`` and its ``terrain``, which must be flat.
      engaged: (4,) bool, the latch pattern on the section (order CONTACTS); the right
        heel must be free in it.
      n_c: the controller's state size (28 for the neural controller).

    Attributes: ``cfg``, ``coords``, ``terrain`` (the engine's), ``n`` (the length of z),
    ``names`` (n,), ``latched`` (the indices in CONTACTS of the points whose rest points
    z holds), slices ``ctrl`` and ``rest``.
    """

    def __init__(self, engine, engaged, n_c: int = 2 * len(NEURONS)):
        cfg = engine.cfg
        if not engine.terrain.is_flat:
            raise ValueError(f"ground.terrain = {cfg.ground.terrain!r}: the section drops the "
                             "forward position, which needs a flat ground (translation "
                             "invariance); set ground.terrain=flat")
        self.cfg, self.terrain, self.coords = cfg, engine.terrain, engine.coords
        self.engaged = np.array(engaged, dtype=bool)
        if self.engaged[HEEL_R] or self.engaged[TOE_R]:
            raise ValueError(f"latch pattern {_pattern(self.engaged)}: the right foot is "
                             "free on the section (the state just before the strike)")
        self.latched = np.flatnonzero(self.engaged)
        nb, nl = N_BODY, len(self.latched)
        self.ctrl = slice(nb, nb + n_c)
        self.rest = slice(nb + n_c, nb + n_c + nl)
        self.n = nb + n_c + nl
        cn = ([f"u:{n}" for n in NEURONS] + [f"v:{n}" for n in NEURONS]
              if n_c == 2 * len(NEURONS) else [f"c[{i}]" for i in range(n_c)])
        self.names: tuple[str, ...] = tuple(
            [f"qpos:{C.QPOS_JOINTS[i]}" for i in QPOS_KEPT]
            + [f"qvel:{j}" for j in C.QPOS_JOINTS] + cn
            + [f"x_rest-x_pelvis:{B.CONTACTS[k]}" for k in self.latched])

    @staticmethod
    def meaning() -> dict[str, str]:
        """What each group of z's coordinates is (for the output file)."""
        return {"qpos": "MuJoCo's minimal coordinates without rootx: rootz [m] (the pelvis "
                        "height above its standing height), rooty and the 7 hinges [rad]",
                "qvel": "MuJoCo's 10 velocities, rootx's (the forward speed) included "
                        "[m/s, rad/s]",
                "u, v": "the neurons' inner and adaptation states (eq. 8)",
                "x_rest-x_pelvis": "the rest point of each heel or toe latched on the "
                                   "section, relative to the pelvis x [m] (eq. 11)"}

    def coordinates(self, st: SimState) -> np.ndarray:
        """z (n,) of ``st`` whatever its latches (rest points of the section's points,
        latched or not)."""
        qpos, qvel = self.coords.from_inertial(st.q, st.qd)
        z = np.empty(self.n)
        z[:len(QPOS_KEPT)] = qpos[list(QPOS_KEPT)]
        z[len(QPOS_KEPT):N_BODY] = qvel
        z[self.ctrl] = st.c
        z[self.rest] = st.latch.x_rest[self.latched] - qpos[C.IX]
        return z

    def to_z(self, st: SimState) -> np.ndarray:
        """z (n,) of the state ``st`` on the section. Raises :class:`SectionError` if
        ``st``'s latch pattern is not the section's."""
        if not np.array_equal(st.latch.engaged, self.engaged):
            raise SectionError(f"latch pattern {_pattern(st.latch.engaged)} differs from the "
                               f"section's {_pattern(self.engaged)}")
        return self.coordinates(st)

    def from_z(self, z: np.ndarray, x_pelvis: float = 0.0, t: float = 0.0) -> SimState:
        """The state of z with the pelvis at ``x_pelvis`` at time ``t``: the section's
        latches at x_pelvis + their relative rest points, the free points' rest points
        at their own x (unused), step count 0."""
        z = np.asarray(z, dtype=float)
        if z.shape != (self.n,):
            raise ValueError(f"z has shape {z.shape}; this section has {self.n} coordinates")
        qpos, qvel = np.empty(C.NQ), z[len(QPOS_KEPT):N_BODY].copy()
        qpos[C.IX] = x_pelvis
        qpos[list(QPOS_KEPT)] = z[:len(QPOS_KEPT)]
        q, qd = self.coords.to_inertial(qpos, qvel)
        pos, _, _ = B.contact_kinematics(q, qd, self.cfg.body)
        x_rest = pos[:, 0].copy()
        x_rest[self.latched] = x_pelvis + z[self.rest]
        return SimState(t, q, qd, z[self.ctrl].copy(), ContactLatch(self.engaged.copy(), x_rest))

    def heel_height(self, st: SimState) -> float:
        """h: the right heel's height above the ground y_g at its x [m]."""
        return _height(st, HEEL_R, self.cfg.body, self.terrain)


def _pattern(engaged) -> str:
    return "{" + ", ".join(B.CONTACTS[k] for k in np.flatnonzero(engaged)) + "}"


# -- the crossing --------------------------------------------------------------------------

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
    (module docstring, "Located switches"). ``log``: a list to which each located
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


def _height(st: SimState, k: int, body, terrain) -> float:
    """Contact point k's height above the ground y_g at its x in state ``st`` [m]."""
    pos, _, _ = B.contact_kinematics(st.q, st.qd, body)
    return float(pos[k, 1] - terrain(pos[k, 0]))


def _fraction(st0: SimState, st1: SimState, k: int, body, terrain) -> float:
    """Where in the step from ``st0`` to ``st1`` point k's height crosses zero (linear)."""
    h0, h1 = _height(st0, k, body, terrain), _height(st1, k, body, terrain)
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
    a = _root(lambda a: _height(at(a), k, body, terrain))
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


# -- the return map ------------------------------------------------------------------------

#: The scheme of :func:`run` (and :func:`walk_to_section`): MuJoCo native RK4, the switches
#: located by this module; the loop's own return map (:class:`LoopMap`) is on the default
#: scheme (``Scheme()``, coupled). The contact is always the paper's: the section and its
#: located switches are eq. 11's latches and forces.
SCHEME = Scheme(mode="native")


def make_runner(cfg: Config, scheme: Scheme):
    """The loop (:class:`taga_mj.sim.simulate.Runner`, the neural controller) of ``cfg``
    with the scheme's switching and rk, on its engine: built once, for the walk and every
    map. Refuses (ConfigError) a scheme with another contact than the paper's."""
    if scheme.contact != "paper":
        raise ConfigError(f"floquet: contact {scheme.contact}: the section and its switches "
                          "are eq. 11's latches (contact paper only)")
    cfg = scheme.configure(cfg)
    return Runner(scheme.make_engine(cfg), NeuralController(cfg))


class ReturnMap:
    """P(z): from z on the right-heel-strike section to the next strike (module
    docstring).

    Args:
      runner: the loop (:func:`make_runner`); maps on one runner may share it.
      engaged: (4,) bool, the section's latch pattern (:func:`walk_to_section` finds it).
      located: restart the step grid at every touchdown and unloading (module docstring);
        False: the loop as it is between strikes.
      t_max: the longest stride accepted [s].

    Attributes: ``section`` (:class:`Section`), ``engine``, ``runner``, ``located``,
    ``t_max``, ``evaluations`` (strides computed so far by :meth:`apply`).
    """

    def __init__(self, runner, engaged, *, located: bool = True, t_max: float = 3.0):
        self.runner, self.engine = runner, runner.engine
        self.located, self.t_max = located, t_max
        self.section = Section(self.engine, engaged, runner.scratch.c.shape[0])
        self.evaluations = 0

    def crossing(self, st: SimState, log: list | None = None) -> Crossing:
        """The next right heel strike after ``st`` (``st`` is not modified); ``log`` as
        :func:`find_crossing`."""
        return find_crossing(self.runner, st.copy(), t_max=self.t_max, located=self.located,
                             log=log)

    def apply(self, z: np.ndarray, x_pelvis: float = 0.0, log: list | None = None
              ) -> tuple[np.ndarray, Crossing]:
        """(P(z), the crossing) from z with the pelvis at ``x_pelvis``; the crossing's
        ``state.t`` is the stride's period."""
        self.evaluations += 1
        cr = self.crossing(self.section.from_z(z, x_pelvis), log)
        return self.section.to_z(cr.state), cr

    def stride(self, z: np.ndarray) -> tuple[np.ndarray, float]:
        """(P(z), the stride's period [s])."""
        Pz, cr = self.apply(z)
        return Pz, cr.state.t

    def __call__(self, z: np.ndarray) -> np.ndarray:
        return self.apply(z)[0]


class LoopMap:
    """P(z) by the loop's own located switching (``sim.switching = "located"``,
    :mod:`taga_mj.sim.switching`): the state made from z is stepped through the loop, which
    locates every crossing inside its steps itself, to its next right heel strike, and
    P(z) is the state the loop landed on there (within switching.TOL_T of the crossing;
    the loop's event row, :data:`taga_mj.sim.loop.EV_C`), the heel read as free (as on the
    section). Nothing is interpolated and no step grid is restarted by this module: this
    is the loop's return map, against which :class:`ReturnMap` (this module's own
    location on the held loop) is checked.

    Args:
      runner: the loop (:func:`make_runner`) of a configuration with located switching.
      engaged: (4,) bool, the section's latch pattern.
      t_min, t_max: the shortest and longest stride accepted [s].
      chunk: steps per call of the loop while looking for the strike.

    Attributes as :class:`ReturnMap` (``section``, ``engine``, ``runner``, ``t_max``,
    ``evaluations``).
    """

    located = True

    def __init__(self, runner, engaged, *, t_min: float = 0.2, t_max: float = 3.0,
                 chunk: int = 100):
        if runner.engine.cfg.sim.switching != "located":
            raise ValueError("LoopMap needs a loop with sim.switching = located")
        self.runner, self.engine = runner, runner.engine
        self.t_min, self.t_max, self.chunk = t_min, t_max, chunk
        self.section = Section(self.engine, engaged, runner.scratch.c.shape[0])
        self.evaluations = 0

    def strike(self, st: SimState) -> SimState:
        """:func:`loop_strike` on this map's runner."""
        return loop_strike(self.runner, st, self.t_min, self.t_max, self.chunk)

    def to_z(self, st: SimState) -> np.ndarray:
        """z of a strike state (its right heel read as free, as on the section)."""
        free = st.copy()
        free.latch.engaged[HEEL_R] = False
        return self.section.to_z(free)

    def stride(self, z: np.ndarray) -> tuple[np.ndarray, float]:
        """(P(z), the stride's period [s])."""
        self.evaluations += 1
        hit = self.strike(self.section.from_z(z))
        return self.to_z(hit), hit.t

    def __call__(self, z: np.ndarray) -> np.ndarray:
        return self.stride(z)[0]


def loop_strike(runner, st: SimState, t_min: float = 0.2, t_max: float = 3.0,
            chunk: int = 100) -> SimState:
    """The state the loop (``runner``, located switching) lands on at the next right
    heel strike (heel first, the toe free) at least ``t_min`` s after ``st`` (stepped
    in place, by ``chunk`` steps at a time), the heel latched there. Raises
    :class:`SectionError` on a fall or when none comes in ``t_max``."""
    t0, n_c = st.t, st.c.shape[0]
    rows: list = []
    while st.t - t0 < t_max:
        rows.clear()
        code = runner.advance(st, chunk, event_rows=rows)
        for r in rows:
            if (int(r[loop.EV_POINT]) == HEEL_R and r[loop.EV_ON] == 1.0
                    and r[loop.EV_ENGAGED + TOE_R] == 0.0 and r[loop.EV_T] - t0 >= t_min):
                latch = ContactLatch(r[loop.EV_ENGAGED:loop.EV_ENGAGED + 4] == 1.0,
                                     r[loop.EV_REST:loop.EV_REST + 4].copy())
                return SimState(float(r[loop.EV_T]), r[loop.EV_Q:loop.EV_QD].copy(),
                                r[loop.EV_QD:loop.EV_C].copy(),
                                r[loop.EV_C:loop.EV_C + n_c].copy(), latch)
        if code != loop.RUNNING:
            raise SectionError(f"the stride fell before its strike: "
                               f"{fall_reason(st) or 'fell'} at t = {st.t:.3f} s")
    raise SectionError(f"no right heel strike within {t_max:g} s")


def _settled(cfg: Config, switching: str, walk_s: float, scheme: Scheme):
    """(the loop of ``cfg`` on ``scheme`` with ``sim.switching = switching``, its state
    after ``walk_s`` s from list K). Raises :class:`SectionError` when the walk falls."""
    runner = make_runner(cfg, dataclasses.replace(scheme, switching=switching))
    try:
        st = settled_state(runner.engine, runner.controller, walk_s,
                           f"the configuration {cfg.name!r}")
    except RuntimeError as e:
        raise SectionError(str(e)) from None
    return runner, st


def loop_to_section(cfg: Config, walk_s: float = WALK_S, *, scheme: Scheme = Scheme()
                    ) -> tuple[LoopMap, SimState]:
    """Walk ``walk_s`` s from list K on ``scheme`` with the switches located, then on to
    the next right heel strike: the :class:`LoopMap` of its latch pattern and the strike
    state."""
    runner, st = _settled(cfg, "located", walk_s, scheme)
    hit = loop_strike(runner, st, t_min=0.0)
    engaged = hit.latch.engaged.copy()
    engaged[HEEL_R] = False
    return LoopMap(runner, engaged), hit


def loop_multipliers(config: str = "default", *, walk_s: float = WALK_S,
                     fd_step: float = FD_STEP, tol: float = TOL, scheme: Scheme = Scheme(),
                     progress: bool = True) -> dict:
    """The Floquet multipliers from the loop's own return map (:class:`LoopMap`): the
    fixed point by Newton (:func:`fixed_point`) from the strike after ``walk_s`` s, DP
    there by central differences at ``fd_step`` of each coordinate's range, and its
    eigenvalues; :func:`main` writes them as ``loop_maps`` beside :func:`run`'s."""
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else None
    t0 = time.perf_counter()
    cfg = load_config(config, default="default")
    pmap, hit = loop_to_section(cfg, walk_s, scheme=scheme)
    z0 = pmap.to_z(hit)
    first = pmap.stride(z0)
    scale = orbit_scales(pmap, z0, period=first[1])
    if say:
        say(f"floquet (loop map): section at t = {hit.t:.6f} s, latched "
            f"{_pattern(pmap.section.engaged)}, {pmap.section.n} coordinates")
    fp = fixed_point(pmap.stride, z0, scale, fd_step=fd_step, tol=tol, say=say,
                     names=pmap.section.names, first=first)
    lam = multipliers(fp.jacobian)
    return {"multipliers": [[float(v.real), float(v.imag)] for v in lam],
            "max_abs": float(np.abs(lam[0])), "period_s": fp.period,
            "fixed_point_residual": fp.residual, "newton_residuals": list(fp.history),
            "evaluations_of_P": pmap.evaluations, "config": cfg.name,
            "engine": dataclasses.replace(scheme, switching="located").as_dict(),
            "dt": pmap.engine.dt, "fd_step": fd_step, "wall_s": time.perf_counter() - t0}


def walk_to_section(cfg: Config, walk_s: float = WALK_S, *, located: bool = True,
                    scheme: Scheme = SCHEME) -> tuple[ReturnMap, Crossing]:
    """Walk ``walk_s`` s from list K (:func:`taga_mj.sim.simulate.settled_state`), then on to
    the next right heel strike: the :class:`ReturnMap` of that strike's latch pattern
    (on the walk's runner) and the strike. ``scheme``: the engine (:data:`SCHEME`). The
    loop holds its switches (``sim.switching = "held"``, whatever ``cfg`` and the scheme
    say): this module locates them itself (module docstring; the loop's own located
    switching is :class:`LoopMap`'s). Raises :class:`SectionError` when the walk falls."""
    runner, st = _settled(cfg, "held", walk_s, scheme)
    cr = find_crossing(runner, st, located=located)
    return ReturnMap(runner, cr.state.latch.engaged, located=located), cr


# -- scales, Jacobian, Newton ----------------------------------------------------------------

def orbit_scales(pmap: ReturnMap, z: np.ndarray, period: float | None = None,
                 floor: float = 1e-6) -> np.ndarray:
    """(n,) each coordinate's range (max - min) along one stride from z, sampled at every
    step of the loop (a rest point's: the range of its point's x - x_pelvis); at least
    ``floor``. ``period``: the stride's from z (P's), when already known."""
    sec, runner = pmap.section, pmap.runner
    st = sec.from_z(z)
    if period is None:
        period = pmap.crossing(st).state.t
    n = int(math.ceil(period / pmap.engine.dt))
    rows = np.empty((n + 1, sec.n))
    for i in range(n + 1):
        rows[i] = sec.coordinates(st)
        pos, _, _ = B.contact_kinematics(st.q, st.qd, sec.cfg.body)
        rows[i, sec.rest] = pos[sec.latched, 0] - st.q[B.X][B.PELVIS]
        if i < n:
            runner.advance(st, 1, check_fall=False)
    return np.maximum(rows.max(axis=0) - rows.min(axis=0), floor)


def jacobian(P: Callable[[np.ndarray], np.ndarray], z: np.ndarray, h: np.ndarray, *,
             say: Callable[[str], None] | None = None, names=None,
             every: int = 8) -> np.ndarray:
    """DP (n, n) at z by central differences, (P(z + h_i e_i) - P(z - h_i e_i)) / 2 h_i;
    a progress line every ``every`` columns to ``say``."""
    n = z.shape[0]
    J = np.empty((n, n))
    t0 = time.perf_counter()
    for i in range(n):
        e = np.zeros(n)
        e[i] = h[i]
        J[:, i] = (P(z + e) - P(z - e)) / (2 * h[i])
        if say is not None and ((i + 1) % every == 0 or i == n - 1):
            name = names[i] if names is not None else str(i)
            say(f"    Jacobian column {i + 1:3d}/{n} ({name}), "
                f"{time.perf_counter() - t0:5.1f} s")
    return J


@dataclass(frozen=True)
class FixedPoint:
    """The result of :func:`fixed_point`.

    Attributes:
      z: the fixed point (n,); Pz: P(z); period: the stride's duration there [s].
      residual: max_i |P(z)_i - z_i| / scale_i (scaled); residual_abs: |P(z) - z|_2.
      history: the scaled residual at the start and after each Newton step taken.
      jacobian: DP at ``z`` (n, n).
    """

    z: np.ndarray
    Pz: np.ndarray
    period: float
    residual: float
    residual_abs: float
    history: tuple[float, ...]
    jacobian: np.ndarray


def fixed_point(stride: Callable[[np.ndarray], tuple[np.ndarray, float]], z0: np.ndarray,
                scale: np.ndarray, *, fd_step: float = FD_STEP, tol: float = TOL,
                max_iter: int = 8, say: Callable[[str], None] | None = None,
                names=None, first: tuple[np.ndarray, float] | None = None) -> FixedPoint:
    """Newton's method on F(z) = P(z) - z, ``stride(z) = (P(z), period)``, with DP by
    central differences (step ``fd_step`` x ``scale``), until the scaled residual
    max |F_i| / scale_i is below ``tol`` or stops decreasing; returns the best iterate,
    with DP evaluated there. ``first``: stride(z0), when already computed."""
    P = lambda z: stride(z)[0]  # noqa: E731
    h = fd_step * scale
    z = np.array(z0, dtype=float)
    Pz, T = stride(z) if first is None else first
    res = _scaled(Pz - z, scale)
    history = [res]
    J = None
    for it in range(max_iter):
        if say:
            say(f"  Newton iteration {it + 1}: residual {res:.3e} (scaled max), "
                f"period {T:.6f} s")
        J = jacobian(P, z, h, say=say, names=names)
        if res < tol:
            break
        z_new = z + np.linalg.solve(J - np.eye(z.shape[0]), z - Pz)
        Pz_new, T_new = stride(z_new)
        res_new = _scaled(Pz_new - z_new, scale)
        if not res_new < res:
            if say:
                say(f"  Newton: residual {res_new:.3e} did not decrease; keeping {res:.3e}")
            break
        z, Pz, T, res, J = z_new, Pz_new, T_new, res_new, None
        history.append(res)
    if J is None:
        if say:
            say(f"  Jacobian at the fixed point (residual {res:.3e})")
        J = jacobian(P, z, h, say=say, names=names)
    return FixedPoint(z, Pz, T, res, float(np.linalg.norm(Pz - z)), tuple(history), J)


def _scaled(v: np.ndarray, scale: np.ndarray) -> float:
    return float(np.max(np.abs(v) / scale))


# -- multipliers and the simulated check -----------------------------------------------------

def multipliers(J: np.ndarray) -> np.ndarray:
    """The eigenvalues of DP (complex, n), by magnitude, largest first."""
    lam = np.linalg.eigvals(J)
    return lam[np.argsort(-np.abs(lam), kind="stable")]


def half_decay_strides(max_abs: float) -> float:
    """Strides for a perturbation of the leading mode to halve: ln 0.5 / ln max_abs
    (inf when max_abs >= 1, 0 when it is 0)."""
    if max_abs >= 1.0:
        return math.inf
    if max_abs == 0.0:
        return 0.0
    return math.log(0.5) / math.log(max_abs)


def heel_gradient(section: Section, z: np.ndarray) -> np.ndarray:
    """(n,) dh/dz at z, the right heel's height (the section's normal), exact. On the
    flat ground h depends on z through qpos alone, and dh/dqpos_j is the heel's vertical
    velocity at qvel = e_j, i.e. at qd = J e_j with J = dq/dqpos the coordinate
    Jacobian (:meth:`taga_mj.model.body.coords.Coordinates.jacobian`): the heel's velocity
    (:func:`taga_mj.model.body.segments.contact_kinematics`) is linear in qd."""
    st = section.from_z(z)
    J = section.coords.jacobian(section.coords.from_inertial(st.q, st.qd)[0])
    g = np.zeros(section.n)
    for i, j in enumerate(QPOS_KEPT):
        g[i] = B.contact_kinematics(st.q, J[:, j], section.cfg.body)[1][HEEL_R, 1]
    return g


def normal_gain(section: Section, z: np.ndarray, J: np.ndarray, scale: np.ndarray) -> float:
    """|n^T DP| / |n| in scaled coordinates, n = dh/dz the section's normal: ~0, since
    every image of P lies on the section (h = 0), so n is a left null vector of DP and
    its multiplier is 0."""
    n = heel_gradient(section, z)
    return float(np.linalg.norm((n @ J) * scale) / np.linalg.norm(n * scale))


@dataclass(frozen=True)
class Decay:
    """A small perturbation simulated forward by P (:func:`simulated_decay`).

    Attributes:
      distance: (n_strides + 1,) |z_k - z*| in scaled coordinates (2-norm), k = 0..n.
      ratio: the per-stride decay ratio, the geometric mean of d_{k+1} / d_k over the
        strides ``first`` .. ``last``: (d_last / d_first)^(1 / (last - first)).
      first, last: the strides counted: from ``first`` (the leading mode dominates) to
        the last one above ``floor``.
      floor: below this the distance is the fixed point's own residual, not the decay.
      periods: (n_strides,) the strides' periods [s].
    """

    distance: np.ndarray
    ratio: float
    first: int
    last: int
    floor: float
    periods: np.ndarray


def simulated_decay(stride: Callable[[np.ndarray], tuple[np.ndarray, float]],
                    z_star: np.ndarray, scale: np.ndarray, *, size: float = PERTURBATION,
                    n_strides: int = N_STRIDES, first: int = FIRST_STRIDE,
                    floor: float = 0.0, rng: np.random.Generator | None = None,
                    say: Callable[[str], None] | None = None) -> Decay:
    """Perturb z* by ``size`` x a seeded random unit vector in scaled coordinates, apply
    P (``stride``) ``n_strides`` times, and measure the per-stride decay ratio of
    |z_k - z*| (scaled) from stride ``first`` to the last above ``floor``."""
    rng = np.random.default_rng(0) if rng is None else rng
    u = rng.standard_normal(z_star.shape[0])
    z = z_star + size * scale * u / np.linalg.norm(u)
    d = [float(np.linalg.norm((z - z_star) / scale))]
    periods = []
    for k in range(n_strides):
        z, T = stride(z)
        d.append(float(np.linalg.norm((z - z_star) / scale)))
        periods.append(T)
        if say:
            say(f"    stride {k + 1:2d}: |z - z*| = {d[-1]:.3e}, period {T:.6f} s")
    d = np.array(d)
    above = np.flatnonzero(d > floor)
    last = int(above[-1]) if len(above) else 0
    if last <= first:
        raise ValueError(f"the perturbation fell below the floor {floor:g} by stride {last}; "
                         f"start larger than {size:g} or count from before stride {first}")
    ratio = float((d[last] / d[first]) ** (1.0 / (last - first)))
    return Decay(d, ratio, first, last, floor, np.array(periods))


# -- the experiment ---------------------------------------------------------------------------

def run(config: str = "default", out: str | Path | None = None, progress: bool = True, *,
        walk_s: float = WALK_S, fd_step: float = FD_STEP, tol: float = TOL,
        n_strides: int = N_STRIDES, perturbation: float = PERTURBATION, seed: int = 0,
        check_step: bool = True, scheme: Scheme = SCHEME) -> dict:
    """The whole analysis: the orbit, its multipliers and the simulated check; writes
    ``out/floquet.json`` (atomically) when ``out`` is given and returns its contents
    (``half_decay_strides`` is None when max_abs >= 1: never).

    Args:
      config: a named configuration or a TOML file (:func:`taga_mj.config.load.load_config`).
      progress: progress lines on stderr (each Newton iteration, the Jacobian's columns,
        each simulated stride); nothing with False.
      walk_s: the walk from list K before the first strike [s].
      fd_step: the finite-difference step relative to each coordinate's range along
        the orbit.
      tol: Newton stops below this scaled residual (or when it stops decreasing).
      n_strides, perturbation, seed: the simulated check (:func:`simulated_decay`).
      check_step: DP once more at 10 x ``fd_step`` and how far it differs.
      scheme: the engine (:data:`SCHEME`; its switching is held, below).

    This module locates the switches itself (module docstring, "Located switches") on the
    loop with ``sim.switching = "held"``, whatever the configuration says: the loop's own
    located switching (:mod:`taga_mj.sim.switching`) latches a touchdown inside its step,
    which this module's restarts and its free-heel section do not expect.
    """
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else None
    t0 = time.perf_counter()
    cfg = load_config(config, default="default")
    cfg = apply_overrides(cfg, {"sim.switching": "held"}, source="floquet")
    if say:
        say(f"floquet: walking {walk_s:g} s from list K ({cfg.name}, {scheme.engine} "
            f"{scheme.mode} {scheme.integrator})")
    pmap, cr0 = walk_to_section(cfg, walk_s, scheme=scheme)
    sec = pmap.section
    switches: dict[bytes, list] = {}          # each Newton stride's located switches, by z

    def stride(z: np.ndarray) -> tuple[np.ndarray, float]:
        log: list = []
        Pz, cr = pmap.apply(z, log=log)
        switches[z.tobytes()] = log
        return Pz, cr.state.t

    z0 = sec.to_z(cr0.state)
    first = stride(z0)
    scale = orbit_scales(pmap, z0, period=first[1])
    if say:
        say(f"floquet: section at t = {cr0.state.t:.5f} s, latched {_pattern(sec.engaged)}, "
            f"{sec.n} coordinates; Newton on P(z) - z")
    fp = fixed_point(stride, z0, scale, fd_step=fd_step, tol=tol, say=say, names=sec.names,
                     first=first)
    lam = multipliers(fp.jacobian)
    max_abs = float(np.abs(lam[0]))
    log = switches[fp.z.tobytes()]             # the stride from the fixed point
    step_check = None
    if check_step:
        if say:
            say(f"floquet: DP again at 10 x the step ({10 * fd_step:g})")
        J10 = jacobian(pmap, fp.z, 10 * fd_step * scale, say=say, names=sec.names)
        S = lambda J: J * scale[None, :] / scale[:, None]  # noqa: E731
        step_check = {"fd_step": 10 * fd_step,
                      "max_abs": float(np.abs(multipliers(J10)[0])),
                      "max_scaled_difference": float(np.max(np.abs(S(J10) - S(fp.jacobian))))}
    floor = 100.0 * float(np.linalg.norm((fp.Pz - fp.z) / scale))
    if say:
        say(f"floquet: max |multiplier| {max_abs:.4f}; a perturbation of {perturbation:g} "
            f"for {n_strides} strides")
    decay = simulated_decay(pmap.stride, fp.z, scale, size=perturbation, n_strides=n_strides,
                            floor=floor, rng=np.random.default_rng(seed), say=say)
    raw = _raw_loop(pmap, fp, scale)
    hds = half_decay_strides(max_abs)
    result = {
        "multipliers": [[float(v.real), float(v.imag)] for v in lam],
        "max_abs": max_abs,
        "half_decay_strides": hds if math.isfinite(hds) else None,
        "simulated_decay_ratio": decay.ratio,
        "section_normal_gain": normal_gain(sec, fp.z, fp.jacobian, scale),
        "fixed_point_residual": fp.residual,
        "fixed_point_residual_abs": fp.residual_abs,
        "residual_meaning": "max_i |P(z)_i - z_i| / scale_i at the fixed point (scaled); "
                            "_abs: |P(z) - z|_2 unscaled",
        "newton_residuals": list(fp.history),
        "period_s": fp.period,
        "dimension": sec.n,
        "coordinates": list(sec.names),
        "coordinate_meaning": sec.meaning(),
        "latched_on_section": [B.CONTACTS[k] for k in sec.latched],
        "located_switches": [{"t_s": t, "what": what, "fraction": a} for t, what, a in log],
        "fixed_point": fp.z.tolist(),
        "scale": scale.tolist(),
        "fd_step": fd_step,
        "fd_step_meaning": "central differences, step fd_step x each coordinate's range "
                           "along one stride of the orbit (scale)",
        "fd_step_check": step_check,
        "simulated": {"perturbation": perturbation, "seed": seed, "strides": n_strides,
                      "first_stride_counted": decay.first, "last_stride_counted": decay.last,
                      "floor": decay.floor, "distance": decay.distance.tolist(),
                      "periods_s": decay.periods.tolist()},
        "raw_loop": raw,
        "evaluations_of_P": pmap.evaluations,
        "wall_s": time.perf_counter() - t0,
        "config": cfg.name,
        "engine": scheme.as_dict(),
        "dt": pmap.engine.dt,
        "walk_s": walk_s,
    }
    if out is not None:
        save_json(Path(out) / RESULT_FILE, result)
    return result


def _raw_loop(pmap: ReturnMap, fp: FixedPoint, scale: np.ndarray) -> dict:
    """The loop as it is (no located switches, on ``pmap``'s runner) from the fixed point
    for :data:`RAW_STRIDES` strides: how far its strikes stay from z* (scaled 2-norm)."""
    raw = ReturnMap(pmap.runner, pmap.section.engaged, located=False, t_max=pmap.t_max)
    z, dist, periods = fp.z, [], []
    for _ in range(RAW_STRIDES):
        z, T = raw.stride(z)
        dist.append(float(np.linalg.norm((z - fp.z) / scale)))
        periods.append(T)
    return {"note": "the loop without located switches, from z*: its strikes wander about "
                    "the orbit by the step-timing jumps of P (module docstring)",
            "distance": dist, "periods_s": periods}


#: The loops whose own return map (:class:`LoopMap`) main() sets beside the analysis:
#: (label, scheme; its switching located).
LOOP_MAPS: tuple[tuple[str, Scheme], ...] = (
    ("MuJoCo coupled RK4, located", Scheme(mode="coupled")),
    ("reference engine, located", Scheme(engine="reference")),
    ("MuJoCo native RK4, located", Scheme(mode="native")),
)


def main(out_dir: Path) -> int:
    """``taga-mj experiment floquet --out DIR``: :func:`run` into ``out_dir``, then the
    multipliers from the loop's own return map (:func:`loop_multipliers`) on each of
    :data:`LOOP_MAPS` beside them (``loop_maps`` in the file); a short summary on
    stdout; 0 on success, 1 if the orbit could not be analysed."""
    try:
        r = run(out=out_dir)
        loops = []
        for label, scheme in LOOP_MAPS:
            print(f"floquet: the loop's own return map, {label}", file=sys.stderr, flush=True)
            loops.append({"label": label, **loop_multipliers(r["config"], scheme=scheme)})
    except SectionError as e:
        print(f"floquet: {e}", file=sys.stderr)
        return 1
    r["loop_maps"] = loops
    save_json(Path(out_dir) / RESULT_FILE, r)
    top = ", ".join(f"{complex(a, b):.4f}" for a, b in r["multipliers"][:4])
    hds = r["half_decay_strides"]
    print(f"floquet ({r['config']}): period {r['period_s']:.6f} s, {r['dimension']} "
          f"coordinates, fixed-point residual {r['fixed_point_residual']:.1e}")
    print(f"  leading multipliers {top}")
    print(f"  max |multiplier| {r['max_abs']:.4f}: a perturbation halves in "
          + ("(never)" if hds is None else f"{hds:.2f} strides"))
    print(f"  simulated decay ratio per stride {r['simulated_decay_ratio']:.4f}")
    for lp in loops:
        lead = ", ".join(f"{complex(a, b):.4f}" for a, b in lp["multipliers"][:4])
        print(f"  loop's own map, {lp['label']}: period {lp['period_s']:.6f} s, max "
              f"|multiplier| {lp['max_abs']:.4f} ({lead}); residual "
              f"{lp['fixed_point_residual']:.1e}")
    print(f"  wall {r['wall_s'] + sum(lp['wall_s'] for lp in loops):.0f} s; "
          f"{Path(out_dir) / RESULT_FILE}")
    return 0
