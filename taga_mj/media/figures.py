"""The paper's figures (Figs. 6-14) and the human comparison, from a run folder.

``taga-mj figures --run DIR --out DIR`` calls :func:`main`. Each figure is written
as PNG and SVG (atomically, :func:`taga_mj.files.atomic_write`); the file
names start with the paper's figure number. Cycle plots are the mean (line) and
+- 1 SD (band) over the steady cycles (:mod:`taga_mj.analysis.gait_analysis`), 0 % = right
heel strike, with the right toe-off (solid) and the left foot's strike and
toe-off (dotted) marked. Joint torques are drawn in the paper's sign (extensor
positive, Figs. 12-13); the human comparison in clinical signs.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path
from typing import Callable

import numpy as np

from ..analysis import human
from ..analysis.comparison import human_comparison
from ..analysis.cycles import COLLISION_WINDOW_PCT, Profile, pearson_r, profile, run_events
from ..analysis.gait import TRANSIENT_S, current_global_state
from ..analysis.gait_analysis import GaitAnalysis, analyse, oscillator_state
from ..analysis.run import load_run
from ..files import write_bytes
from ..model.body import segments as B
from ..model.neural.motor import MUSCLES
from ..model.neural.rhythm import NEURONS, OSCILLATORS
from ..studies import initiation


#: The figures' matplotlib settings (small type; SVG output the same bytes every run).
RC = {"font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7,
      "svg.hashsalt": "taga-mj", "svg.fonttype": "none"}


class _Pyplot:
    """matplotlib.pyplot on first use (Agg: files only, no display), with :data:`RC`:
    importing it takes half a second, which every command paid when this module imported
    it at the top."""

    _ready = False          # RC applied (a class attribute: never looked up here)

    def __getattr__(self, name: str):
        import matplotlib                     # deferred: plots only, half a second to import
        matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot    # deferred: plots only
        if not self._ready:
            pyplot.rcParams.update(RC)
            self._ready = True
        return getattr(pyplot, name)


plt = _Pyplot()

DPI = 110
#: Fig. 6A: a stick figure every 0.2 s over the transient; Fig. 6B: every 0.01 s.
STICK_EVERY_S = 0.2
CYCLE_STICK_EVERY_S = 0.01
#: Time windows of the time-course figures (Figs. 7, 9) [s].
TIME_WINDOW_S = 20.0
#: Fig. 10 shows this many steady cycles.
FIG10_CYCLES = 2
COLORS = {"r": "tab:red", "l": "tab:blue", "trunk": "0.2"}



# -- helpers ------------------------------------------------------------------------

def save(fig, out_dir: Path, name: str) -> list[Path]:
    """Write ``fig`` as out_dir/name.png and .svg atomically; close it."""
    paths = []
    for ext in ("png", "svg"):
        p = out_dir / f"{name}.{ext}"
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=DPI, metadata={"Date": None} if ext == "svg" else None)
        data = buf.getvalue()
        write_bytes(p, data)
        paths.append(p)
    plt.close(fig)
    return paths


def _mark_events(ax, ga: GaitAnalysis) -> None:
    ph = ga.phases
    ax.axvline(ph["toe_off_r"], color="k", lw=0.6)
    for k in ("toe_off_l", "strike_l"):
        ax.axvline(ph[k], color="k", lw=0.5, ls=":")
    ax.set_xlim(0, 100)


def _band(ax, p: Profile, color=None, label=None, lw=1.2, ls="-"):
    line, = ax.plot(p.pct, p.mean, color=color, lw=lw, ls=ls, label=label)
    ax.fill_between(p.pct, p.mean - p.sd, p.mean + p.sd, color=line.get_color(), alpha=0.25,
                    lw=0)
    return line


def _cycle_axes(ax, ga, ylabel: str, title: str):
    _mark_events(ax, ga)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.axhline(0.0, color="0.6", lw=0.4)


def _window(t: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return (t >= lo) & (t <= hi)


def _cycle_samples(ga: GaitAnalysis, k: int = -1) -> np.ndarray:
    a, b = ga.cycles[k]
    return _window(ga.run.t, a, b)


def _note_missing(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=8,
            color="0.4")


# -- stick figures (Fig. 6) -------------------------------------------------------------

def stick_segments(q: np.ndarray, cfg) -> dict[str, np.ndarray]:
    """Line points of the body at state q (24,): name -> (k, 2) polyline.

    HAT from the head (l_H1 above its centre, drawing only, reading thigh_inertia) to the trunk
    joint; pelvis, thighs and shanks between their joints; each foot as its
    triangle ankle-heel-toe (reading foot_triangle).
    """
    b = cfg.body
    x, y, th = q[B.X], q[B.Y], q[B.TH]
    c = np.stack([x, y], axis=1)
    u = B.axis(th)
    half = {B.HAT: (b.l_H1, b.l_H2), B.PELVIS: (b.l_p, b.l_p), B.THIGH_R: (b.l_t, b.l_t),
            B.THIGH_L: (b.l_t, b.l_t), B.SHANK_R: (b.l_s, b.l_s), B.SHANK_L: (b.l_s, b.l_s)}
    out = {}
    for i, (up, down) in half.items():
        out[B.SEGMENTS[i]] = np.array([c[i] - up * u[i], c[i] + down * u[i]])
    for i in (B.FOOT_R, B.FOOT_L):
        off = B.foot_offsets(th[i], b)
        out[B.SEGMENTS[i]] = c[i] + np.array([off["ankle"], off["heel"], off["toe"], off["ankle"]])
    return out


def _seg_color(name: str) -> str:
    side = name.rsplit("_", 1)[-1]
    return COLORS.get(side, COLORS["trunk"]) if "_" in name else COLORS["trunk"]


def _draw_stick(ax, q, cfg, alpha=1.0, lw=0.6):
    for name, pts in stick_segments(q, cfg).items():
        ax.plot(pts[:, 0], pts[:, 1], color=_seg_color(name), lw=lw, alpha=alpha,
                solid_capstyle="round")


def fig6a(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    run = ga.run
    t, q = run.t, run["q"]
    t_hi = min(TRANSIENT_S, float(t[-1]))
    idx = np.flatnonzero(_window(t, 0.0, t_hi + 1e-9))
    step = max(1, int(round(STICK_EVERY_S / float(np.median(np.diff(t))))))
    idx = idx[::step]
    halves = [idx[t[idx] < t_hi / 2 + 1e-9], idx[t[idx] >= t_hi / 2 + 1e-9]]
    halves = [h for h in halves if len(h)]
    x2 = q[:, B.X][:, B.PELVIS]
    span = max(float(np.ptp(x2[h])) for h in halves) + 1.2
    width = 14.0
    fig, axes = plt.subplots(len(halves), 1, squeeze=False,
                             figsize=(width, len(halves) * (width * 1.8 / span + 0.6) + 0.4))
    for ax, h in zip(axes[:, 0], halves):
        for i in h:
            _draw_stick(ax, q[i], run.cfg, lw=0.5)
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_aspect("equal")
        ax.set_ylim(-0.05, 1.8)
        ax.set_xlim(x2[h[0]] - 0.6, x2[h[0]] + span - 0.6)
        ax.set_ylabel("y [m]")
        ax.set_title(f"t = {t[h[0]]:.1f}-{t[h[-1]]:.1f} s")
    axes[-1, 0].set_xlabel("x (forward) [m]")
    fig.suptitle(f"Fig. 6A  Stick figure every {STICK_EVERY_S:g} s from list K's initial "
                 f"state (red right limb, blue left limb)")
    fig.tight_layout()
    return save(fig, out_dir, "fig06a_stick_transient")


def fig6b(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    run = ga.run
    t, q = run.t, run["q"]
    a, b = ga.cycles[-1]
    dtr = float(np.median(np.diff(t)))
    step = max(1, int(round(CYCLE_STICK_EVERY_S / dtr)))
    idx = np.flatnonzero(_window(t, a, b))[::step]
    span = float(np.ptp(q[idx][:, B.X][:, B.PELVIS])) + 1.2
    fig, ax = plt.subplots(figsize=(9.0, 9.0 * 1.85 / span + 0.8))
    for i in idx:
        _draw_stick(ax, q[i], run.cfg, lw=0.4, alpha=0.8)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x (forward) [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Fig. 6B  One steady gait cycle (right heel strike at t = {a:.2f} s to "
                 f"{b:.2f} s), traced every {step * dtr:g} s")
    fig.tight_layout()
    return save(fig, out_dir, "fig06b_stick_cycle")


# -- time courses (Figs. 7, 9) -------------------------------------------------------------

def fig7(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    run = ga.run
    t = run.t
    m = _window(t, 0.0, TIME_WINDOW_S)
    u = run["u"]
    fig, axes = plt.subplots(len(OSCILLATORS), 1, figsize=(11, 10), sharex=True)
    for ax, (fl, ex) in zip(axes, OSCILLATORS):
        for name, ls in ((fl, "-"), (ex, "--")):
            ax.plot(t[m], u[m, NEURONS.index(name)], lw=0.6, ls=ls, label=name)
        ax.axhline(0.0, color="0.6", lw=0.4)
        ax.set_ylabel("u [1]")
        ax.legend(loc="upper right", ncol=2)
        ax.axvline(TRANSIENT_S, color="0.5", lw=0.5, ls=":")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"Fig. 7  Inner states u_i of the 14 neurons (eq. 8), first "
                 f"{min(TIME_WINDOW_S, t[-1]):g} s; dotted line: end of the {TRANSIENT_S:g} s "
                 "transient")
    fig.tight_layout()
    return save(fig, out_dir, "fig07_neurons")


def fig9(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    run = ga.run
    t = run.t
    m = _window(t, 0.0, TIME_WINDOW_S)
    k = current_global_state(run["s_g"])
    fig, axes = plt.subplots(3, 1, figsize=(11, 6), sharex=True)
    axes[0].plot(t[m], np.degrees(run["phi"][m]), lw=0.6)
    axes[0].axhline(90.0, color="0.6", lw=0.4)
    axes[0].set_ylabel("phi [deg]")
    axes[0].set_title("A  Global angle phi (eq. 5; 90 deg = COG above COP, < 90 deg COG behind)")
    axes[1].plot(t[m], np.degrees(run["phidot"][m]), lw=0.6)
    axes[1].set_ylabel("dphi/dt [deg/s]")
    axes[1].set_title("B  Global angular velocity (eq. 23)")
    axes[2].step(t[m], k[m], where="post", lw=0.6)
    axes[2].set_yticks(range(0, 7))
    axes[2].set_ylabel("global state k")
    axes[2].set_title("C  Global state (the k with the largest s_gk, eq. 25; 0 = none)")
    axes[2].set_xlabel("time [s]")
    fig.suptitle(f"Fig. 9  Global angle, its rate and the global state, first "
                 f"{min(TIME_WINDOW_S, t[-1]):g} s")
    fig.tight_layout()
    return save(fig, out_dir, "fig09_global")


# -- phase portraits (Fig. 8) --------------------------------------------------------------

PHASE_SEGMENTS = ("hat", "thigh_r", "shank_r", "foot_r")
PHASE_OSCILLATORS = ("trunk", "hip_r", "knee_r", "ankle_r")


def fig8(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    run = ga.run
    t = run.t
    wins = (("A  transient, t = 0-10 s", 0.0, TRANSIENT_S),
            ("B  steady, t = 10-20 s", TRANSIENT_S, 2 * TRANSIENT_S))
    cols = len(PHASE_SEGMENTS) + len(PHASE_OSCILLATORS)
    fig, axes = plt.subplots(2, cols, figsize=(2.0 * cols, 4.6))
    for r, (label, lo, hi) in enumerate(wins):
        m = _window(t, lo, hi)
        for c in range(cols):
            ax = axes[r, c]
            if c < len(PHASE_SEGMENTS):
                seg = B.SEGMENTS.index(PHASE_SEGMENTS[c])
                x, y = np.degrees(run.theta[:, seg]), np.degrees(run.dtheta[:, seg])
                name, xl, yl = PHASE_SEGMENTS[c], "theta [deg]", "dtheta/dt [deg/s]"
            else:
                osc = PHASE_OSCILLATORS[c - len(PHASE_SEGMENTS)]
                x, y = oscillator_state(run, osc)
                name, xl, yl = f"{osc} oscillator", "u_f - u_e [1]", "d(u_f - u_e)/dt [1/s]"
            if m.sum() > 1:
                ax.plot(x[m], y[m], lw=0.4)
            else:
                _note_missing(ax, f"run ends at {t[-1]:.1f} s")
            ax.set_title(f"{label[0]}: {name}")
            ax.set_xlabel(xl)
            if c in (0, len(PHASE_SEGMENTS)):
                ax.set_ylabel(yl)
    fig.suptitle("Fig. 8  Phase portraits (row A: first 10 s, the transient; row B: second 10 s, "
                 "steady). Segments: inertial angle theta (clockwise from forward horizontal) "
                 "and its rate; oscillators: u_flexor - u_extensor and its rate")
    fig.tight_layout()
    return save(fig, out_dir, "fig08_phase_portraits")


# -- neuron inputs (Fig. 10) and profiles (Fig. 11) -----------------------------------------

def fig10(ga: GaitAnalysis, out_dir: Path, r_values: dict[str, float] | None = None
          ) -> list[Path]:
    run = ga.run
    t = run.t
    k0 = max(0, len(ga.cycles) - FIG10_CYCLES)
    lo, hi = ga.cycles[k0, 0], ga.cycles[-1, 1]
    m = _window(t, lo, hi)
    r_values = r_values or input_correlations(ga)
    fig, axes = plt.subplots(7, 2, figsize=(11, 12), sharex=True)
    for i, name in enumerate(NEURONS):
        ax = axes[i // 2, i % 2]
        ax.plot(t[m], run["u"][m, i], lw=0.9, label="u_i", color="k")
        ax.plot(t[m], run["Q"][m, i], lw=0.7, label="Q_i", color="tab:green")
        ax.plot(t[m], run["S"][m, i], lw=0.7, label="S_i", color="tab:orange")
        ax.plot(t[m], run["Q"][m, i] + run["S"][m, i], lw=0.6, ls="--", label="Q_i + S_i",
                color="tab:purple")
        ax.axhline(0.0, color="0.6", lw=0.4)
        ax.set_title(f"{i + 1} {name}: r(u, Q+S) = {r_values[name]:.2f}")
        ax.set_ylabel("[1]")
        if i == 0:
            ax.legend(ncol=4, loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"Fig. 10  Neuron state u_i, input from other neurons Q_i (eq. 27) and sensory "
                 f"input S_i (eq. 28), {FIG10_CYCLES} steady cycles (t = {lo:.2f}-{hi:.2f} s); "
                 "r over all steady cycles")
    fig.tight_layout()
    return save(fig, out_dir, "fig10_u_Q_S")


def input_correlations(ga: GaitAnalysis) -> dict[str, float]:
    """Pearson r of u_i with Q_i + S_i over the steady cycles, per neuron."""
    run = ga.run
    m = _window(run.t, ga.cycles[0, 0], ga.cycles[-1, 1])
    return {name: pearson_r(run["u"][m, i], run["Q"][m, i] + run["S"][m, i])
            for i, name in enumerate(NEURONS)}


FIG11_NEURONS = ("trunk", "hip_r", "knee_r", "ankle_r")


def neuron_profiles(ga: GaitAnalysis) -> dict[str, Profile]:
    """u_i of every neuron over the steady cycles."""
    run = ga.run
    return {name: profile(run.t, run["u"][:, i], ga.cycles, "1")
            for i, name in enumerate(NEURONS)}


def fig11(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    prof = neuron_profiles(ga)
    fig, axes = plt.subplots(len(FIG11_NEURONS), 1, figsize=(7, 8), sharex=True)
    for ax, osc in zip(axes, FIG11_NEURONS):
        side = "" if osc == "trunk" else "_r"
        joint = osc.split("_")[0]
        for kind, color in (("flex", "tab:blue"), ("ext", "tab:red")):
            name = f"{joint}_{kind}{side}"
            _band(ax, prof[name], color=color, label=name)
        _cycle_axes(ax, ga, "u [1]", f"{osc} oscillator (active where u > 0)")
        ax.legend(loc="upper right", ncol=2)
    axes[-1].set_xlabel("gait cycle [%] (0 = right heel strike)")
    fig.suptitle("Fig. 11  Neuron states over the gait cycle, mean +- SD of the steady cycles\n"
                 "solid line: right toe-off; dotted: left toe-off and strike")
    fig.tight_layout()
    return save(fig, out_dir, "fig11_neuron_profiles")


# -- torques (Figs. 12, 13) ----------------------------------------------------------------

#: Fig. 12's panels: antagonist muscle pairs of the trunk and the right limb.
FIG12_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("trunk", ("rectus_abdominis", "erector_spinae")),
    ("hip", ("iliopsoas_r", "gluteus_maximus_r")),
    ("hip-knee", ("rectus_femoris_r", "hamstrings_r")),
    ("knee", ("biceps_femoris_short_r", "vastus_r")),
    ("ankle", ("tibialis_anterior_r", "soleus_r")),
    ("knee-ankle", ("gastrocnemius_r",)),
)


def fig12(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    run = ga.run
    kinds = (("T_mr", "A  rhythmic (eq. 29)"), ("T_mi", "B  impedance (eq. 30)"),
             ("T_m", "C  total (eq. 9)"))
    fig, axes = plt.subplots(len(FIG12_GROUPS), 3, figsize=(11, 11), sharex=True)
    for c, (key, title) in enumerate(kinds):
        for r, (group, muscles) in enumerate(FIG12_GROUPS):
            ax = axes[r, c]
            for mus, color in zip(muscles, ("tab:blue", "tab:red")):
                p = profile(run.t, run[key][:, MUSCLES.index(mus)], ga.cycles, "N m")
                _band(ax, p, color=color, label=mus)
            _cycle_axes(ax, ga, "torque [N m]", f"{title}: {group}")
            if c == 0:
                ax.legend(loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("gait cycle [%]")
    fig.suptitle("Fig. 12  Muscle torques of the trunk and right limb over the gait cycle "
                 "(each muscle's pull, >= 0), mean +- SD of the steady cycles")
    fig.tight_layout()
    return save(fig, out_dir, "fig12_muscle_torques")


FIG13_JOINTS = ("trunk", "hip_r", "knee_r", "ankle_r")


def fig13(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    P = ga.profiles
    kinds = (("T_a_", "A  active T_a (eq. 15)"), ("T_p_", "B  passive T_p (eq. 12)"),
             ("T_", "C  total T_a + T_p"))
    fig, axes = plt.subplots(len(FIG13_JOINTS), 3, figsize=(11, 8), sharex=True, sharey="row")
    for r, j in enumerate(FIG13_JOINTS):
        for c, (pre, title) in enumerate(kinds):
            ax = axes[r, c]
            _band(ax, P[pre + j], color="k")
            _cycle_axes(ax, ga, "torque [N m]" if c == 0 else "", f"{title}: {j}")
    for ax in axes[-1]:
        ax.set_xlabel("gait cycle [%]")
    fig.suptitle("Fig. 13  Joint torques over the gait cycle, extensor positive (the paper's "
                 "sign), mean +- SD of the steady cycles")
    fig.tight_layout()
    return save(fig, out_dir, "fig13_joint_torques")


# -- segment angles and GRF (Fig. 14) ---------------------------------------------------------

FIG14_SEGMENTS = (("seg_hat", "HAT forward lean"), ("seg_pelvis", "pelvis anterior tilt"),
                  ("seg_thigh_r", "thigh (distal end forward +)"),
                  ("seg_shank_r", "shank (distal end forward +)"),
                  ("seg_foot_r", "foot pitch (toe up +)"))


def _grf_profiles(ga: GaitAnalysis) -> tuple[dict[str, Profile], str]:
    if ga.grf_fine is not None:
        return ga.grf_fine, f"{ga.run.dt * 1e3:g} ms samples ({len(ga.fine_events.cycles)} " \
                            "cycles continued from the end state)"
    rec = ga.run.metrics.get("record_dt") or float(np.median(np.diff(ga.run.t)))
    return ({k: ga.profiles[k] for k in ("grf_vertical", "grf_fore_aft")},
            f"{rec * 1e3:g} ms records")


def fig14(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    P = ga.profiles
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    for key, label in FIG14_SEGMENTS:
        _band(ax, P[key], label=label)
    _cycle_axes(ax, ga, "angle [deg]", "A  Segment angles (right limb; 0 = vertical, foot 0 = "
                "neutral)")
    ax.legend(loc="lower left")
    ax.set_xlabel("gait cycle [%]")
    ax = axes[1]
    G, src = _grf_profiles(ga)
    ax.plot(G["grf_vertical"].pct, G["grf_vertical"].mean, label="vertical", color="k", lw=0.9)
    ax.plot(G["grf_fore_aft"].pct, G["grf_fore_aft"].mean, label="fore-aft (+ forward)",
            color="tab:green", lw=0.9)
    ax.axvspan(0, COLLISION_WINDOW_PCT, color="0.85", lw=0, label="collision window")
    _cycle_axes(ax, ga, "force [body weights]", f"B  Ground reaction force, right foot\n({src})")
    ax.legend(loc="upper right")
    ax.set_xlabel("gait cycle [%]")
    fig.suptitle("Fig. 14  Segment angles and ground reaction forces over the gait cycle")
    fig.tight_layout()
    return save(fig, out_dir, "fig14_segments_grf")


# -- the human comparison ------------------------------------------------------------------

def fig_human(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    H = human.curves()
    rows = {r.model: r for r in human_comparison(ga)}
    layout = (("hip_r", "knee_r", "ankle_r"),
              ("moment_hip_r", "moment_knee_r", "moment_ankle_r"),
              ("grf_vertical", "grf_fore_aft", "seg_foot_r"))
    fig, axes = plt.subplots(3, 3, figsize=(12, 9.5))
    G, src = _grf_profiles(ga)
    for r, keys in enumerate(layout):
        for c, key in enumerate(keys):
            ax = axes[r, c]
            row = rows[key]
            h = H[row.human]
            who = h.source.split(",")[1].strip()
            ax.plot(h.pct, h.mean, color="0.25", lw=1.2, label=f"human ({who})")
            ax.fill_between(h.pct, h.lo, h.hi, color="0.6", alpha=0.35, lw=0,
                            label=f"human: {h.band}")
            p = G[key] if key in G else ga.profiles[key]
            _band(ax, p, color="tab:red", label="model (mean +- SD)")
            if key.startswith("grf"):
                ax.axvspan(0, COLLISION_WINDOW_PCT, color="0.9", lw=0, zorder=0)
            _cycle_axes(ax, ga, h.unit, f"{row.label} [{h.unit}]\nRMS {row.rms:.2f} {h.unit}, "
                        f"r = {row.r:.2f}")
            if r == 2 or c == 0:
                ax.set_xlabel("gait cycle [%]")
            if r == 0 and c == 0:
                ax.legend(loc="upper right", fontsize=6)
    fig.suptitle("Model (right side, steady cycles) against human data: "
                 f"{human.ATTRIBUTION}\nGRF from {src}; grey span: the model's collision window",
                 fontsize=7)
    fig.tight_layout()
    return save(fig, out_dir, "fig15_human_comparison")


def fig_powers(ga: GaitAnalysis, out_dir: Path) -> list[Path]:
    P = ga.profiles
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), sharey=True)
    for ax, j in zip(axes, ("hip_r", "knee_r", "ankle_r")):
        _band(ax, P[f"power_{j}"], color="k")
        _cycle_axes(ax, ga, "power [W/kg]" if j == "hip_r" else "",
                    f"{j} joint power (+ generation)")
        ax.set_xlabel("gait cycle [%]")
    fig.suptitle("Joint powers (T_a + T_p) x joint angular velocity per kg body mass, "
                 "mean +- SD of the steady cycles")
    fig.tight_layout()
    return save(fig, out_dir, "fig16_joint_powers")


FIGURES: tuple[tuple[str, Callable], ...] = (
    ("fig06a", fig6a), ("fig06b", fig6b), ("fig07", fig7), ("fig08", fig8), ("fig09", fig9),
    ("fig10", fig10), ("fig11", fig11), ("fig12", fig12), ("fig13", fig13), ("fig14", fig14),
    ("fig15", fig_human), ("fig16", fig_powers),
)


def figures(ga: GaitAnalysis, out_dir: str | Path) -> list[Path]:
    """Write every figure of an analysed run to out_dir; returns the paths (PNG, SVG)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    for _, fn in FIGURES:
        paths += fn(ga, out_dir)
    return paths


#: How long after the first toe-off the start figure shows the COP, COG and neurons [s].
START_WINDOW_S = 6.0


def fig_start(run, out_dir: Path, window: float = START_WINDOW_S) -> list[Path]:
    """Fig. 17, how walking starts: every step's speed and length (a step ends
    at a heel strike, :func:`taga_mj.studies.initiation.steps`), and from 1 s before the
    first toe-off for ``window`` s the COP (eq. 22) and COG (eq. 20) in x with both
    feet, and the neurons' outputs max(0, u) (eq. 8)."""
    r = initiation.as_result(run)
    t0 = initiation.first_toe_off(r)
    fig, axes = plt.subplots(3, 1, figsize=(7, 8.5), gridspec_kw={"height_ratios": [1, 1.2, 2]})
    if not np.isfinite(t0):
        for ax in axes:
            _note_missing(ax, "no toe-off in this run")
        return save(fig, out_dir, "fig17_steps_and_start")
    st = initiation.steps(r, t0, n=10 ** 6)
    ax = axes[0]
    k = np.arange(1, len(st) + 1)
    colors = [COLORS[s["side"]] for s in st]
    ax.bar(k - 0.2, [s["speed_mps"] for s in st], 0.4, color=colors, label="speed [m/s]")
    ax.bar(k + 0.2, [s["length_m"] for s in st], 0.4, color=colors, alpha=0.45,
           label="step length [m]")
    ax.set_xlabel("step (ends at a heel strike; red right, blue left)")
    ax.set_ylabel("m/s (dark), m (light)")
    ax.set_title(f"speed and length of each step after the first toe-off ({t0:.2f} s)")
    lo, hi = max(float(r.t[0]), t0 - 1.5), t0 + window
    w = _window(r.t, lo, t0 + 1.5)            # the APA and the first steps
    ax = axes[1]
    ax.plot(r.t[w], run.arrays["cop"][w, 0], color="k", lw=1.0, label="COP x (eq. 22)")
    ax.plot(r.t[w], run.arrays["cog"][w, 0], color="tab:green", lw=1.2, label="COG x (eq. 20)")
    for side, seg in (("r", B.FOOT_R), ("l", B.FOOT_L)):
        ax.plot(r.t[w], r.q[w, B.X][:, seg], color=COLORS[side], lw=0.6, ls=":",
                label=f"foot {side} centre of mass x")
    ax.axvline(t0, color="0.5", lw=0.6)
    ax.set_xlim(lo, t0 + 1.5)
    ax.set_ylim(np.nanmin(run.arrays["cop"][w, 0]) - 0.1, float(run.arrays["cog"][w, 0][-1]) + 0.3)
    ax.set_ylabel("x [m]")
    ax.legend(loc="upper left", ncol=2)
    ax.set_title("COP and COG before and through the first steps (grey line: the first "
                 "toe-off)")
    ax = axes[2]
    w = _window(r.t, lo, hi)
    u = run.arrays["u"][w]
    for i, name in enumerate(NEURONS):
        ax.plot(r.t[w], np.maximum(u[:, i], 0.0) / 5.0 - i, lw=0.7,
                color=COLORS["r"] if name.endswith("_r") else COLORS["l"]
                if name.endswith("_l") else COLORS["trunk"])
    ax.set_yticks(0.1 - np.arange(len(NEURONS)), NEURONS)        # at each baseline
    ax.axvline(t0, color="0.5", lw=0.6)
    ax.set_xlim(lo, hi)
    ax.set_xlabel("t [s]")
    ax.set_title("neuron outputs max(0, u_i) (eq. 8), each scaled by 1/5 above its baseline")
    fig.tight_layout()
    return save(fig, out_dir, "fig17_steps_and_start")


def main(run_dir: Path, out_dir: Path, *, fine: bool = True) -> list[Path]:
    """``taga-mj figures --run DIR --out DIR``: analyse the run in run_dir and write
    its figures to out_dir, and Fig. 17, how it starts (:func:`fig_start`). With
    ``fine`` the GRF comes from cycles re-simulated at the integration step
    (:func:`taga_mj.analysis.resim.fine_cycles`)."""
    run = load_run(run_dir)
    ev = run_events(run)
    if len(ev.cycles) and not len(ev.steady_cycles):
        # cycles, none of them steady: a start or a stop, where the cycle
        # figures mean nothing and Fig. 17 is the figure
        print(f"figures: {run_dir}: no steady gait cycle (none starts after "
              f"{TRANSIENT_S:g} s); Fig. 17 only", file=sys.stderr)
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        return fig_start(run, Path(out_dir))
    ga = analyse(run, fine=fine)                     # a refusal writes nothing
    paths = figures(ga, out_dir)
    return paths + fig_start(ga.run, Path(out_dir))
