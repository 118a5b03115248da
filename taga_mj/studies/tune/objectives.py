"""The search's objectives (:mod:`taga_mj.studies.tune`, "Walking" and "Objectives"):
the walking criteria and the penalty of a candidate that misses them, the ``paper``
objective (the distance to the published values) and the ``human`` one (the gait
against the human data), and the objective of a run record."""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from ...analysis import human
from ...analysis.comparison import compare_curve

#: The objectives (the package docstring, "Objectives").
OBJECTIVES = ("paper", "human")
#: A walk's cycle-period CV (last 10 steady strides) below this counts as converged.
CONVERGED_CV = 0.005
#: Every candidate that does not walk scores at least this (the package docstring, taga_mj.studies.tune).
FAIL = 1000.0
#: The objective of an evaluation that failed (an exception, a value out of range).
ERROR_OBJECTIVE = FAIL + 3.0
#: The walking criteria, in the order they are checked.
CRITERIA = ("survives", "walking", "converged", "heel_first", "state_order")
#: Weights of the human objective's terms (the package docstring).
HUMAN_WEIGHTS: dict[str, float] = {
    "hip": 1.0, "knee": 1.0, "ankle": 1.0, "grf_vertical": 1.0,
    "grf_first_peak": 1.0, "grf_collision": 1.0, "stance_fraction": 0.25, "double_support_fraction": 0.25, "speed_mps": 0.25,
    "cadence_steps_per_min": 0.25,
}
#: Weights of the robustness terms (``--robust``, :mod:`taga_mj.studies.tune.robust`): the
#: fraction of the pushes not survived and of the perturbed starts not reaching the cycle.
ROBUST_WEIGHTS: dict[str, float] = {"push_failed": 4.0, "spread_failed": 4.0}
#: The scale of the vertical-GRF terms [BW] (one subject's data carry no spread).
GRF_SCALE_BW = 0.1
#: The band of the vertical GRF's first (loading) peak [BW]: people's 1.0-1.2 and the
#: goal's upper end 1.25 (the ``grf_first_peak`` term is 0 inside it).
FIRST_PEAK_BAND_BW = (1.0, 1.25)
#: The joints of the angle terms: (model profile, human curve).
ANGLE_TERMS = (("hip", "hip_r"), ("knee", "knee_r"), ("ankle", "ankle_r"))
SCALAR_TERMS = ("stance_fraction", "double_support_fraction", "speed_mps",
                "cadence_steps_per_min")


def misses(m: Mapping[str, Any]) -> list[str]:
    """The walking criteria (:data:`CRITERIA`) that gait metrics ``m``
    (:func:`taga_mj.analysis.gait.run_metrics`) miss; [] for a walking candidate."""
    out = []
    if m.get("status") in ("fell", "diverged"):
        out.append("survives")
    elif m.get("status") != "walking":
        out.append("walking")
    cv = m.get("cycle_period_cv")
    if cv is None or not cv < CONVERGED_CV:
        out.append("converged")
    if not m.get("heel_first"):
        out.append("heel_first")
    if not m.get("state_sequence_ok"):
        out.append("state_order")
    return out


def penalty(m: Mapping[str, Any], duration: float) -> float:
    """0 for a walking candidate, else FAIL plus the grade of the package docstring (Walking)."""
    miss = misses(m)
    if not miss:
        return 0.0
    if "survives" in miss:
        t = float(m.get("t_end") or 0.0)
        return FAIL + 1.0 + (1.0 - min(max(t / duration, 0.0), 1.0))
    return FAIL + len(miss) / len(CRITERIA)


def distance(x: Sequence[float]) -> float:
    """The distance to the published values, sum_k x_k^2 (squared log-ratios)."""
    x = np.asarray(x, dtype=float)
    return float(x @ x)


def paper_objective(m: Mapping[str, Any], x: Sequence[float], duration: float) -> float:
    """The ``paper`` objective: :func:`distance` of x for a walking candidate, else
    :func:`penalty`."""
    p = penalty(m, duration)
    return distance(x) if p == 0.0 else p


def human_objective(m: Mapping[str, Any], terms: Mapping[str, float] | None,
                    duration: float) -> float:
    """The ``human`` objective: sum of HUMAN_WEIGHTS x terms for a walking candidate,
    and ROBUST_WEIGHTS x the robustness terms when ``terms`` has them (capped below
    FAIL; a non-finite term counts as the cap), else :func:`penalty`."""
    p = penalty(m, duration)
    if p != 0.0:
        return p
    cap = FAIL - 1.0
    total = sum(w * float(terms[k]) for k, w in HUMAN_WEIGHTS.items())
    total += sum(w * float(terms[k]) for k, w in ROBUST_WEIGHTS.items() if k in terms)
    return min(total, cap) if math.isfinite(total) else cap


def human_terms(ga) -> dict[str, float]:
    """The human objective's terms (:data:`HUMAN_WEIGHTS`) of a gait analysis
    (:class:`taga_mj.analysis.gait_analysis.GaitAnalysis`), and for the record each
    joint's RMS [deg], r and the fraction of the cycle within one SD (``<joint>_rms_deg``,
    ``<joint>_r``, ``<joint>_within_1sd``), the GRF's RMS [BW] and r, its first peak and
    collision spike [BW] (``grf_first_peak_bw``, ``grf_collision_bw``)."""
    H, N = human.curves(), human.normative()
    out: dict[str, float] = {}
    for joint, prof in ANGLE_TERMS:
        h, mean = H[joint], ga.profiles[prof].mean
        z = h.sd_units(mean)
        out[joint] = float(np.sqrt(np.mean(z * z)))
        out[f"{joint}_within_1sd"] = float(np.mean(np.abs(z) <= 1.0))
        out[f"{joint}_rms_deg"], out[f"{joint}_r"] = compare_curve(mean, h.mean)
    rms, r = compare_curve(ga.profiles["grf_vertical"].mean, H["grf_vertical"].mean)
    out["grf_vertical"] = rms / GRF_SCALE_BW
    out["grf_vertical_rms_bw"], out["grf_vertical_r"] = rms, r
    # the loading peak outside people's band, and a collision spike above it
    first = float(ga.peaks.get("first_peak", math.nan))
    spike = float(ga.peaks.get("collision_vertical", math.nan))
    lo, hi = FIRST_PEAK_BAND_BW
    out["grf_first_peak"] = (max(0.0, lo - first) + max(0.0, first - hi)) / GRF_SCALE_BW
    out["grf_collision"] = max(0.0, spike - first) / GRF_SCALE_BW
    if not (math.isfinite(first) and math.isfinite(spike)):
        out["grf_first_peak"] = out["grf_collision"] = math.nan
    out["grf_first_peak_bw"], out["grf_collision_bw"] = first, spike
    for k in SCALAR_TERMS:
        n = N[k]
        out[k] = abs(float(ga.scalars[k]) - n.value) / (0.5 * (n.high - n.low))
    return out


def objective_of(rec: Mapping[str, Any]) -> float:
    """The objective of a run record (:func:`taga_mj.studies.pool.execute`'s): the task's, or
    ERROR_OBJECTIVE for an evaluation that failed."""
    if rec.get("status") != "ok":
        return ERROR_OBJECTIVE
    v = (rec.get("result") or {}).get("objective")
    return float(v) if v is not None else ERROR_OBJECTIVE
