"""The crossing search of located switching: where inside a step a switching function
(:mod:`taga_mj.sim.switching`) crosses its breakpoint.

The search keeps a bracket [lo, hi] of times from the sub-step's start, with the
function's value less the breakpoint at each end (f_lo <= 0 < f_hi or the reverse), and
proposes the next time to try (:func:`bracket_trial`): inverse quadratic interpolation
through the bracket's ends and the end point it last dropped, or the Illinois variant of
regula falsi where that falls outside the bracket or an end has been kept twice running,
bisection while an end lies on the breakpoint itself (a function at its breakpoint up to
a jump, as MuJoCo's contact force is up to a touchdown).
Each estimate is aimed ``AIM * TOL_T`` past the crossing, so that once the estimates have
converged a trial lands past it; the search ends when the bracket is ``TOL_T`` wide, or
when a trial past the crossing is within ``TOL_T / 2`` of it by the secant through the
last point tried (the residual test of :func:`bracket_past`). The caller tries each time
(a step of the model from the sub-step's start, :func:`taga_mj.sim.loop.step_located`) and
tells the bracket on which side it landed (:func:`bracket_past`,
:func:`bracket_before`); the arithmetic is here, apart from the model, so that it can be
checked on functions whose roots are known (``tests/test_crossing.py``).

The bracket is a float array (:data:`BRACKET`, :func:`new_bracket`), kept in the loop's
scratch arrays.
"""

from __future__ import annotations

import numpy as np

from ..jit import inline_kernel
from .switching import TOL_T

#: Trials per crossing at most (each halves the bracket at least every second one).
MAX_ITER = 80
#: Each estimate of a crossing is moved this many TOL_T later, so that once the estimates
#: have converged the trial lands past the crossing and the residual test ends the search
#: without a trial on the near side.
AIM = 0.25

#: The bracket's fields: its ends lo, hi [s] and the function less its breakpoint there
#: (f_lo, f_hi), the same as the Illinois variant weighs them (w_lo, w_hi), the end point
#: the bracket last dropped (t_c < 0: none yet, f_c), the last point tried (t_p, f_p), the
#: side the last trial moved (-1: lo, +1: hi, 0: none yet) and how many trials in a row
#: moved it.
BRACKET = ("lo", "hi", "f_lo", "f_hi", "w_lo", "w_hi", "t_c", "f_c", "t_p", "f_p", "side",
           "run")
LO, HI, F_LO, F_HI, W_LO, W_HI, T_C, F_C, T_P, F_P, SIDE, RUN = range(len(BRACKET))


def new_bracket() -> np.ndarray:
    """An empty bracket (:data:`BRACKET`)."""
    return np.zeros(len(BRACKET))


@inline_kernel
def bracket_start(br: np.ndarray, h: float, f_lo: float, f_hi: float) -> None:
    """The bracket [0, h] of a crossing, the function less its breakpoint f_lo at the
    sub-step's start and f_hi at its end (of opposite signs)."""
    br[LO] = 0.0
    br[HI] = h
    bracket_restart(br, f_lo, f_hi)
    br[T_P] = h
    br[F_P] = f_hi


@inline_kernel
def bracket_restart(br: np.ndarray, f_lo: float, f_hi: float) -> None:
    """The same bracket on another function (an earlier crossing of another was found
    inside it): its values at the ends, and no history."""
    br[F_LO] = f_lo
    br[F_HI] = f_hi
    br[W_LO] = f_lo
    br[W_HI] = f_hi
    br[T_C] = -1.0
    br[F_C] = 0.0
    br[T_P] = br[LO]
    br[F_P] = f_lo
    br[SIDE] = 0.0
    br[RUN] = 0.0


@inline_kernel
def bracket_trial(br: np.ndarray) -> float:
    """The next time to try (-1.0: the bracket is TOL_T wide, the search is done)."""
    lo, hi = br[LO], br[HI]
    if hi - lo <= TOL_T:
        return -1.0
    flo, fhi, t_c, f_c = br[F_LO], br[F_HI], br[T_C], br[F_C]
    if flo == 0.0 or fhi == 0.0:
        # an end on the breakpoint itself: a function that sits exactly at its breakpoint
        # up to a jump (MuJoCo's contact force, 0 until a touchdown). Interpolation would
        # propose that end again and creep from it by TOL_T / 2 a trial; bisect instead
        tau = 0.5 * (lo + hi)
        if tau - lo < 0.5 * TOL_T:
            tau = lo + 0.5 * TOL_T
        return tau
    tau = -1.0
    if t_c >= 0.0 and f_c != flo and f_c != fhi and flo != fhi:
        # inverse quadratic interpolation through the bracket's ends and the point it
        # last dropped
        tau = (lo * fhi * f_c / ((flo - fhi) * (flo - f_c))
               + hi * flo * f_c / ((fhi - flo) * (fhi - f_c))
               + t_c * flo * fhi / ((f_c - flo) * (f_c - fhi)))
    if not (lo < tau < hi) or br[RUN] >= 2.0:
        wlo, whi = br[W_LO], br[W_HI]
        tau = (lo * whi - hi * wlo) / (whi - wlo) if whi != wlo else 0.5 * (lo + hi)
    tau += AIM * TOL_T                 # a converged estimate lands past the crossing
    if not (lo < tau < hi):
        tau = 0.5 * (lo + hi)
    if tau - lo < 0.5 * TOL_T:
        tau = lo + 0.5 * TOL_T
    elif hi - tau < 0.5 * TOL_T:
        tau = hi - 0.5 * TOL_T
    return tau


@inline_kernel
def bracket_drop_hi(br: np.ndarray, tau: float) -> None:
    """A trial at tau landed past the crossing (of some function): hi moves to tau; the
    caller then tells its value (:func:`bracket_past`) or restarts the bracket on the
    function that crossed earlier (:func:`bracket_restart`)."""
    br[T_C] = br[HI]
    br[F_C] = br[F_HI]
    br[HI] = tau


@inline_kernel
def bracket_past(br: np.ndarray, f: float) -> bool:
    """After :func:`bracket_drop_hi`: the function less its breakpoint at the new hi is
    f. True when hi is within TOL_T / 2 of the crossing by the secant through the last
    point tried (the residual test: the search is done)."""
    hi = br[HI]
    br[F_HI] = f
    br[W_HI] = f
    slope = (f - br[F_P]) / (hi - br[T_P]) if hi != br[T_P] else 0.0
    if abs(f) <= 0.5 * TOL_T * abs(slope):
        return True
    br[T_P] = hi
    br[F_P] = f
    if br[SIDE] == 1.0:
        br[W_LO] *= 0.5
        br[RUN] += 1.0
    else:
        br[RUN] = 1.0
    br[SIDE] = 1.0
    return False


@inline_kernel
def bracket_before(br: np.ndarray, tau: float, f: float) -> None:
    """A trial at tau landed before the crossing, the function less its breakpoint there
    f: lo moves to tau."""
    br[T_C] = br[LO]
    br[F_C] = br[F_LO]
    br[LO] = tau
    br[F_LO] = f
    br[W_LO] = f
    br[T_P] = tau
    br[F_P] = f
    if br[SIDE] == -1.0:
        br[W_HI] *= 0.5
        br[RUN] += 1.0
    else:
        br[RUN] = 1.0
    br[SIDE] = -1.0
