"""The crossing search of located switching (taga_mj.sim.crossing) on functions whose roots
are known: each search ends past the root and within TOL_T of it, in few trials where the
function is smooth, within MAX_ITER where it is flat at the root; the loop's own search
(taga_mj.sim.loop.locate_crossing) drives the same bracket."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taga_mj.sim import crossing as X
from taga_mj.sim.switching import TOL_T


def _search(g, h: float) -> tuple[float, int]:
    """The bracket's protocol as :func:`taga_mj.sim.loop.locate_crossing` follows it, for
    one function g of the time from the sub-step's start (a crossing of 0 in (0, h)):
    (the far end hi the search lands on, the trials it took)."""
    br = X.new_bracket()
    g0 = g(0.0)
    X.bracket_start(br, h, g0, g(h))
    trials = 0
    for _ in range(X.MAX_ITER):
        tau = X.bracket_trial(br)
        if tau < 0.0:
            break
        trials += 1
        f = g(tau)
        if (f > 0.0) != (g0 > 0.0):               # past the crossing
            X.bracket_drop_hi(br, tau)
            if X.bracket_past(br, f):
                break
        else:
            X.bracket_before(br, tau, f)
    return float(br[X.HI]), trials


CASES = [
    # (name, g, h, root, most trials, how far past the root it may land in TOL_T)
    ("linear", lambda t: 2.0e-4 - t, 2.5e-4, 2.0e-4, 3, 1.0),
    ("cosine", lambda t: math.cos(1e4 * t) - 0.5, 2.5e-4, math.pi / 3e4, 8, 1.0),
    ("rising exponential", lambda t: math.expm1(4e4 * t) - 1.0, 2.5e-4, math.log(2.0) / 4e4,
     10, 1.0),
    ("a touchdown", lambda t: 0.004 - 20.0 * t - 0.5 * 9.81 * t * t, 2.5e-4,
     (-20.0 + math.sqrt(400.0 + 2 * 9.81 * 0.004)) / 9.81, 6, 1.0),
    # where the function is flat at its root (a grazing touchdown) or kinked there, the
    # residual test's secant is steeper than the function past the root: the search still
    # lands past it, a few TOL_T away instead of one
    ("flat at the root (cubic)", lambda t: (1.3e-4 - t) ** 3 * 1e12, 2.5e-4, 1.3e-4,
     X.MAX_ITER, 10.0),
    ("a kink", lambda t: min(100.0 * (t - 0.7e-4), 1e-3 * (t - 0.7e-4)), 2.5e-4, 0.7e-4, 40,
     10.0),
    # exactly at the breakpoint up to a jump (MuJoCo's contact force: 0 until a heel
    # strikes, 46 N at the touchdown): bisection, as interpolation would not leave 0
    ("a jump from the breakpoint", lambda t: 0.0 if t < 1.1e-4 else 46.0 + 1e5 * (t - 1.1e-4),
     2.5e-4, 1.1e-4, 25, 1.0),
]


@pytest.mark.parametrize("name,g,h,root,most,past", CASES, ids=[c[0] for c in CASES])
def test_the_search_lands_past_the_root_within_the_tolerance(name, g, h, root, most, past):
    hi, trials = _search(g, h)
    assert root <= hi <= root + past * TOL_T, (name, hi - root)
    assert trials <= most, (name, trials)


def test_a_smooth_crossing_is_found_by_interpolation_not_bisection():
    # bisection alone would need log2(h / TOL_T) ~ 21 trials
    _, trials = _search(lambda t: math.cos(1e4 * t) - 0.5, 2.5e-4)
    assert trials < math.log2(2.5e-4 / TOL_T) / 2


def test_each_trial_stays_inside_the_bracket_and_it_shrinks():
    g = lambda t: math.expm1(4e4 * t) - 1.0                     # noqa: E731
    br = X.new_bracket()
    X.bracket_start(br, 2.5e-4, g(0.0), g(2.5e-4))
    width = br[X.HI] - br[X.LO]
    while True:
        tau = X.bracket_trial(br)
        if tau < 0.0:
            break
        assert br[X.LO] < tau < br[X.HI]
        f = g(tau)
        if f > 0.0:
            X.bracket_drop_hi(br, tau)
            done = X.bracket_past(br, f)
        else:
            X.bracket_before(br, tau, f)
            done = False
        assert br[X.HI] - br[X.LO] < width
        width = br[X.HI] - br[X.LO]
        assert br[X.F_LO] < 0.0 < br[X.F_HI]
        if done:
            break


def test_a_restart_keeps_the_bracket_and_forgets_its_history():
    br = X.new_bracket()
    X.bracket_start(br, 1e-4, -1.0, 1.0)
    X.bracket_before(br, 0.4e-4, -0.2)
    X.bracket_drop_hi(br, 0.6e-4)
    X.bracket_restart(br, -3.0, 2.0)              # another function crossed earlier
    assert (br[X.LO], br[X.HI]) == (0.4e-4, 0.6e-4)
    assert (br[X.F_LO], br[X.F_HI], br[X.W_LO], br[X.W_HI]) == (-3.0, 2.0, -3.0, 2.0)
    assert br[X.T_C] < 0.0 and br[X.SIDE] == 0.0 and br[X.RUN] == 0.0
    assert (br[X.T_P], br[X.F_P]) == (0.4e-4, -3.0)


def test_a_bracket_already_narrow_is_done_at_once():
    br = X.new_bracket()
    X.bracket_start(br, 0.5 * TOL_T, -1.0, 1.0)
    assert X.bracket_trial(br) == -1.0
    assert np.isfinite(br).all()
