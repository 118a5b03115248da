"""Gait-cycle analysis of a run: cycles, clinical angles, moments, powers, GRF.

Everything that turns a run's record (``trajectory.npz``, ``metrics.json``)
into the numbers and curves of clinical gait analysis is written here once;
:mod:`taga_mj.figures`, :mod:`taga_mj.claims` and :mod:`taga_mj.report` use it.
Gait events and cycle definitions are those of :mod:`taga_mj.gait` (heel strike,
toe-off, cycle = right strike to right strike, steady = cycles that start after
``gait.TRANSIENT_S``); nothing here re-defines them.

Conventions (the conversion from the paper's inertial angles, written once)
--------------------------------------------------------------------------
The paper's theta_i is clockwise from the forward horizontal, pi/2 vertical, the
segment axis (cos, -sin) running proximal -> distal (:mod:`taga_mj.body`).
Clinical angles, in degrees:

* **Segment angles** (Fig. 14A). Thigh and shank: inclination from the vertical,
  positive with the distal end forward, ``90 - theta``. Foot: pitch, positive toe
  up, ``theta_f0 - theta`` with theta_f0 = pi/2 - ``passive.ankle_neutral``
  (0.9948, the foot angle of eq. 28): 0 is the foot at the 0-degree ankle with a
  vertical shank; the printed alphas make the sole flat 0.57 deg toe-up of that
  (theta 0.9849, ERRATA 11). HAT and pelvis: forward lean / anterior tilt,
  positive with the upper end forward, ``theta - 90``.
* **Joint angles.** Hip flexion = thigh inclination + pelvis tilt =
  ``theta_pelvis - theta_thigh`` (the thigh against the pelvis); knee flexion =
  ``theta_shank - theta_thigh``; ankle dorsiflexion = ``theta_shank - theta_foot -
  ankle_neutral`` (= foot pitch - shank inclination; 0 = shank vertical with the
  foot at 0.9948, eq. 12's 0.5760 = pi/2 - 0.9948); trunk flexion =
  ``theta_hat - theta_pelvis``. These are :func:`taga_mj.passive.joint_angles`'
  d_j with the signs and offset of clinical gait analysis. The human data's 0 is
  each subject's own neutral standing posture (Visual3D), and its hip angle
  includes the pelvis' anatomical tilt (about 15 deg in the lab frame); the
  model's pelvis rests near 0.55 pi (9 deg anterior tilt, eq. 30), which its hip
  angle likewise includes.
* **Joint moments** are the net internal joint torques T_a + T_p (eq. 10's only
  torques at a joint) per kg of body mass. The paper plots extensor positive
  (Fig. 13, :data:`taga_mj.body.JOINTS`); clinical (and the human data) is hip
  flexor, knee extensor, ankle plantarflexor positive. :data:`CLINICAL_MOMENT_SIGN`
  converts: hip -1, knee +1, ankle +1 (plantarflexor = extensor); the trunk keeps
  extensor positive.
* **Joint powers** per kg, positive = generation: P_j = sum_i C_ij T_j
  dtheta_i/dt with C = :data:`taga_mj.body.JOINT_TORQUE_MAP` (the rate of work of
  joint torque j on the two segments it joins).
* **Ground reaction forces** per foot (heel + toe) in body weights (total mass
  times g of the configuration); x = fore-aft, positive forward (propulsive),
  y = vertical.

Sampling. A run records every ``sim.record_dt`` (5 ms by default); gait events
come from the latch events at the 0.25 ms step. The model's heel-strike spike
lasts a few ms, so 5 ms samples blunt it: :func:`fine_cycles` continues the run
from its saved end state (``state.npz``, already on the limit cycle) for a few
cycles recorded at every step, and the GRF peaks are read from that.
"""

from __future__ import annotations

import json
import zipfile
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from ..model.body import segments as B
from . import gait
from ..config.load import config_of_run
from ..config.params import Config

# -- constants of the analysis -----------------------------------------------------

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
#: Cycles recorded at every step by :func:`fine_cycles`.
FINE_CYCLES = 2
FINE_FILE = "fine_cycles.npz"

#: Clinical sign of each joint's moment relative to the paper's extensor-positive
#: torque (see the module docstring).
CLINICAL_MOMENT_SIGN: dict[str, float] = {"trunk": 1.0, "hip": -1.0, "knee": 1.0, "ankle": 1.0}
MOMENT_POSITIVE: dict[str, str] = {"trunk": "extensor", "hip": "flexor", "knee": "extensor",
                                   "ankle": "plantarflexor"}

_SIDE_SEG = {"r": {"thigh": B.THIGH_R, "shank": B.SHANK_R, "foot": B.FOOT_R},
             "l": {"thigh": B.THIGH_L, "shank": B.SHANK_L, "foot": B.FOOT_L}}
_HEEL = {"r": B.CONTACTS.index("heel_r"), "l": B.CONTACTS.index("heel_l")}
_TOE = {"r": B.CONTACTS.index("toe_r"), "l": B.CONTACTS.index("toe_l")}


# -- a run --------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Run:
    """A run's record: the arrays of ``trajectory.npz`` and its ``metrics.json``.

    Attributes:
      arrays: name -> array (see :meth:`taga_mj.simulate.SimResult.arrays`).
      metrics: the metrics dict; cfg: its configuration; path: the run folder.
    """

    arrays: Mapping[str, np.ndarray]
    metrics: Mapping
    cfg: Config
    path: Path | None = None

    def __getitem__(self, k: str) -> np.ndarray:
        return self.arrays[k]

    def __contains__(self, k: str) -> bool:
        return k in self.arrays

    @property
    def t(self) -> np.ndarray:
        return self.arrays["t"]

    @property
    def theta(self) -> np.ndarray:
        """(n, 8) inertial angles."""
        return self.arrays["q"][:, B.TH]

    @property
    def dtheta(self) -> np.ndarray:
        return self.arrays["qd"][:, B.TH]

    @property
    def mass(self) -> float:
        """Total body mass [kg] (sum of the segments, list J(a))."""
        return B.Geometry.from_params(self.cfg.body).total_mass

    @property
    def weight(self) -> float:
        """Body weight [N]."""
        return self.mass * self.cfg.body.g

    @property
    def dt(self) -> float:
        return self.cfg.sim.dt


def load_run(run_dir: str | Path) -> Run:
    """Read ``run_dir/trajectory.npz`` and ``run_dir/metrics.json``."""
    run_dir = Path(run_dir)
    for f in ("trajectory.npz", "metrics.json"):
        if not (run_dir / f).exists():
            raise FileNotFoundError(f"{run_dir / f} not found; make it with "
                                    f"`taga-mj walk --out {run_dir}`")
    from ..errors import ConfigError
    try:
        with np.load(run_dir / "trajectory.npz") as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ConfigError(f"{run_dir / 'trajectory.npz'}: not a readable .npz file (truncated "
                          f"or damaged? {e})") from None
    for k in ("t", "q", "qd", "F_g"):
        if k not in arrays:
            raise ConfigError(f"{run_dir / 'trajectory.npz'}: not a taga-mj trajectory (no "
                              f"'{k}'; write one with taga-mj walk)")
    try:
        metrics = json.loads((run_dir / "metrics.json").read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(f"{run_dir / 'metrics.json'}: not valid JSON ({e})") from None
    if not isinstance(metrics, dict):
        raise ConfigError(f"{run_dir / 'metrics.json'}: not a taga-mj metrics file")
    return Run(arrays, metrics, config_of_run(metrics), run_dir)


# -- clinical conventions (module docstring) ---------------------------------------

def neutral_foot_angle(cfg: Config) -> float:
    """theta_f0 = pi/2 - ankle_neutral: the foot angle of a 0-degree ankle with a
    vertical shank (0.9948 for eq. 12's 0.5760)."""
    return math.pi / 2 - cfg.passive.ankle_neutral


def segment_angles(theta: np.ndarray, cfg: Config) -> dict[str, np.ndarray]:
    """Clinical segment angles [deg] from inertial angles theta (..., 8).

    Returns hat (forward lean), pelvis (anterior tilt), thigh_r/l, shank_r/l
    (inclination, distal end forward positive), foot_r/l (pitch, toe up positive).
    """
    th = np.asarray(theta, dtype=float)
    deg = np.degrees
    out = {"hat": deg(th[..., B.HAT] - math.pi / 2),
           "pelvis": deg(th[..., B.PELVIS] - math.pi / 2)}
    f0 = neutral_foot_angle(cfg)
    for s, seg in _SIDE_SEG.items():
        out[f"thigh_{s}"] = deg(math.pi / 2 - th[..., seg["thigh"]])
        out[f"shank_{s}"] = deg(math.pi / 2 - th[..., seg["shank"]])
        out[f"foot_{s}"] = deg(f0 - th[..., seg["foot"]])
    return out


def clinical_joint_angles(theta: np.ndarray, cfg: Config) -> dict[str, np.ndarray]:
    """Clinical joint angles [deg] from inertial angles theta (..., 8): trunk (flexion),
    hip_r/l (flexion), knee_r/l (flexion), ankle_r/l (dorsiflexion)."""
    th = np.asarray(theta, dtype=float)
    deg = np.degrees
    a0 = cfg.passive.ankle_neutral
    out = {"trunk": deg(th[..., B.HAT] - th[..., B.PELVIS])}
    for s, seg in _SIDE_SEG.items():
        out[f"hip_{s}"] = deg(th[..., B.PELVIS] - th[..., seg["thigh"]])
        out[f"knee_{s}"] = deg(th[..., seg["shank"]] - th[..., seg["thigh"]])
        out[f"ankle_{s}"] = deg(th[..., seg["shank"]] - th[..., seg["foot"]] - a0)
    return out


def _joint_kind(name: str) -> str:
    return name.split("_")[0]


def clinical_moments(T: np.ndarray, mass: float) -> dict[str, np.ndarray]:
    """Joint moments [N m/kg] in clinical signs from extensor-positive joint torques
    T (..., 7) (order :data:`taga_mj.body.JOINTS`): trunk extensor +, hip flexor +,
    knee extensor +, ankle plantarflexor +."""
    T = np.asarray(T, dtype=float)
    return {j: CLINICAL_MOMENT_SIGN[_joint_kind(j)] * T[..., k] / mass
            for k, j in enumerate(B.JOINTS)}


def joint_powers(T: np.ndarray, dtheta: np.ndarray, mass: float) -> dict[str, np.ndarray]:
    """Joint powers [W/kg], positive = generation: P_j = T_j sum_i C_ij dtheta_i
    (C = JOINT_TORQUE_MAP), from joint torques (..., 7) and segment rates (..., 8)."""
    rate = np.asarray(dtheta, dtype=float) @ B.JOINT_TORQUE_MAP      # (..., 7)
    P = np.asarray(T, dtype=float) * rate / mass
    return {j: P[..., k] for k, j in enumerate(B.JOINTS)}


def foot_grf(F_g: np.ndarray, weight: float) -> dict[str, np.ndarray]:
    """Ground reaction force of each foot (heel + toe) in body weights, from F_g
    (n, 4, 2): {"r": (n, 2), "l": (n, 2)}, columns fore-aft (+forward), vertical."""
    F = np.asarray(F_g, dtype=float)
    return {s: (F[:, _HEEL[s]] + F[:, _TOE[s]]) / weight for s in ("r", "l")}


# -- events and cycles --------------------------------------------------------------

@dataclass(frozen=True)
class Events:
    """Gait events of a run (from :func:`taga_mj.gait.foot_events`).

    Attributes:
      strike, toe_off: side ("r", "l") -> (k,) event times [s].
      cycles: (m, 2) start and end time of every right-strike-to-right-strike cycle.
      steady: (m,) bool, the cycles that count (start after ``gait.TRANSIENT_S``, or
        all cycles of a run shorter than that, as in :func:`taga_mj.gait.gait_metrics`).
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
    (as :func:`taga_mj.gait.run_metrics` does), else from the recorded forces."""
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
    from scipy.signal import find_peaks
    y = np.asarray(y, dtype=float)
    pad = np.r_[y.min(), y, y.min()]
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


# -- fine cycles (GRF peaks at the integration step) ------------------------------------

def make_engine(run: Run):
    """The engine a run was made with, from its metrics (engine, mode, integrator,
    contact)."""
    from ..sim.engines.factory import make_engine as factory
    name = str(run.metrics.get("engine", ""))
    if name == "reference":
        return factory(run.cfg, "reference")
    if name.startswith("mujoco"):
        eng = factory(run.cfg, "mujoco", mode=run.metrics.get("mode") or "native",
                      integrator=run.metrics.get("integrator") or "rk4",
                      contact=run.metrics.get("contact") or "paper")
        if eng.name != name:
            raise ValueError(f"cannot rebuild engine {name!r} (got {eng.name!r})")
        return eng
    raise ValueError(f"unknown engine {name!r} in metrics.json")


def make_controller(run: Run):
    if run.metrics.get("controller", "neural") == "passive":
        from ..model.torques import ZeroTorques
        return ZeroTorques()
    from ..model.neural.controller import NeuralController
    return NeuralController(run.cfg)


def fine_cycles(run: Run, *, n_cycles: int = FINE_CYCLES, cache: bool = True) -> Run | None:
    """The run continued from its end state (``state.npz``) for ``n_cycles`` + 1
    cycle periods, recorded at every integration step, or None when the run has no
    end state or no steady walking.

    :func:`taga_mj.simulate.simulate` continues bit-identically from a saved state;
    the end of a walking run is on its limit cycle, so these cycles stand for the
    steady cycles of the record at 0.25 ms. Cached in ``run_dir/fine_cycles.npz``
    (remade when state.npz is newer).
    """
    from ..files import save_npz
    from ..sim.simulate import load_state, simulate
    if run.path is None:
        return None
    state_file = run.path / "state.npz"
    period = run.metrics.get("cycle_period_s")
    if not state_file.exists() or run.metrics.get("status") != "walking" or not period:
        return None
    out = run.path / FINE_FILE
    if cache and out.exists() and out.stat().st_mtime >= state_file.stat().st_mtime:
        with np.load(out) as z:
            arrays = {k: z[k] for k in z.files}
        return Run(arrays, run.metrics, run.cfg, None)
    engine = make_engine(run)
    controller = make_controller(run)
    res = simulate(engine, controller, (n_cycles + 1) * float(period) + 0.1,
                   state=load_state(state_file), record_dt=run.cfg.sim.dt)
    keep = ("t", "F_g", "contact_events", "contact_initial")
    arrays = {k: v for k, v in res.arrays().items() if k in keep}
    if cache:
        save_npz(out, arrays)
    return Run(arrays, run.metrics, run.cfg, None)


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


# -- the analysis of a run ------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class GaitAnalysis:
    """Everything the figures, the claims and the report read.

    Attributes:
      run: the run; events: its gait events; cycles: the cycles used (steady).
      phases: :func:`cycle_phases` of those cycles.
      profiles: name -> :class:`Profile` (right side unless named _l): clinical joint
        angles (hip, knee, ankle, trunk), segment angles (seg_*), clinical moments
        (moment_*, N m/kg), powers (power_*, W/kg), joint torques in the paper's sign
        (T_a_*, T_p_*, T_*, N m), GRF (grf_vertical, grf_fore_aft, BW).
      fine: the fine continuation (or None) and its events.
      grf_source: "fine" (0.25 ms) or "record" (record_dt), where the GRF
        profiles and peaks come from.
      peaks: :func:`grf_peaks` averaged over cycles (from ``grf_source``);
        peaks_record: the same from the record's samples, for comparison.
      grf_fine: fine GRF profiles on a 0.1 % grid (plots), or None.
    """

    run: Run
    events: Events
    cycles: np.ndarray
    phases: dict[str, float]
    profiles: dict[str, Profile]
    fine: Run | None
    fine_events: Events | None
    grf_source: str
    peaks: dict[str, float]
    peaks_record: dict[str, float]
    grf_fine: dict[str, Profile] | None = None
    scalars: dict[str, float] = field(default_factory=dict)


def oscillator_state(run: Run, osc: str) -> tuple[np.ndarray, np.ndarray]:
    """An oscillator's phase-plane coordinates (Fig. 8): x = u_flexor - u_extensor
    and its rate, each (n,); osc is "trunk" or "{hip,knee,ankle}_{r,l}"."""
    from ..model.neural.rhythm import NEURONS
    joint, _, side = osc.partition("_")
    suffix = f"_{side}" if side else ""
    fl, ex = NEURONS.index(f"{joint}_flex{suffix}"), NEURONS.index(f"{joint}_ext{suffix}")
    u, du = run["u"], run["du"]
    return u[:, fl] - u[:, ex], du[:, fl] - du[:, ex]


def cycle_profiles(run: Run, cycles: np.ndarray, n_points: int = N_PCT) -> dict[str, Profile]:
    """The cycle profiles of :class:`GaitAnalysis` from a run's record."""
    t, th, dth = run.t, run.theta, run.dtheta
    P: dict[str, Profile] = {}
    for k, v in clinical_joint_angles(th, run.cfg).items():
        P[k] = profile(t, v, cycles, "deg", n_points)
    for k, v in segment_angles(th, run.cfg).items():
        P[f"seg_{k}"] = profile(t, v, cycles, "deg", n_points)
    T = run["T_a"] + run["T_p"]
    for k, v in clinical_moments(T, run.mass).items():
        P[f"moment_{k}"] = profile(t, v, cycles, "N m/kg", n_points)
    for k, v in joint_powers(T, dth, run.mass).items():
        P[f"power_{k}"] = profile(t, v, cycles, "W/kg", n_points)
    for j, name in enumerate(B.JOINTS):
        P[f"T_a_{name}"] = profile(t, run["T_a"][:, j], cycles, "N m", n_points)
        P[f"T_p_{name}"] = profile(t, run["T_p"][:, j], cycles, "N m", n_points)
        P[f"T_{name}"] = profile(t, T[:, j], cycles, "N m", n_points)
    for s, g in foot_grf(run["F_g"], run.weight).items():
        suffix = "" if s == "r" else "_l"
        P[f"grf_fore_aft{suffix}"] = profile(t, g[:, 0], cycles, "BW", n_points)
        P[f"grf_vertical{suffix}"] = profile(t, g[:, 1], cycles, "BW", n_points)
    return P


def analyse(run: Run, *, fine: bool = True) -> GaitAnalysis:
    """Analyse a run's steady cycles; with ``fine``, GRF peaks from
    :func:`fine_cycles` (when the run has an end state)."""
    ev = run_events(run)
    cycles = ev.steady_cycles
    if len(cycles) == 0:
        raise ValueError("no complete gait cycle in the run (two right heel strikes needed); "
                         f"status {run.metrics.get('status')!r}")
    phases = cycle_phases(ev, cycles)
    profiles = cycle_profiles(run, cycles)
    peaks_record = peaks_per_cycle(run, ev, "r", cycles)
    fr = fine_cycles(run) if fine else None
    fev, grf_fine, source, peaks = None, None, "record", peaks_record
    if fr is not None:
        fev = run_events(fr, transient=0.0)
        fc = fev.cycles
        if len(fc):
            source = "fine"
            peaks = peaks_per_cycle(fr, fev, "r", fc)
            g = foot_grf(fr["F_g"], fr.weight)["r"]
            grf_fine = {"grf_fore_aft": profile(fr.t, g[:, 0], fc, "BW", 1001),
                        "grf_vertical": profile(fr.t, g[:, 1], fc, "BW", 1001)}
            # the comparison curves (101 points) from the fine cycles' 0.1 % grid
            for k in grf_fine:
                profiles[k] = Profile(profiles[k].pct, grf_fine[k].cycles[:, ::10], "BW",
                                      spread=profiles[k].sd)
    ga = GaitAnalysis(run, ev, cycles, phases, profiles, fr, fev, source, peaks, peaks_record,
                      grf_fine)
    ga.scalars.update(scalar_metrics(ga))
    return ga


def leg_length(cfg: Config) -> float:
    """The model's leg length [m]: hip joint to sole standing straight (thigh and
    shank vertical, foot at the neutral angle theta_f0): 2 l_t + 2 l_s + the
    ankle's height above the lower of heel and toe."""
    off = B.foot_offsets(neutral_foot_angle(cfg), cfg.body)
    ankle_h = off["ankle"][1] - min(off["heel"][1], off["toe"][1])
    b = cfg.body
    return 2 * b.l_t + 2 * b.l_s + float(ankle_h)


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


def scalar_metrics(ga: GaitAnalysis) -> dict[str, float]:
    """The scalar gait metrics compared with the normative table
    (:func:`taga_mj.human.normative`): the run's metrics (``gait.gait_metrics``),
    their Froude-normalised forms, and landmarks of the cycle profiles."""
    m, cfg = ga.run.metrics, ga.run.cfg
    g = cfg.body.g
    L = leg_length(cfg)
    out: dict[str, float] = {}
    for k in ("speed_mps", "cadence_steps_per_min", "stride_length_m", "stance_fraction",
              "double_support_fraction", "cycle_period_s"):
        v = m.get(k)
        out[k] = float(v) if v is not None else float("nan")
    out["leg_length_m"] = L
    out["froude_speed"] = out["speed_mps"] / math.sqrt(g * L)
    out["stride_per_leg_length"] = out["stride_length_m"] / L
    to = ga.phases["toe_off_r"]
    P = ga.profiles
    out["toe_off_pct"] = to
    out["knee_peak_swing_flexion_deg"] = swing_max(P["knee_r"], to)
    out["knee_loading_flexion_deg"] = loading_flexion(P["knee_r"], to)
    out["hip_rom_deg"] = float(np.ptp(P["hip_r"].mean))
    out["ankle_rom_deg"] = float(np.ptp(P["ankle_r"].mean))
    st = P["moment_ankle_r"].pct <= to
    out["ankle_peak_plantarflexor_moment_Nm_kg"] = float(P["moment_ankle_r"].mean[st].max())
    for k in ("collision_vertical", "first_peak", "trough", "second_peak", "braking_peak",
              "propulsive_peak", "collision_fore_aft_max", "collision_fore_aft_min"):
        out[f"grf_{k}_bw"] = ga.peaks.get(k, float("nan"))
        out[f"grf_{k}_pct"] = ga.peaks.get(k + "_pct", float("nan"))
    return out


# -- comparison with the human reference (taga_mj.human) ----------------------------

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
    from . import human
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
    """The model's scalar metrics against :func:`taga_mj.human.normative`."""
    from . import human
    N = human.normative()
    rows = []
    for k, label in SCALAR_LABELS:
        n = N[k]
        v = ga.scalars.get(k, float("nan"))
        rows.append(ScalarComparison(k, label, n.unit, v, n.value, n.low, n.high,
                                     n.contains(v), n.basis))
    return rows
