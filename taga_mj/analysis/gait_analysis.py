"""Gait-cycle analysis of a run: cycles, clinical angles, moments, powers, GRF, and
the scalar gait metrics, in one :class:`GaitAnalysis`.

Everything that turns a run's record (``trajectory.npz``, ``metrics.json``,
:mod:`taga_mj.analysis.run`) into the numbers and curves of clinical gait analysis is
written once: the conventions in :mod:`taga_mj.analysis.clinical`, cycles, profiles and
peaks in :mod:`taga_mj.analysis.cycles`, the fine cycles in
:mod:`taga_mj.analysis.resim`; :func:`analyse` puts them together for
:mod:`taga_mj.media.figures`, :mod:`taga_mj.analysis.claims` and
:mod:`taga_mj.media.report`. Gait events and cycle definitions are those of
:mod:`taga_mj.analysis.gait` (heel strike, toe-off, cycle = right strike to right
strike, steady = cycles that start after ``gait.TRANSIENT_S``); nothing here re-defines
them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..model.body import segments as B
from ..model.neural.rhythm import NEURONS
from .clinical import (clinical_joint_angles, clinical_moments, foot_grf, joint_powers, leg_length,
                       segment_angles)
from .cycles import (N_PCT, Events, Profile, cycle_phases, loading_flexion, peaks_per_cycle,
                     profile, run_events, swing_max)
from .resim import fine_cycles
from .run import Run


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
        raise ConfigError("no complete gait cycle in the run (two right heel strikes needed; "
                          f"status {run.metrics.get('status')!r}): the gait analysis, figures "
                          "and report need a longer walk")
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


def scalar_metrics(ga: GaitAnalysis) -> dict[str, float]:
    """The scalar gait metrics compared with the normative table
    (:func:`taga_mj.analysis.human.normative`): the run's metrics (``gait.gait_metrics``),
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
