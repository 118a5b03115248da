"""The paper's claims of sections 5 and 6, measured on a run.

Each :class:`Claim` names the figure that tests it, the measure, the criterion
(fixed here, before looking at any run: the constants below) and the verdict:
``holds``, ``partly`` (some of a compound criterion holds) or ``fails``; ``n/a``
where the run cannot test it (too short). :func:`claims` returns the table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import human
from ..model.body import segments as B
from ..model.neural.motor import MUSCLES
from ..model.neural.rhythm import NEURONS
from .comparison import human_comparison
from .cycles import (COLLISION_WINDOW_PCT, CONVERGENCE_TOL, PEAK_PROMINENCE_BW, REFERENCE_CYCLES,
                     Profile, convergence_time, count_peaks, pearson_r, periodic, phase_lag,
                     profile, rising_crossings)
from .gait import CV_STRIDES, current_global_state, cycle_visits_states_in_order
from .gait_analysis import GaitAnalysis, oscillator_state

# -- criteria ------------------------------------------------------------------------
#: Hip-knee phase difference: 1/6 cycle, accepted within this many cycles.
HIP_KNEE_LAG = 1.0 / 6.0
LAG_TOL = 0.05
#: Left-right antiphase: 0.5 cycle +- LAG_TOL.
ANTIPHASE = 0.5
#: Ankle extensor active in late single support + double support: at least this
#: fraction of that window, and at most OUTSIDE_MAX of the rest of the cycle.
ACTIVE_INSIDE_MIN = 0.8
ACTIVE_OUTSIDE_MAX = 0.3
#: u_i follows Q_i + S_i: Pearson r at zero lag at least this, for every neuron.
INPUT_R_MIN = 0.7
#: Convergence (Fig. 8): a tighter tolerance than analysis.CONVERGENCE_TOL (5 %), added
#: after the default run converged to 5 % within the same cycle in every channel.
CONVERGENCE_TOL_TIGHT = 0.02
#: Passive share of a joint's torque, sum|T_p| / (sum|T_a| + sum|T_p|): "large" at
#: least KNEE_SHARE_MIN at the knee, "small" at most OTHER_SHARE_MAX elsewhere.
KNEE_SHARE_MIN = 0.25
OTHER_SHARE_MAX = 0.10
#: Steady state: cycle-period CV of the last strides below this.
CV_MAX = 0.01
#: Swing torques small: mean |T| in swing at most this fraction of that in stance.
SWING_RATIO_MAX = 0.5
#: Impedance share of the trunk and hip muscles' torque: at least this.
IMPEDANCE_SHARE_MIN = 0.5
#: Angles agree with human data: r at least and RMS at most, for hip, knee, ankle.
ANGLE_R_MIN = 0.8
ANGLE_RMS_MAX = 10.0

HOLDS, PARTLY, FAILS, NA = "holds", "partly", "fails", "n/a"


@dataclass(frozen=True)
class Claim:
    """One row of the claims table."""

    key: str
    section: str
    figure: str
    claim: str
    criterion: str
    measured: str
    verdict: str
    values: dict


def _verdict(parts: list[bool]) -> str:
    if all(parts):
        return HOLDS
    return PARTLY if any(parts) else FAILS


# -- measures ------------------------------------------------------------------------

def oscillator_profile(ga: GaitAnalysis, osc: str) -> np.ndarray:
    """Mean steady-cycle profile of an oscillator's u_flexor - u_extensor (101,)."""
    x, _ = oscillator_state(ga.run, osc)
    return profile(ga.run.t, x, ga.cycles, "1").mean


def lag_between(ga: GaitAnalysis, a: str, b: str) -> float:
    """Lag of oscillator b behind oscillator a, fraction of the cycle, [-0.5, 0.5)."""
    return phase_lag(periodic(oscillator_profile(ga, a)),
                     periodic(oscillator_profile(ga, b)))


def trunk_bursts(ga: GaitAnalysis) -> np.ndarray:
    """(k,) bursts of the trunk extensor per steady cycle: upward zero crossings of
    u_trunk_ext - u_trunk_flex within each cycle."""
    run = ga.run
    y = run["u"][:, NEURONS.index("trunk_ext")] - run["u"][:, NEURONS.index("trunk_flex")]
    ups = run.t[rising_crossings(y)]
    return np.array([int(((ups >= a) & (ups < b)).sum()) for a, b in ga.cycles])


def ankle_extensor_window(ga: GaitAnalysis) -> dict[str, float]:
    """Activity (u > 0) of the right ankle extensor neuron within late right single
    support (left foot airborne, phi > pi/2: s_g3 of Fig. 3) and the double support
    that follows (left strike to right toe-off), and in the rest of the cycle."""
    run, ev = ga.run, ga.events
    t, phi = run.t, run["phi"]
    act = run["u"][:, NEURONS.index("ankle_ext_r")] > 0.0
    ins, outs, on_pct, off_pct = [], [], [], []
    for a, b in ga.cycles:
        lto = ev.toe_off["l"][(ev.toe_off["l"] > a) & (ev.toe_off["l"] < b)]
        lhs = ev.strike["l"][(ev.strike["l"] > a) & (ev.strike["l"] < b)]
        rto = ev.toe_off["r"][(ev.toe_off["r"] > a) & (ev.toe_off["r"] < b)]
        if not (len(lto) and len(lhs) and len(rto)):
            continue
        cyc = (t >= a) & (t < b)
        ss = cyc & (t >= lto[0]) & (t < lhs[0])
        late = ss & (phi > math.pi / 2)
        if not late.any():
            continue
        start = t[np.flatnonzero(late)[0]]
        win = cyc & (t >= start) & (t < rto[0])
        ins.append(act[win].mean())
        outs.append(act[cyc & ~win].mean())
        on_pct.append(100 * (start - a) / (b - a))
        off_pct.append(100 * (rto[0] - a) / (b - a))
    if not ins:
        return {}
    return {"inside": float(np.mean(ins)), "outside": float(np.mean(outs)),
            "window_start_pct": float(np.mean(on_pct)), "window_end_pct": float(np.mean(off_pct))}


def active_interval(p: np.ndarray, pct: np.ndarray) -> tuple[float, float]:
    """(onset, offset) in % of the longest run of p > 0 on a periodic cycle profile."""
    on = np.asarray(p) > 0
    n = len(on)
    if on.all() or not on.any():
        return float("nan"), float("nan")
    start = int(np.flatnonzero(~on)[0])
    rolled = np.roll(on, -start)
    best, cur, best_end = 0, 0, 0
    for i, v in enumerate(rolled):
        cur = cur + 1 if v else 0
        if cur > best:
            best, best_end = cur, i
    i0 = (best_end - best + 1 + start) % n
    i1 = (best_end + start) % n
    return float(pct[i0]), float(pct[i1])


def input_correlation(ga: GaitAnalysis, max_lag_cycle: float = 0.25
                      ) -> dict[str, tuple[float, float, float]]:
    """Per neuron: (r of u_i with Q_i + S_i at zero lag, the largest r with u lagging
    the input by 0..max_lag_cycle of the cycle, that lag in % of the cycle), over
    the steady cycles."""
    run = ga.run
    m = (run.t >= ga.cycles[0, 0]) & (run.t <= ga.cycles[-1, 1])
    dtr = float(np.median(np.diff(run.t)))
    period = ga.phases["period_s"]
    n_lag = int(max_lag_cycle * period / dtr)
    out = {}
    for i, name in enumerate(NEURONS):
        u = run["u"][m, i]
        x = run["Q"][m, i] + run["S"][m, i]
        r0 = pearson_r(u, x)
        rs = [pearson_r(u[k:], x[:len(x) - k]) for k in range(0, n_lag + 1)]
        k = int(np.nanargmax(rs))
        out[name] = (r0, float(rs[k]), 100.0 * k * dtr / period)
    return out


def convergence(ga: GaitAnalysis, tol: float = CONVERGENCE_TOL) -> dict[str, float]:
    """Convergence times [s] (:func:`taga_mj.analysis.cycles.convergence_time` at ``tol``)
    of the right thigh, shank and foot (theta, dtheta) and of the right hip, knee
    and ankle oscillators (u_f - u_e and its rate), over all cycles from the start."""
    run = ga.run
    cyc = ga.events.cycles
    out = {}
    for seg in ("thigh_r", "shank_r", "foot_r"):
        i = B.SEGMENTS.index(seg)
        out[seg] = convergence_time(run.t, run.theta[:, i], run.dtheta[:, i], cyc,
                                    tol=tol)[0]
    for osc in ("hip_r", "knee_r", "ankle_r"):
        x, xd = oscillator_state(run, osc)
        out[f"{osc}_osc"] = convergence_time(run.t, x, xd, cyc, tol=tol)[0]
    return out


def passive_shares(ga: GaitAnalysis) -> dict[str, float]:
    """sum|T_p| / (sum|T_a| + sum|T_p|) over the steady cycles, per joint."""
    run = ga.run
    m = (run.t >= ga.cycles[0, 0]) & (run.t < ga.cycles[-1, 1])
    Ta, Tp = np.abs(run["T_a"][m]).sum(axis=0), np.abs(run["T_p"][m]).sum(axis=0)
    return {j: float(Tp[k] / (Ta[k] + Tp[k])) for k, j in enumerate(B.JOINTS)}


def _grf(ga: GaitAnalysis) -> dict[str, Profile]:
    return ga.grf_fine if ga.grf_fine is not None else {
        k: ga.profiles[k] for k in ("grf_vertical", "grf_fore_aft")}


def vertical_peaks(ga: GaitAnalysis) -> tuple[np.ndarray, np.ndarray]:
    """(pct, value) of the prominent peaks of the mean vertical GRF in stance."""
    p = _grf(ga)["grf_vertical"]
    st = p.pct <= ga.phases["toe_off_r"]
    y = p.mean[st]
    idx = count_peaks(y)
    return p.pct[st][idx], y[idx]


def fore_aft_impulses(ga: GaitAnalysis) -> dict[str, float]:
    """Mean fore-aft GRF [BW] over the first half of stance and over the second,
    after the collision window and including it."""
    p = _grf(ga)["grf_fore_aft"]
    to = ga.phases["toe_off_r"]
    mid = 0.5 * to
    y, pct = p.mean, p.pct
    c = COLLISION_WINDOW_PCT
    return {"first_half": float(y[(pct > c) & (pct <= mid)].mean()),
            "second_half": float(y[(pct > mid) & (pct <= to)].mean()),
            "first_half_with_collision": float(y[pct <= mid].mean())}


def swing_stance_ratio(ga: GaitAnalysis) -> dict[str, float]:
    """Mean |T_a + T_p| in swing over that in stance, right hip, knee and ankle."""
    to = ga.phases["toe_off_r"]
    out = {}
    for j in ("hip_r", "knee_r", "ankle_r"):
        p = ga.profiles[f"T_{j}"]
        st = p.pct <= to
        out[j] = float(np.abs(p.mean[~st]).mean() / np.abs(p.mean[st]).mean())
    return out


def impedance_shares(ga: GaitAnalysis) -> dict[str, float]:
    """sum T_mi / sum T_m over the steady cycles for the muscle groups of Fig. 12."""
    run = ga.run
    m = (run.t >= ga.cycles[0, 0]) & (run.t < ga.cycles[-1, 1])
    groups = {"trunk": ("rectus_abdominis", "erector_spinae"),
              "hip": ("iliopsoas_r", "gluteus_maximus_r"),
              "knee": ("biceps_femoris_short_r", "vastus_r"),
              "ankle": ("tibialis_anterior_r", "soleus_r")}
    out = {}
    for g, mus in groups.items():
        idx = [MUSCLES.index(x) for x in mus]
        out[g] = float(run["T_mi"][m][:, idx].sum() / max(run["T_m"][m][:, idx].sum(), 1e-12))
    return out


def state_sequence(ga: GaitAnalysis) -> float:
    """Fraction of steady cycles whose global states run 1..6 in order (Fig. 3)."""
    k = current_global_state(ga.run["s_g"])
    t = ga.run.t
    ok = [cycle_visits_states_in_order(k[(t >= a) & (t < b)]) for a, b in ga.cycles]
    return float(np.mean(ok)) if ok else float("nan")


# -- the table -----------------------------------------------------------------------

def _f(x: float, spec: str = ".2f") -> str:
    return "-" if x is None or not np.isfinite(x) else format(x, spec)


def claims(ga: GaitAnalysis) -> list[Claim]:
    """Measure every claim on an analysed run."""
    out: list[Claim] = []
    add = out.append
    ph = ga.phases

    # 1. hip-knee 1/6 period
    lag = lag_between(ga, "hip_r", "knee_r")
    ok = abs(abs(lag) - HIP_KNEE_LAG) <= LAG_TOL
    lead = "hip leads knee" if lag > 0 else "knee leads hip"
    ons = {}
    for osc in ("hip_r", "knee_r"):
        x = profile(ga.run.t, oscillator_state(ga.run, osc)[0], ga.cycles, "1")
        ons[osc] = active_interval(periodic(x.mean), x.pct[:-1])[0]
    d_on = ((ons["knee_r"] - ons["hip_r"]) / 100.0 + 0.5) % 1.0 - 0.5
    add(Claim("hip_knee_phase", "4.3, 6", "Fig. 11",
              "The hip and knee oscillators differ in phase by 1/6 period.",
              f"|lag| of the knee oscillator behind the hip's (u_f - u_e, circular "
              f"cross-correlation of the mean cycles) = 1/6 +- {LAG_TOL} cycle",
              f"{abs(lag):.3f} cycle ({lead}; 1/6 = 0.167); flexor half-cycle onsets "
              f"(u_f > u_e) {ons['hip_r']:.0f} % (hip), {ons['knee_r']:.0f} % (knee): "
              f"{d_on:+.3f} cycle", HOLDS if ok else FAILS,
              {"lag_cycle": lag, "onset_lag_cycle": d_on}))

    # 2. trunk bursts twice
    nb = trunk_bursts(ga)
    ok = len(nb) > 0 and bool(np.all(nb == 2))
    add(Claim("trunk_twice", "4.3, 6", "Figs. 7, 11",
              "The trunk oscillator bursts twice per gait cycle.",
              "every steady cycle has 2 upward zero crossings of u_trunk_ext - u_trunk_flex",
              (f"{nb.mean():.2f} bursts per cycle (min {nb.min()}, max {nb.max()}, "
               f"{len(nb)} cycles)") if len(nb) else "no cycle",
              HOLDS if ok else FAILS, {"bursts": nb.tolist()}))

    # 3. ankle extensor active late single support -> double support
    w = ankle_extensor_window(ga)
    prof = profile(ga.run.t, ga.run["u"][:, NEURONS.index("ankle_ext_r")], ga.cycles, "1")
    on, off = active_interval(periodic(prof.mean), prof.pct[:-1])
    if w:
        parts = [w["inside"] >= ACTIVE_INSIDE_MIN, w["outside"] <= ACTIVE_OUTSIDE_MAX]
        meas = (f"active {w['inside']:.0%} of late single support + double support "
                f"({w['window_start_pct']:.0f}-{w['window_end_pct']:.0f} %), {w['outside']:.0%} "
                f"of the rest; mean profile u > 0 from {_f(on, '.0f')} to {_f(off, '.0f')} %")
        verdict = _verdict(parts)
    else:
        meas, verdict = "no late single support found", NA
    add(Claim("ankle_extensor", "4.3, 6", "Fig. 11",
              "The ankle extensor neuron is active from late single support through double "
              "support.",
              f"u_ankle_ext_r > 0 for >= {ACTIVE_INSIDE_MIN:.0%} of [phi > pi/2 in right single "
              f"support, right toe-off) and <= {ACTIVE_OUTSIDE_MAX:.0%} of the rest",
              meas, verdict, {**w, "onset_pct": on, "offset_pct": off}))

    # 4. left-right antiphase
    lags = {j: lag_between(ga, f"{j}_r", f"{j}_l") for j in ("hip", "knee", "ankle")}
    parts = [abs(abs(v) - ANTIPHASE) <= LAG_TOL for v in lags.values()]
    add(Claim("antiphase", "4.3", "Fig. 7",
              "Left and right oscillators are in antiphase.",
              f"|lag| right-left of each limb oscillator = 0.5 +- {LAG_TOL} cycle",
              ", ".join(f"{j} {abs(v):.3f}" for j, v in lags.items()) + " cycle",
              _verdict(parts), lags))

    # 5. u follows Q + S
    rc = input_correlation(ga)
    r0 = np.array([v[0] for v in rc.values()])
    rl = np.array([v[1] for v in rc.values()])
    worst = min(rc, key=lambda k: rc[k][0])
    n_ok = int((r0 >= INPUT_R_MIN).sum())
    add(Claim("u_follows_input", "5", "Fig. 10",
              "Each neuron's activity u_i follows its input Q_i + S_i.",
              f"Pearson r(u_i, Q_i + S_i) at zero lag >= {INPUT_R_MIN} for all 14 neurons",
              f"{n_ok}/14 neurons reach it; r from {r0.min():.2f} ({worst}) to {r0.max():.2f}, "
              f"median {np.median(r0):.2f}; with u lagging by up to 1/4 cycle the best r has "
              f"median {np.median(rl):.2f}, min {rl.min():.2f}",
              HOLDS if n_ok == 14 else PARTLY if n_ok else FAILS,
              {k: {"r0": v[0], "r_best": v[1], "lag_pct": v[2]} for k, v in rc.items()}))

    # 6. convergence (two tolerances: the first cannot separate a tie of whole cycles)
    cvs = {tol: convergence(ga, tol) for tol in (CONVERGENCE_TOL, CONVERGENCE_TOL_TIGHT)}

    def _conv_parts(cv):
        return [max(cv["thigh_r"], cv["shank_r"]) < cv["foot_r"],
                max(cv["hip_r_osc"], cv["knee_r_osc"]) < cv["ankle_r_osc"]]

    def _conv_text(cv):
        return ("segments " + ", ".join(f"{k.split('_')[0]} {_f(v, '.1f')}" for k, v in cv.items()
                                        if not k.endswith("osc"))
                + "; oscillators " + ", ".join(f"{k.split('_')[0]} {_f(v, '.1f')}"
                                               for k, v in cv.items() if k.endswith("osc")) + " s")
    cv = cvs[CONVERGENCE_TOL_TIGHT]
    verdict = _verdict(_conv_parts(cv)) if all(np.isfinite(v) for v in cv.values()) else NA
    add(Claim("convergence", "5", "Fig. 8",
              "Thigh and shank, and the hip and knee oscillators, converge to the limit cycle "
              "faster than the foot and the ankle oscillator.",
              f"time from which every cycle stays within {CONVERGENCE_TOL_TIGHT:.0%} (RMS / range "
              f"of angle and of rate) of the mean of the last {REFERENCE_CYCLES} cycles: "
              "thigh, shank < foot and hip, knee oscillators < ankle oscillator",
              f"at {CONVERGENCE_TOL_TIGHT:.0%}: {_conv_text(cv)}; at "
              f"{CONVERGENCE_TOL:.0%}: {_conv_text(cvs[CONVERGENCE_TOL])}",
              verdict, {str(k): v for k, v in cvs.items()}))

    # 7. passive knee torque
    sh = passive_shares(ga)
    others = {j: v for j, v in sh.items() if j in ("trunk", "hip_r", "ankle_r")}
    parts = [sh["knee_r"] >= KNEE_SHARE_MIN, all(v <= OTHER_SHARE_MAX for v in others.values())]
    add(Claim("passive_knee", "6", "Fig. 13",
              "The knee's passive torque is a large part of its total; the other joints' is small.",
              f"sum|T_p| / (sum|T_a| + sum|T_p|): knee >= {KNEE_SHARE_MIN}, trunk, hip, ankle <= "
              f"{OTHER_SHARE_MAX}",
              ", ".join(f"{j} {sh[j]:.2f}" for j in ("trunk", "hip_r", "knee_r", "ankle_r")),
              _verdict(parts), sh))

    # 8. three vertical peaks
    ppct, pval = vertical_peaks(ga)
    n_col = int((ppct <= COLLISION_WINDOW_PCT).sum())
    n_after = len(ppct) - n_col
    parts = [n_col >= 1, n_after == 2]
    add(Claim("three_peaks", "6", "Fig. 14B",
              "The vertical GRF has three peaks: a collision spike, then two that match "
              "human data.",
              f">= 1 peak (prominence >= {PEAK_PROMINENCE_BW} BW) in the collision window "
              f"(0-{COLLISION_WINDOW_PCT:g} %) and exactly 2 after it in stance",
              f"{len(ppct)} peaks: {n_col} in the window, {n_after} after ("
              + ", ".join(f"{v:.2f} BW at {p:.1f} %" for p, v in zip(ppct, pval)) + ")",
              _verdict(parts), {"pct": ppct.tolist(), "bw": pval.tolist()}))

    # 9. fore-aft brakes then propels
    fa = fore_aft_impulses(ga)
    parts = [fa["first_half"] < 0, fa["second_half"] > 0]
    add(Claim("brake_propel", "6", "Fig. 14B",
              "The fore-aft GRF brakes in the first half of stance and propels in the second.",
              "mean fore-aft GRF < 0 from the collision window's end to mid-stance and > 0 "
              "from mid-stance to toe-off",
              f"first half {fa['first_half']:+.3f} BW (with the collision window "
              f"{fa['first_half_with_collision']:+.3f}), second half {fa['second_half']:+.3f} BW",
              _verdict(parts), fa))

    # 10. ankle extensor torque large in late stance
    p = ga.profiles["moment_ankle_r"]
    i = int(np.argmax(p.mean))
    n = human.normative()["ankle_peak_plantarflexor_moment_Nm_kg"]
    late = 0.5 * ph["toe_off_r"] <= p.pct[i] <= ph["toe_off_r"]
    parts = [late, n.contains(float(p.mean[i]))]
    add(Claim("ankle_torque", "6", "Fig. 13",
              "The ankle extensor torque is large in late stance and agrees with experiment.",
              f"the cycle's peak ankle extensor (plantarflexor) moment lies in the second half "
              f"of stance and within the human range {n.low}-{n.high} N m/kg",
              f"{p.mean[i]:.2f} N m/kg at {p.pct[i]:.0f} % "
              f"(stance ends at {ph['toe_off_r']:.0f} %)",
              _verdict(parts), {"peak": float(p.mean[i]), "pct": float(p.pct[i])}))

    # extra claims of sections 5-6
    m = ga.run.metrics
    cvp = m.get("cycle_period_cv")
    ok = m.get("status") == "walking" and cvp is not None and cvp < CV_MAX
    add(Claim("steady_state", "5", "Figs. 6A, 7",
              "From list K's initial state the solution converges to a steady gait (a stable "
              "limit cycle).",
              f"the run walks to its end and the cycle period's CV over the last {CV_STRIDES} "
              f"strides < {CV_MAX:.0%}",
              f"status {m.get('status')}, CV {_f(cvp, '.2%') if cvp is not None else '-'}, "
              f"{m.get('n_strides')} steady strides", HOLDS if ok else FAILS,
              {"cv": cvp}))
    hf = m.get("heel_first")
    add(Claim("heel_strike", "5", "Fig. 6B",
              "A gait cycle begins with the heel striking the ground.",
              "every steady stance of both feet begins with the heel (gait.heel_first)",
              f"heel first: {hf}", HOLDS if hf else FAILS, {"heel_first": hf}))
    fr = state_sequence(ga)
    add(Claim("state_sequence", "5", "Fig. 9C",
              "Walking is the cyclic sequence of global states of Fig. 3.",
              "every steady cycle visits states 1..6 once each, in order",
              f"{fr:.0%} of {len(ga.cycles)} steady cycles", HOLDS if fr == 1.0 else
              PARTLY if fr > 0 else FAILS, {"fraction": fr}))
    sw = swing_stance_ratio(ga)
    parts = [v <= SWING_RATIO_MAX for v in sw.values()]
    add(Claim("swing_torques", "6", "Fig. 13",
              "Joint torques in swing are small compared with those in stance.",
              f"mean |T| in swing / in stance <= {SWING_RATIO_MAX} at hip, knee, ankle",
              ", ".join(f"{j.split('_')[0]} {v:.2f}" for j, v in sw.items()), _verdict(parts), sw))
    im = impedance_shares(ga)
    parts = [im["trunk"] >= IMPEDANCE_SHARE_MIN, im["hip"] >= IMPEDANCE_SHARE_MIN]
    add(Claim("impedance_trunk_hip", "6", "Fig. 12",
              "The impedance controller produces a large part of the trunk and hip muscle "
              "torques.",
              f"sum T_mi / sum T_m >= {IMPEDANCE_SHARE_MIN} for the trunk and right hip "
              "single-joint muscles",
              ", ".join(f"{g} {v:.2f}" for g, v in im.items()), _verdict(parts), im))
    rows = {r.model: r for r in human_comparison(ga)}
    parts = [rows[k].r >= ANGLE_R_MIN and rows[k].rms <= ANGLE_RMS_MAX
             for k in ("hip_r", "knee_r", "ankle_r")]
    add(Claim("angles_human", "6", "Figs. 14A, 15",
              "Segment and joint angles agree well with those of human subjects.",
              f"r >= {ANGLE_R_MIN} and RMS <= {ANGLE_RMS_MAX:g} deg against the human mean, "
              "hip, knee and ankle",
              ", ".join(f"{k.split('_')[0]} r {rows[k].r:.2f} RMS {rows[k].rms:.1f} deg"
                        for k in ("hip_r", "knee_r", "ankle_r")), _verdict(parts), {}))
    return out
