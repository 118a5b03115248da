"""Gait events and cycles, signals over the cycle (profiles), and the helpers that
compare curves and find their peaks and phases.

Gait events and cycle definitions are those of :mod:`taga_mj.analysis.gait` (heel
strike, toe-off, cycle = right strike to right strike, steady = cycles that start after
``gait.TRANSIENT_S``); nothing here re-defines them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import gait
from .clinical import foot_grf
from .run import Run


#: Points of a cycle normalised to 0..100 % (the human data's 101 rows).
N_PCT = 101
#: The collision window after heel strike, % of the cycle, where the model's
#: impulsive heel and forefoot contact forces fall (section 6); the human-like GRF
#: peaks are taken after it. Human first vertical peaks lie at 12-15 %.
COLLISION_WINDOW_PCT = 10.0
#: Minimum prominence of a vertical-GRF peak counted by :func:`count_peaks` [BW].
PEAK_PROMINENCE_BW = 0.1
#: Cycles from the end of a run used as its limit cycle (convergence, Fig. 8).
REFERENCE_CYCLES = 5
#: A cycle has converged when its RMS distance from the limit cycle is below this
#: fraction of the limit cycle's range (each of angle and rate).
CONVERGENCE_TOL = 0.05


# -- events and cycles --------------------------------------------------------------

@dataclass(frozen=True)
class Events:
    """Gait events of a run (from :func:`taga_mj.analysis.gait.foot_events`).

    Attributes:
      strike, toe_off: side ("r", "l") -> (k,) event times [s].
      cycles: (m, 2) start and end time of every right-strike-to-right-strike cycle.
      steady: (m,) bool, the cycles that count (start after ``gait.TRANSIENT_S``, or
        all cycles of a run shorter than that, as in :func:`taga_mj.analysis.gait.gait_metrics`).
      resolution: the time grid of the events [s] (the step, or the record interval).
    """

    strike: dict[str, np.ndarray]
    toe_off: dict[str, np.ndarray]
    cycles: np.ndarray
    steady: np.ndarray
    resolution: float

    @property
    def steady_cycles(self) -> np.ndarray:
        return self.cycles[self.steady]


def events_from_loaded(t: np.ndarray, loaded: np.ndarray, *, t_end: float | None = None,
                       transient: float = gait.TRANSIENT_S) -> Events:
    """:class:`Events` from (n, 4) heel/toe load flags at times t."""
    ev = {s: gait.foot_events(t, loaded, s) for s in ("r", "l")}
    rs = ev["r"].strike_t
    cycles = np.stack([rs[:-1], rs[1:]], axis=1) if len(rs) > 1 else np.zeros((0, 2))
    t_end = float(t[-1]) if t_end is None else t_end
    steady = cycles[:, 0] >= transient if t_end > transient else np.ones(len(cycles), bool)
    res = float(np.median(np.diff(t))) if len(t) > 1 else float("nan")
    return Events({s: ev[s].strike_t for s in ev}, {s: ev[s].toe_off_t for s in ev},
                  cycles, steady, res)


def run_events(run: Run, *, transient: float = gait.TRANSIENT_S) -> Events:
    """Gait events of a run, timed from its latch events at the integration step
    (as :func:`taga_mj.analysis.gait.run_metrics` does), else from the recorded forces."""
    t = run.t
    ce = run.arrays.get("contact_events")
    ci = run.arrays.get("contact_initial")
    if ce is not None and ci is not None and len(t) > 1:
        dt = run.dt
        t0 = float(t[0])
        tf = t0 + np.arange(int(round((t[-1] - t0) / dt)) + 1) * dt
        loaded = gait.loaded_from_events(ci, ce, tf)
        return events_from_loaded(tf, loaded, t_end=float(t[-1]), transient=transient)
    return events_from_loaded(t, gait.loaded_from_forces(run["F_g"]), transient=transient)


def normalise_cycles(t: np.ndarray, x: np.ndarray, cycles: np.ndarray,
                     n_points: int = N_PCT) -> np.ndarray:
    """Resample x (n, ...) over each cycle (start, end) onto n_points from 0 to 100 %
    (linear interpolation in time): (n_cycles, n_points, ...)."""
    x = np.asarray(x, dtype=float)
    flat = x.reshape(len(t), -1)
    s = np.linspace(0.0, 1.0, n_points)
    out = np.empty((len(cycles), n_points, flat.shape[1]))
    for k, (a, b) in enumerate(cycles):
        tt = a + s * (b - a)
        for j in range(flat.shape[1]):
            out[k, :, j] = np.interp(tt, t, flat[:, j])
    return out.reshape((len(cycles), n_points) + x.shape[1:])


@dataclass(frozen=True, eq=False)
class Profile:
    """A signal over the gait cycle: pct (p,), cycles (k, p), mean and sd (p,); unit.

    ``spread``, when given, replaces the SD over ``cycles`` (the fine GRF cycles
    take the spread of the record's many cycles).
    """

    pct: np.ndarray
    cycles: np.ndarray
    unit: str
    spread: np.ndarray | None = None

    @property
    def mean(self) -> np.ndarray:
        return self.cycles.mean(axis=0)

    @property
    def sd(self) -> np.ndarray:
        if self.spread is not None:
            return self.spread
        return self.cycles.std(axis=0) if len(self.cycles) > 1 else np.zeros(self.cycles.shape[1])


def profile(t: np.ndarray, x: np.ndarray, cycles: np.ndarray, unit: str,
            n_points: int = N_PCT) -> Profile:
    """:class:`Profile` of a 1-D signal x (n,) over the given cycles."""
    if len(cycles) == 0:
        raise ValueError("no complete gait cycle in the run (two right heel strikes needed)")
    return Profile(np.linspace(0.0, 100.0, n_points),
                   normalise_cycles(t, np.asarray(x)[:, None], cycles, n_points)[..., 0], unit)


def cycle_phases(ev: Events, cycles: np.ndarray | None = None) -> dict[str, float]:
    """Mean timing of the events within the (steady) cycles, % of the cycle:
    toe_off_l (end of the initial double support), strike_l, toe_off_r (end of
    right stance), and the derived double_support (initial + terminal) and
    stance_r; plus period_s. NaN where an event is missing."""
    cycles = ev.steady_cycles if cycles is None else cycles
    keys = ("toe_off_l", "strike_l", "toe_off_r")
    acc: dict[str, list[float]] = {k: [] for k in keys}
    for a, b in cycles:
        for k, times in (("toe_off_l", ev.toe_off["l"]), ("strike_l", ev.strike["l"]),
                         ("toe_off_r", ev.toe_off["r"])):
            inside = times[(times > a) & (times < b)]
            acc[k].append(100.0 * (inside[0] - a) / (b - a) if len(inside) else np.nan)
    out = {k: float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
           for k, v in acc.items()}
    out["stance_r"] = out["toe_off_r"]
    out["double_support"] = out["toe_off_l"] + (out["toe_off_r"] - out["strike_l"])
    out["period_s"] = float(np.mean(cycles[:, 1] - cycles[:, 0])) if len(cycles) else float("nan")
    return out


# -- curve comparison -------------------------------------------------------------------

def rms_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Root-mean-square of a - b over the points."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    return float(np.sqrt(np.mean(d * d)))


def pearson_r(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of a and b (NaN if either is constant)."""
    a = np.asarray(a, dtype=float) - np.mean(a)
    b = np.asarray(b, dtype=float) - np.mean(b)
    den = math.sqrt(float(a @ a) * float(b @ b))
    return float(a @ b / den) if den > 0 else float("nan")


def resample_pct(pct: np.ndarray, y: np.ndarray, n_points: int = N_PCT) -> np.ndarray:
    """y given at pct (0..100) resampled linearly onto n_points from 0 to 100 %."""
    return np.interp(np.linspace(0.0, 100.0, n_points), pct, y)


# -- peaks and phases ---------------------------------------------------------------

def _window(pct: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return (pct >= lo) & (pct <= hi)


def _argext(pct, y, lo, hi, fn):
    m = _window(pct, lo, hi)
    if not m.any():
        return float("nan"), float("nan")
    idx = np.flatnonzero(m)
    i = idx[fn(y[idx])]
    return float(y[i]), float(pct[i])


def grf_peaks(pct: np.ndarray, fy: np.ndarray, fx: np.ndarray, toe_off_pct: float, *,
              collision_pct: float = COLLISION_WINDOW_PCT) -> dict[str, float]:
    """The GRF landmarks of one foot's stance, from its curves over the cycle.

    Args:
      pct: (p,) % of the cycle (heel strike at 0); fy, fx: vertical and fore-aft
        force [BW] at pct; toe_off_pct: end of stance [%].
      collision_pct: the collision window [0, collision_pct] (section 6).
    Returns:
      ``collision_vertical`` (max fy in the window) and ``collision_fore_aft_max``,
      ``collision_fore_aft_min``; then, after the window: ``first_peak`` (max fy up to
      mid-stance), ``second_peak`` (max fy from mid-stance to toe-off), ``trough``
      (min fy between the two peaks), ``braking_peak`` (min fx up to mid-stance),
      ``propulsive_peak`` (max fx after it); each value with a ``*_pct`` time.
    """
    pct, fy, fx = (np.asarray(a, dtype=float) for a in (pct, fy, fx))
    mid = 0.5 * toe_off_pct
    out: dict[str, float] = {}

    def put(name, v):
        out[name], out[name + "_pct"] = v

    put("collision_vertical", _argext(pct, fy, 0.0, collision_pct, np.argmax))
    put("collision_fore_aft_max", _argext(pct, fx, 0.0, collision_pct, np.argmax))
    put("collision_fore_aft_min", _argext(pct, fx, 0.0, collision_pct, np.argmin))
    lo = collision_pct + 1e-9
    put("first_peak", _argext(pct, fy, lo, mid, np.argmax))
    put("second_peak", _argext(pct, fy, mid, toe_off_pct, np.argmax))
    a, b = out["first_peak_pct"], out["second_peak_pct"]
    if math.isfinite(a) and math.isfinite(b) and b > a:
        put("trough", _argext(pct, fy, a, b, np.argmin))
    else:
        out["trough"] = out["trough_pct"] = float("nan")
    put("braking_peak", _argext(pct, fx, lo, mid, np.argmin))
    put("propulsive_peak", _argext(pct, fx, mid, toe_off_pct, np.argmax))
    return out


def count_peaks(y: np.ndarray, prominence: float = PEAK_PROMINENCE_BW) -> np.ndarray:
    """Indices of the local maxima of y with at least this prominence
    (:func:`scipy.signal.find_peaks`); y is padded with its minimum at both ends
    so that a stance curve's peaks at its edges count."""
    y = np.asarray(y, dtype=float)
    pad = np.r_[y.min(), y, y.min()]
    from scipy.signal import find_peaks  # deferred: 1 s to import; every command imports this
    idx, _ = find_peaks(pad, prominence=prominence)
    return idx - 1


def phase_lag(x: np.ndarray, y: np.ndarray) -> float:
    """The lag of y behind x as a fraction of the period, in [-0.5, 0.5).

    x and y are one period of two periodic signals on the same uniform grid (the
    grid's last point not repeating the first); y(p) ~ x(p - lag). The lag
    maximises the circular cross-correlation, refined by a parabola through the
    peak and its neighbours.
    """
    x = np.asarray(x, dtype=float) - np.mean(x)
    y = np.asarray(y, dtype=float) - np.mean(y)
    n = len(x)
    c = np.fft.irfft(np.conj(np.fft.rfft(x)) * np.fft.rfft(y), n)   # c[k] = sum x[p] y[p+k]
    k = int(np.argmax(c))
    c0, c1, c2 = c[(k - 1) % n], c[k], c[(k + 1) % n]
    den = c0 - 2 * c1 + c2
    frac = 0.5 * (c0 - c2) / den if den != 0 else 0.0
    lag = ((k + frac) / n + 0.5) % 1.0 - 0.5
    return float(lag)


def periodic(profile_mean: np.ndarray) -> np.ndarray:
    """A cycle profile on 0..100 % without its last point (100 % repeats 0 %)."""
    return np.asarray(profile_mean)[:-1]


def rising_crossings(x: np.ndarray, level: float = 0.0) -> np.ndarray:
    """Indices i where x crosses ``level`` upwards between i-1 and i."""
    x = np.asarray(x, dtype=float)
    return np.flatnonzero((x[:-1] < level) & (x[1:] >= level)) + 1


def convergence_time(t: np.ndarray, x: np.ndarray, xd: np.ndarray, cycles: np.ndarray,
                     *, n_ref: int = REFERENCE_CYCLES, tol: float = CONVERGENCE_TOL
                     ) -> tuple[float, np.ndarray]:
    """When a phase-plane trajectory (x, xd) has settled onto its limit cycle.

    The limit cycle is the mean of the last ``n_ref`` cycles; each cycle's distance
    from it is the larger of the RMS differences of x and of xd, each divided by
    the limit cycle's range. Returns (the start time of the first cycle from which
    on every cycle is within ``tol``, NaN if none; the (k,) distances).
    """
    if len(cycles) < n_ref + 1:
        return float("nan"), np.zeros(0)
    X = normalise_cycles(t, np.stack([x, xd], axis=1), cycles)     # (k, p, 2)
    ref = X[-n_ref:].mean(axis=0)
    rng = np.ptp(ref, axis=0)
    d = np.sqrt(np.mean((X - ref) ** 2, axis=1)) / np.where(rng > 0, rng, 1.0)
    dist = d.max(axis=1)
    bad = np.flatnonzero(dist >= tol)
    if len(bad) == 0:
        return float(cycles[0, 0]), dist
    k = bad[-1] + 1
    return (float(cycles[k, 0]) if k < len(cycles) else float("nan")), dist


def peaks_per_cycle(run: Run, ev: Events, side: str = "r",
                    cycles: np.ndarray | None = None) -> dict[str, float]:
    """:func:`grf_peaks` of each cycle on the run's own samples (not a resampled
    grid, so that short spikes keep their height), averaged over the cycles."""
    cycles = ev.steady_cycles if cycles is None else cycles
    g = foot_grf(run["F_g"], run.weight)[side]
    t = run.t
    toe = ev.toe_off[side]
    per: list[dict[str, float]] = []
    for a, b in cycles:
        m = (t >= a) & (t < b)
        to = toe[(toe > a) & (toe < b)]
        if not m.any() or not len(to):
            continue
        pct = 100.0 * (t[m] - a) / (b - a)
        per.append(grf_peaks(pct, g[m, 1], g[m, 0], 100.0 * (to[0] - a) / (b - a)))
    if not per:
        return {}
    return {k: float(np.nanmean([p[k] for p in per])) for k in per[0]}


def loading_flexion(p: Profile, toe_off_pct: float) -> float:
    """The knee's loading-response flexion: the largest local maximum of the mean
    profile strictly inside (0, mid-stance); NaN if there is none (a knee that only
    extends after heel strike)."""
    y = p.mean
    inner = np.flatnonzero((p.pct > 0.0) & (p.pct < 0.5 * toe_off_pct))
    inner = inner[(inner > 0) & (inner < len(y) - 1)]
    peaks = inner[(y[inner] > y[inner - 1]) & (y[inner] >= y[inner + 1])]
    return float(y[peaks].max()) if len(peaks) else float("nan")


def swing_max(p: Profile, toe_off_pct: float) -> float:
    m = p.pct >= toe_off_pct
    return float(p.mean[m].max()) if m.any() else float("nan")
