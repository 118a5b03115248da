"""The return maps P(z) (:mod:`taga_mj.analysis.floquet`, "The return map"): this
package's own, on the loop with its switches held and located here (:class:`ReturnMap`),
and the loop's own located switching (:class:`LoopMap`); the walk from list K to the
section that each starts from."""

from __future__ import annotations

import dataclasses

import numpy as np

from ...config.params import Config
from ...errors import ConfigError
from ...model.body.ground import ContactLatch
from ...model.neural.controller import NeuralController
from ...sim import loop
from ...sim.engines.factory import Scheme
from ...sim.simulate import Runner, fall_reason, settled_state
from ...sim.state import SimState
from .crossing import Crossing, find_crossing
from .section import HEEL_R, TOE_R, Section, SectionError


#: The walk from list K before the section's first strike [s] (the default of
#: :func:`~taga_mj.analysis.floquet.stability.run` and of the walks here).
WALK_S = 60.0
#: The scheme of :func:`run` (and :func:`walk_to_section`): MuJoCo native RK4, the switches
#: located by this package; the loop's own return map (:class:`LoopMap`) is on the default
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
      located: restart the step grid at every touchdown and unloading (the package docstring);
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
    section). Nothing is interpolated and no step grid is restarted by this package: this
    is the loop's return map, against which :class:`ReturnMap` (this package's own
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


def right_touchdown(runner, st: SimState, t_min: float = 0.2, t_max: float = 3.0,
                   chunk: int = 100, points: tuple[int, ...] = (HEEL_R,)
                   ) -> tuple[SimState, int]:
    """The state the loop (``runner``, located switching) lands on at the next touchdown
    of one of the right foot's ``points`` (HEEL_R, TOE_R) with its other point free, at
    least ``t_min`` s after ``st`` (stepped in place, by ``chunk`` steps at a time), the
    point latched there; and which point landed. Raises :class:`SectionError` on a fall
    or when none comes in ``t_max``."""
    t0, n_c = st.t, st.c.shape[0]
    what = "right heel strike" if points == (HEEL_R,) else "right foot touchdown"
    rows: list = []
    while st.t - t0 < t_max:
        rows.clear()
        code = runner.advance(st, chunk, event_rows=rows)
        for r in rows:
            p = int(r[loop.EV_POINT])
            other = TOE_R if p == HEEL_R else HEEL_R
            if (p in points and r[loop.EV_ON] == 1.0
                    and r[loop.EV_ENGAGED + other] == 0.0 and r[loop.EV_T] - t0 >= t_min):
                latch = ContactLatch(r[loop.EV_ENGAGED:loop.EV_ENGAGED + 4] == 1.0,
                                     r[loop.EV_REST:loop.EV_REST + 4].copy())
                return SimState(float(r[loop.EV_T]), r[loop.EV_Q:loop.EV_QD].copy(),
                                r[loop.EV_QD:loop.EV_C].copy(),
                                r[loop.EV_C:loop.EV_C + n_c].copy(), latch), p
        if code != loop.RUNNING:
            raise SectionError(f"the stride fell before its strike: "
                               f"{fall_reason(st) or 'fell'} at t = {st.t:.3f} s")
    raise SectionError(f"no {what} within {t_max:g} s")


def loop_strike(runner, st: SimState, t_min: float = 0.2, t_max: float = 3.0,
                chunk: int = 100) -> SimState:
    """The state the loop lands on at the next right heel strike (heel first, the toe
    free): :func:`right_touchdown` of the heel."""
    return right_touchdown(runner, st, t_min, t_max, chunk)[0]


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


def walk_to_section(cfg: Config, walk_s: float = WALK_S, *, located: bool = True,
                    scheme: Scheme = SCHEME) -> tuple[ReturnMap, Crossing]:
    """Walk ``walk_s`` s from list K (:func:`taga_mj.sim.simulate.settled_state`), then on to
    the next right heel strike: the :class:`ReturnMap` of that strike's latch pattern
    (on the walk's runner) and the strike. ``scheme``: the engine (:data:`SCHEME`). The
    loop holds its switches (``sim.switching = "held"``, whatever ``cfg`` and the scheme
    say): this package locates them itself (the package docstring; the loop's own located
    switching is :class:`LoopMap`'s). Raises :class:`SectionError` when the walk falls."""
    runner, st = _settled(cfg, "held", walk_s, scheme)
    cr = find_crossing(runner, st, located=located)
    return ReturnMap(runner, cr.state.latch.engaged, located=located), cr
