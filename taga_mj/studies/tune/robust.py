"""The human objective's robustness terms (``taga-mj tune human --robust``; the package
docstring, "Objectives"): a walking candidate's gait is pushed and started from
perturbed initial conditions, and what it does not survive counts, so that a fit to
people cannot buy its angles with a fragile gait.

Pushes (:func:`taga_mj.studies.pushmap.push`)
    A forward push of :data:`PUSH_NS` on the HAT at each of :data:`PUSH_PHASES`
    (percent of the cycle after a right heel strike), from the walk's end state, the
    strike predicted from the walk's last right heel strike and its steady period; each
    run :data:`PUSH_AFTER` s past the push. The default configuration survives a larger
    forward push than PUSH_NS at each of the push map's 20 phases (12.7 N s at its
    weakest, ``docs/data/human/robustness.json``).

Starts (:func:`taga_mj.studies.robustness.perturbed_start`)
    :data:`SPREADS` seeded perturbations of list K (angles N(0, :data:`SPREAD_SIGMA`)
    rad, rates 10 times that in rad/s; the robustness study's seeds 0..SPREADS-1),
    each walked :data:`SPREAD_HORIZON` s; one reaches the candidate's cycle when it walks
    with its period within 1 % of the candidate's (:func:`~taga_mj.studies.robustness.same_cycle`).

Terms
    ``push_failed`` and ``spread_failed``: the fraction of the pushes not survived and
    of the starts that do not reach the cycle, each weighted by
    :data:`~taga_mj.studies.tune.objectives.ROBUST_WEIGHTS` (4: every failure of four costs 1, as much as a joint one SD off over the whole
    cycle). A walking candidate costs about twice its walk with them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...analysis.gait import right_heel_strikes
from ...config.params import Config
from ...model.neural.controller import NeuralController
from ...sim.engines.factory import Scheme
from .. import pushmap, robustness

#: The forward push [N s] and its phases [% of the cycle after a right heel strike].
PUSH_NS = 10.0
PUSH_PHASES = (0.0, 25.0, 50.0, 75.0)
#: Each push's run past the push [s].
PUSH_AFTER = 8.0
#: The perturbed starts: their number, size [rad] and walk [s].
SPREADS = 4
SPREAD_SIGMA = 0.02
SPREAD_HORIZON = 15.0


def next_strike(res, period: float) -> float:
    """The first right heel strike at or after the end of the walk ``res``, predicted
    from its last one and the steady ``period``."""
    s = right_heel_strikes(res)
    t_end = float(res.final.t)
    return float(s[-1] + math.ceil((t_end - s[-1]) / period) * period)


def robustness_terms(cfg: Config, scheme: Scheme, res, period: float) -> dict[str, Any]:
    """The robustness terms of a walking candidate ``cfg`` (its walk ``res`` on
    ``scheme``, steady period ``period`` [s]), and for the record each push's and
    start's outcome (``pushes``, ``spreads``)."""
    t_strike = next_strike(res, period)
    pushes = []
    for phase in PUSH_PHASES:
        r = pushmap.push(scheme.make_engine(cfg), NeuralController(cfg), res.final, t_strike,
                         period, phase, PUSH_NS, PUSH_AFTER)
        pushes.append(bool(r["survives"]))
    setup = robustness.Setup(scheme=scheme, horizon=SPREAD_HORIZON)
    spreads = []
    for seed in range(SPREADS):
        r = robustness.walks(robustness.perturbed_start(cfg, SPREAD_SIGMA, seed), setup)
        spreads.append(robustness.same_cycle(r, period))
    return {"push_failed": 1.0 - float(np.mean(pushes)),
            "spread_failed": 1.0 - float(np.mean(spreads)),
            "pushes": pushes, "spreads": spreads}
