"""The model's gait against the human reference data (:mod:`taga_mj.analysis.human`):
the curve comparison (RMS difference and correlation of the mean cycles) and the scalar
comparison with the normative table."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import human
from .cycles import COLLISION_WINDOW_PCT, pearson_r, resample_pct, rms_difference
from .gait_analysis import GaitAnalysis


#: Model profile -> human curve, in the order of the comparison table; the last two
#: rows are informative (segment angles, WBDS01 only).
HUMAN_CURVES: tuple[tuple[str, str, str], ...] = (
    ("hip_r", "hip", "hip flexion"),
    ("knee_r", "knee", "knee flexion"),
    ("ankle_r", "ankle", "ankle dorsiflexion"),
    ("moment_hip_r", "moment_hip", "hip moment (flexor +)"),
    ("moment_knee_r", "moment_knee", "knee moment (extensor +)"),
    ("moment_ankle_r", "moment_ankle", "ankle moment (plantarflexor +)"),
    ("grf_vertical", "grf_vertical", "vertical GRF"),
    ("grf_fore_aft", "grf_fore_aft", "fore-aft GRF (+ forward)"),
    ("seg_pelvis", "pelvis_tilt", "pelvis anterior tilt"),
    ("seg_foot_r", "foot", "foot pitch (toe up +)"),
)


@dataclass(frozen=True)
class CurveComparison:
    """One row of the curve comparison: RMS difference and Pearson r of the model's
    mean cycle against the human mean (101 points, 0..100 %); ``offset`` the mean of
    model - human and ``rms_centred`` the RMS difference with it removed (the two
    neutral postures differ, see the module docstring); for the GRF also over the
    cycle outside the collision window (``rms_no_collision``, ``r_no_collision``)."""

    label: str
    model: str
    human: str
    unit: str
    rms: float
    r: float
    human_range: float
    model_range: float
    offset: float
    rms_centred: float
    rms_no_collision: float | None = None
    r_no_collision: float | None = None
    source: str = ""


def compare_curve(model: np.ndarray, human: np.ndarray, pct: np.ndarray | None = None,
                  *, exclude_below_pct: float | None = None) -> tuple[float, float]:
    """(RMS difference, Pearson r) of two curves on the same grid, optionally over
    pct > exclude_below_pct only."""
    model, human = np.asarray(model, dtype=float), np.asarray(human, dtype=float)
    if exclude_below_pct is not None:
        m = np.asarray(pct) > exclude_below_pct
        model, human = model[m], human[m]
    return rms_difference(model, human), pearson_r(model, human)


def human_comparison(ga: GaitAnalysis) -> list[CurveComparison]:
    """The comparison table of the model's mean cycle with the human curves."""
    H = human.curves()
    rows = []
    for mk, hk, label in HUMAN_CURVES:
        p, h = ga.profiles[mk], H[hk]
        m = p.mean if len(p.pct) == len(h.pct) else resample_pct(p.pct, p.mean)
        rms, r = compare_curve(m, h.mean)
        extra = {}
        if mk.startswith("grf"):
            after = compare_curve(m, h.mean, h.pct, exclude_below_pct=COLLISION_WINDOW_PCT)
            extra = dict(zip(("rms_no_collision", "r_no_collision"), after))
        offset = float(np.mean(m - h.mean))
        rows.append(CurveComparison(label, mk, hk, h.unit, rms, r, float(np.ptp(h.mean)),
                                    float(np.ptp(m)), offset, rms_difference(m - offset, h.mean),
                                    source=h.source, **extra))
    return rows


@dataclass(frozen=True)
class ScalarComparison:
    """One row of the scalar comparison with the normative table."""

    metric: str
    label: str
    unit: str
    model: float
    human: float
    low: float
    high: float
    within: bool
    basis: str


#: Scalar metric -> label, in the order of the table.
SCALAR_LABELS: tuple[tuple[str, str], ...] = (
    ("speed_mps", "speed"),
    ("cadence_steps_per_min", "cadence"),
    ("stride_length_m", "stride length"),
    ("froude_speed", "speed / sqrt(g L) (Froude)"),
    ("stride_per_leg_length", "stride length / L"),
    ("stance_fraction", "stance (of cycle)"),
    ("double_support_fraction", "double support (of cycle)"),
    ("knee_peak_swing_flexion_deg", "knee peak swing flexion"),
    ("knee_loading_flexion_deg", "knee loading-response flexion"),
    ("hip_rom_deg", "hip range of motion"),
    ("ankle_rom_deg", "ankle range of motion"),
    ("ankle_peak_plantarflexor_moment_Nm_kg", "ankle peak plantarflexor moment"),
    ("grf_first_peak_bw", "vertical GRF 1st (loading) peak"),
    ("grf_trough_bw", "vertical GRF mid-stance trough"),
    ("grf_second_peak_bw", "vertical GRF 2nd (push-off) peak"),
    ("grf_braking_peak_bw", "fore-aft GRF braking peak"),
    ("grf_propulsive_peak_bw", "fore-aft GRF propulsive peak"),
)


def scalar_comparison(ga: GaitAnalysis) -> list[ScalarComparison]:
    """The model's scalar metrics against :func:`taga_mj.analysis.human.normative`."""
    N = human.normative()
    rows = []
    for k, label in SCALAR_LABELS:
        n = N[k]
        v = ga.scalars.get(k, float("nan"))
        rows.append(ScalarComparison(k, label, n.unit, v, n.value, n.low, n.high,
                                     n.contains(v), n.basis))
    return rows
