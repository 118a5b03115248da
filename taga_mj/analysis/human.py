"""Human reference data shipped with the package (Fukuchi et al. 2018, CC BY 4.0).

See ``taga_mj/data/ATTRIBUTION.md`` for the files, their origin and the license.
Curves are on 0..100 % of the gait cycle from the side's own heel strike, in the
signs of clinical gait analysis (:mod:`taga_mj.analysis.clinical`): hip flexion, knee
flexion and ankle dorsiflexion positive [deg]; internal moments with hip flexor,
knee extensor and ankle plantarflexor positive [N m/kg]; GRF in body weights,
fore-aft positive forward.

Spreads. The joint angles are a group of 9 subjects (treadmill, 1.26 m/s): the
band is mean +- 1 SD. Moments and GRF exist here for one subject only (WBDS01,
overground, comfortable speed): the curve is the mean of the right and left sides
and the band spans the two sides; it is not a population spread.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from .cycles import N_PCT, Profile, grf_peaks, loading_flexion, resample_pct, swing_max

ATTRIBUTION = ("Data: Fukuchi, Fukuchi & Duarte (2018), PeerJ 6:e4640, figshare "
               "10.6084/m9.figshare.5722711, CC BY 4.0; subset and unit conversion by this "
               "project.")
LICENSE = "CC BY 4.0"

WBDS01_FILE = "fukuchi2018_WBDS01_overground_comfortable_sagittal.csv"
GROUP_FILE = "fukuchi2018_treadmill_1p26ms_9subj_angles_mean_sd.csv"
NORMATIVE_FILE = "normative_ranges.csv"

#: WBDS01's height [m] (the data README) and the leg length (greater-trochanter
#: height) as 0.530 of the height (Winter's anthropometric proportions); the group
#: files carry no heights, so this one leg length normalises every human value.
HUMAN_HEIGHT_M = 1.725
LEG_LENGTH_RATIO = 0.530
HUMAN_LEG_LENGTH_M = LEG_LENGTH_RATIO * HUMAN_HEIGHT_M
G_HUMAN = 9.81
#: Toe-off of the treadmill group [% cycle] (the group file's README).
GROUP_TOE_OFF_PCT = 62.0


@dataclass(frozen=True)
class HumanCurve:
    """A reference curve over the cycle: pct (101,), mean, lo, hi (101,), unit;
    ``band`` says what lo..hi is; ``source`` names the data."""

    name: str
    unit: str
    pct: np.ndarray
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    band: str
    source: str

    def sd_units(self, model: np.ndarray) -> np.ndarray:
        """(model - mean) / SD at each percent of the cycle, for a curve whose band is
        mean +- 1 SD (the group angles: SD = hi - mean); |z| <= 1 is within one SD."""
        return (np.asarray(model) - self.mean) / (self.hi - self.mean)


@dataclass(frozen=True)
class NormativeMetric:
    """A scalar reference value and the range it is compared against."""

    metric: str
    value: float
    low: float
    high: float
    unit: str
    basis: str
    source: str

    def contains(self, x: float) -> bool:
        return bool(math.isfinite(x) and self.low <= x <= self.high)


def _read_csv(name: str) -> list[dict[str, str]]:
    with resources.files("taga_mj").joinpath("data", name).open(newline="") as fh:
        return list(csv.DictReader(fh))


def _columns(name: str) -> dict[str, np.ndarray]:
    rows = _read_csv(name)
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@lru_cache(maxsize=1)
def wbds01() -> dict[str, np.ndarray]:
    """The WBDS01 file's columns (101 rows)."""
    return _columns(WBDS01_FILE)


@lru_cache(maxsize=1)
def group_angles() -> dict[str, np.ndarray]:
    """The treadmill group file's columns (51 rows, every 2 %)."""
    return _columns(GROUP_FILE)


WBDS01_SOURCE = "Fukuchi 2018, subject WBDS01, overground comfortable (~1.2 m/s)"
GROUP_SOURCE = "Fukuchi 2018, 9 subjects, treadmill 1.26 m/s"


@lru_cache(maxsize=1)
def curves() -> dict[str, HumanCurve]:
    """The reference curves by name: hip, knee, ankle (angles, group mean +- SD);
    moment_hip, moment_knee, moment_ankle, grf_vertical, grf_fore_aft (WBDS01, mean
    of the sides, band = the two sides); pelvis_tilt, foot (WBDS01 angles)."""
    pct = np.linspace(0.0, 100.0, N_PCT)
    g = group_angles()
    out: dict[str, HumanCurve] = {}
    for key, col in (("hip", "hip_flex"), ("knee", "knee_flex"), ("ankle", "ankle_dorsi")):
        m = resample_pct(g["pct"], g[f"{col}_mean_deg"])
        sd = resample_pct(g["pct"], g[f"{col}_sd_deg"])
        out[key] = HumanCurve(key, "deg", pct, m, m - sd, m + sd, "mean +- 1 SD of 9 subjects",
                              GROUP_SOURCE)
    w = wbds01()
    two = (("moment_hip", "hip_mom", "N m/kg"), ("moment_knee", "knee_mom", "N m/kg"),
           ("moment_ankle", "ankle_mom", "N m/kg"), ("grf_vertical", "grf_vert", "BW"),
           ("grf_fore_aft", "grf_ap", "BW"))
    for key, col, unit in two:
        r, l = w[f"{col}_R_{_unit_suffix(unit)}"], w[f"{col}_L_{_unit_suffix(unit)}"]
        out[key] = HumanCurve(key, unit, pct, 0.5 * (r + l), np.minimum(r, l), np.maximum(r, l),
                              "right and left side of one subject", WBDS01_SOURCE)
    for key, cols in (("pelvis_tilt", ("pelvis_tilt_deg",)),
                      ("foot", ("foot_angle_R_deg", "foot_angle_L_deg"))):
        arr = np.array([w[c] for c in cols])
        out[key] = HumanCurve(key, "deg", pct, arr.mean(axis=0), arr.min(axis=0),
                              arr.max(axis=0), "right and left side of one subject"
                              if len(cols) > 1 else "one subject", WBDS01_SOURCE)
    return out


def _unit_suffix(unit: str) -> str:
    return {"N m/kg": "Nm_kg", "BW": "BW"}[unit]


def toe_off_pct(fy: np.ndarray, pct: np.ndarray, threshold: float = 0.02) -> float:
    """First % after mid-cycle where a vertical GRF curve falls below threshold [BW]."""
    idx = np.flatnonzero((fy < threshold) & (pct > 30.0))
    return float(pct[idx[0]]) if len(idx) else float("nan")


@lru_cache(maxsize=1)
def grf_landmarks() -> dict[str, dict[str, float]]:
    """:func:`taga_mj.analysis.cycles.grf_peaks` of WBDS01's right and left curves, with no
    collision window (humans show no collision spike, section 6)."""
    w = wbds01()
    out = {}
    for s in ("R", "L"):
        fy, fx = w[f"grf_vert_{s}_BW"], w[f"grf_ap_{s}_BW"]
        out[s] = grf_peaks(w["pct"], fy, fx, toe_off_pct(fy, w["pct"]), collision_pct=0.0)
    return out


@lru_cache(maxsize=1)
def normative() -> dict[str, NormativeMetric]:
    """The normative table: ``normative_ranges.csv`` plus metrics derived from it and
    from the curves (Froude-normalised speed and stride, double support, knee peak
    swing and loading flexion)."""
    rows = {r["metric"]: NormativeMetric(r["metric"], float(r["value"]), float(r["low"]),
                                         float(r["high"]), r["unit"], r["basis"], r["source"])
            for r in _read_csv(NORMATIVE_FILE)}
    L, sq = HUMAN_LEG_LENGTH_M, math.sqrt(G_HUMAN * HUMAN_LEG_LENGTH_M)
    sp, st, sf = rows["speed_mps"], rows["stride_length_m"], rows["stance_fraction"]
    leg = (f"L = {LEG_LENGTH_RATIO} x {HUMAN_HEIGHT_M} m = {L:.3f} m (WBDS01's height; "
           "leg-length spread not included)")
    rows["froude_speed"] = NormativeMetric(
        "froude_speed", sp.value / sq, sp.low / sq, sp.high / sq, "1",
        f"speed / sqrt(g L), {leg}", sp.source)
    rows["stride_per_leg_length"] = NormativeMetric(
        "stride_per_leg_length", st.value / L, st.low / L, st.high / L, "1",
        f"stride length / L, {leg}", st.source)
    rows["double_support_fraction"] = NormativeMetric(
        "double_support_fraction", 2 * sf.value - 1, 2 * sf.low - 1, 2 * sf.high - 1,
        "fraction of cycle", "2 x stance - 1 of the stance row (a symmetric gait); "
        "Perry & Burnfield ~0.20", sf.source)
    g = group_angles()
    knee, sd, pct = g["knee_flex_mean_deg"], g["knee_flex_sd_deg"], g["pct"]
    prof = Profile(pct, knee[None, :], "deg")
    for key, value, what in (
            ("knee_peak_swing_flexion_deg", swing_max(prof, GROUP_TOE_OFF_PCT),
             "treadmill group mean peak in swing"),
            ("knee_loading_flexion_deg", loading_flexion(prof, GROUP_TOE_OFF_PCT),
             "treadmill group mean loading-response peak")):
        i = int(np.flatnonzero(knee == value)[0])      # the same definitions as the model's
        extra = "; WBDS01 65.5-67.6" if key.startswith("knee_peak") else ""
        rows[key] = NormativeMetric(
            key, float(value), float(value - 2 * sd[i]), float(value + 2 * sd[i]), "deg",
            f"{what} +- 2 SD (SD {sd[i]:.1f} at {pct[i]:.0f} %){extra}", GROUP_SOURCE)
    return rows
