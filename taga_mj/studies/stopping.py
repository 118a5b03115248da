"""Stopping: from the limit cycle back to quiet standing, what a stop is measured by,
and the stop protocol (its events, schedule, experiment file, spreads, run and score).

:func:`measure` reads a stop run (a :class:`taga_mj.sim.simulate.SimResult`, e.g. the
perturbed run of :func:`taga_mj.studies.experiment.run`) from the protocol's start
``t_stop`` on (for an experiment file with ``measure = "stop"``: its first perturbation,
``exp.first_perturbation([], result.baseline)``, the onset of its u0 course; for
taga_mj/config/experiments/stop.toml 0.9175 s):

- **steps**: heel strikes of either foot after ``t_stop`` (:func:`taga_mj.analysis.gait.
  steps_after`, timed at the integration step from the latch events) that move that
  foot: its centre advanced more than :data:`STEP_MIN` m between its previous lift-off
  and the strike (a foot that chatters on eq. 11's springs in place is not a step), and
  at least :data:`GAP` s after the previous step counted. ``strides`` is steps / 2 (a
  stride is a right and a left step); ``t_last_step`` the last of them (``t_stop`` when
  there is none).
- **rest**: the pelvis's speed |(dx, dy)/dt| (the recorded states); ``t_rest`` the first
  record time from which it stays below ``rest_speed`` to the end of the run.
- **standing**: ``stands`` when the run did not fall (the loop's own criteria: pelvis
  below 0.6 m, trunk tilt over 45 deg, or divergence), lasted ``stand_s`` s after the
  last step, and is at rest (``t_rest`` not None and at least 1 s before the end).
  ``stood_s``: the time from the last step to the end of the run (or the fall).
- **sway** over the standing part, [max(t_last_step, t_rest) , end]: the pelvis's mean
  and largest speed, its height, the COG (eq. 20) and COP (eq. 22) x ranges and SDs, and
  the feet's stance (the right foot's x minus the left's: a split stance is allowed).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..analysis.gait import reference_cycle, right_heel_strikes, steps_after
from ..config.load import load_config
from ..files import save_json
from ..model.body import segments as B
from ..model.neural.controller import NeuralController
from ..sim.engines.factory import Scheme
from ..sim.schedule import ParameterChange, PeriodicInput, Schedule
from ..sim.simulate import settled_state, simulate
from . import standing as S
from .protocols import Box, engine_rows

#: A strike counts as a step when its foot advanced at least this far [m] since it lifted.
STEP_MIN = 0.03
#: Steps closer than this [s] to the previous step are one (the springs' chatter).
GAP = 0.2
#: The pelvis counts as at rest below this speed [m/s].
REST_SPEED = 0.02
#: Standing after the last step [s] that counts as standing.
STAND_S = 10.0

def steps(res, t_stop: float, step_min: float = STEP_MIN, gap: float = GAP) -> list[dict]:
    """The steps after ``t_stop`` (the module docstring): side, strike time, the foot's
    lift-off and advance [m] since it (:func:`taga_mj.analysis.gait.steps_after`, each
    foot moved at least ``step_min``)."""
    return steps_after(res, t_stop, gap=gap, min_advance=step_min)


def pelvis_speed(res) -> np.ndarray:
    """|(dx, dy)/dt| of the pelvis at the record times [m/s]."""
    return np.hypot(res.qd[:, B.X][:, B.PELVIS], res.qd[:, B.Y][:, B.PELVIS])


def rest_time(t: np.ndarray, speed: np.ndarray, rest_speed: float = REST_SPEED,
              after: float = -math.inf) -> float | None:
    """The first time at or after ``after`` from which ``speed`` stays below
    ``rest_speed`` to the end; None when it is not below it at the end."""
    fast = np.flatnonzero((speed >= rest_speed) | ~np.isfinite(speed))
    i = 0 if len(fast) == 0 else int(fast[-1]) + 1
    if i >= len(t):
        return None
    return float(max(t[i], after)) if after > -math.inf else float(t[i])


def measure(result, t_stop: float, *, stand_s: float = STAND_S,
            rest_speed: float = REST_SPEED) -> dict[str, Any]:
    """The measures of a stop run from the protocol's start ``t_stop`` [s] on (the
    module docstring). ``result``: a SimResult (the perturbed run of an experiment)."""
    t_end = float(result.t_fall) if result.t_fall is not None else float(result.t[-1])
    fell = not result.success
    st = steps(result, t_stop)
    t_last = st[-1]["t_strike"] if st else float(t_stop)
    speed = pelvis_speed(result)
    t_rest = rest_time(result.t, speed, rest_speed) if not fell else None
    if t_rest is not None and t_rest > float(result.t[-1]) - 1.0:
        t_rest = None                       # below it only in the last second: not rest
    stood = t_end - t_last
    stands = bool(not fell and stood >= stand_s - 1e-9 and t_rest is not None)
    out: dict[str, Any] = {
        "t_stop": float(t_stop), "status": result.status, "fell": fell,
        "t_end": t_end, "t_fall": None if result.t_fall is None else float(result.t_fall),
        "steps": len(st), "strides": len(st) / 2.0,
        "step_times": [r["t_strike"] for r in st], "step_sides": [r["side"] for r in st],
        "step_advance_m": [r["advance_m"] for r in st],
        "t_last_step": t_last, "time_to_last_step_s": t_last - float(t_stop),
        "t_rest": t_rest,
        "time_to_rest_s": None if t_rest is None else max(0.0, t_rest - float(t_stop)),
        "stood_s": stood, "stands": stands, "stand_s": stand_s, "rest_speed": rest_speed,
    }
    t0 = max(t_last, t_rest if t_rest is not None else t_last)
    keep = (result.t >= t0) & (result.t <= t_end)
    if keep.sum() >= 2:
        sp = speed[keep]
        xf = result.q[keep][:, B.X]
        out["standing"] = {
            "from_s": float(t0), "to_s": t_end,
            "pelvis_speed_mean": float(np.mean(sp)), "pelvis_speed_max": float(np.max(sp)),
            "pelvis_height_m": float(np.mean(result.q[keep][:, B.Y][:, B.PELVIS])),
            "stance_m": float(np.mean(xf[:, B.FOOT_R] - xf[:, B.FOOT_L])),
        }
        for name in ("cog", "cop"):
            if name in result.extra:
                v = result.extra[name][keep, 0]
                v = v[np.isfinite(v)]
                if len(v):
                    out["standing"][f"{name}_x_range_mm"] = 1e3 * float(np.ptp(v))
                    out["standing"][f"{name}_x_sd_mm"] = 1e3 * float(np.std(v))
    return out


def describe(m: dict[str, Any]) -> str:
    """One line of the measures ``m`` (:func:`measure`) for the command line."""
    line = (f"stop: from {m['t_stop']:.3f} s, {m['steps']} steps ({m['strides']:g} strides), "
            f"the last at {m['t_last_step']:.3f} s")
    if m["fell"]:
        return line + f"; fell at {m['t_end']:.2f} s ({m['status']}), {m['stood_s']:.2f} s after it"
    line += ("; at rest (pelvis below "
             f"{m['rest_speed']:g} m/s) from {m['t_rest']:.2f} s" if m["t_rest"] is not None
             else "; not at rest at the end")
    line += (f"; stands {m['stood_s']:.1f} s after the last step" if m["stands"] else
             f"; does not stand {m['stand_s']:g} s ({m['stood_s']:.1f} s after the last step)")
    s = m.get("standing")
    if s:
        line += (f"; stance {s['stance_m']:+.2f} m (right foot minus left), pelvis "
                 f"{s['pelvis_height_m']:.3f} m high")
        if "cog_x_range_mm" in s:
            line += f", COG x range {s['cog_x_range_mm']:.1f} mm"
        if "cop_x_range_mm" in s:
            line += f", COP x range {s['cop_x_range_mm']:.1f} mm"
    return line


# -- the protocol ------------------------------------------------------------------------
#
# Only descending commands: no push. The start: the configuration walked SETTLE s from
# list K on the scheme (the experiment's ``[start] from = "limit_cycle"``); t = 0 there.
# The protocol is timed from t_0 = t_hs + ``phase`` T, t_hs the first right heel strike
# HS_AFTER s or more into the unperturbed walk from that start and T its cycle period
# (:func:`limit_cycle_start`, :func:`taga_mj.analysis.gait.reference_cycle`):
#
# - u0 down: u0 from the default's 6 at t_0 linearly to ``u_end`` at t_0 + ``u_len``,
#   then held;
# - the posture term on (:class:`taga_mj.config.params.PostureParams`, acting on each
#   knee and ankle while its foot is on the ground): its set angles ``ankle_angle`` (an
#   offset ``a_ankle`` from the quiet-standing ankle angle of studies/standing.py) and
#   ``knee_angle`` at t_0, its gains k_ankle, b_ankle, k_knee, b_knee up to their values
#   in P_STEPS equal steps from t_0 + ``t_post`` over ``post_len`` s;
# - brief constant inputs ``amp_r``, ``amp_l`` (signed) to hip_flex_r and hip_flex_l over
#   [t_0 + ``t_in``, t_0 + ``t_in`` + ``len_in``) (a command to shorten or lengthen the
#   last swing, or bring the trailing foot alongside).
# - the trailing leg's last step (the numbers TRAIL; a protocol without them has none):
#   constant inputs ``trail_hip``, ``trail_knee`` and ``trail_ankle`` (signed) to the
#   trailing side's hip_flex, knee_flex and ankle_flex over [t_0 + ``t_trail``, t_0 +
#   ``t_trail`` + ``len_trail``): a swing that brings that foot beside the other. The
#   trailing side (:func:`trailing_side`): the right when the onset's phase lies in the
#   first half of the cycle after the right heel strike (the left foot is in swing and
#   lands first), the left otherwise.
#
# The score of one run (:func:`judge`, higher is better), the run RUN_AFTER s long after
# t_0 (CHECK_AFTER for a check), read by :func:`measure`:
#
# - it falls: 0.5 (t_fall - t_0) / RUN_AFTER, in [0, 0.5];
# - it is up at the end: 1 + 0.5 / (1 + v / 0.05), v the pelvis's mean speed over the last
#   2 s (walking on at 1.1 m/s scores about 1.02, at rest about 1.4), + 0.5 min(1, stood /
#   10 s) (stood: from the last step to the end);
# - it stands (``measure``'s ``stands``): 2 + max(0, 1 - steps / 12) (steps after t_0; 6
#   steps, 3 strides, score 2.5);
# - with ``tiebreak`` (the many protocols that stand in 2 steps tie at 2.83): a standing
#   run scores TIEBREAK (1 - time to rest / RUN_AFTER) + TIEBREAK (1 - min(1, |stance| /
#   1 m)) more (stance: the feet's mean x distance while it stands; sooner at rest, feet
#   closer together).
# - with ``feet`` (the stop ends as people stop, the trailing foot beside the other):
#   a standing run scores 2 + FEET_STEPS_W max(0, 1 - steps / 12) + (1 - FEET_STEPS_W)
#   max(0, 1 - |stance| / FEET_SCALE) instead; it *ends together* (``together``) when
#   it stands, |stance| <= FEET_TOGETHER and in at most FEET_MAX_STEPS steps.
#
# A spread (:class:`Spreads`): ``phase`` + U(-PHASE_SPREAD, PHASE_SPREAD) (the stop
# onset's phase), every other protocol number times (1 + N(0, TIME_SPREAD)) (the
# trailing step's drawn after the others', so that a spread of the other numbers is the
# same with or without it).

#: The protocol's numbers, and the box they are searched in (:data:`BOX`).
NAMES = ("phase", "u_len", "u_end", "t_post", "post_len", "k_ankle", "b_ankle", "a_ankle",
         "k_knee", "b_knee", "knee_angle", "amp_r", "amp_l", "t_in", "len_in")
LO = (0.0, 0.05, -1.0, 0.0, 0.0, 0.0, 0.0, -0.3, 0.0, 0.0, -0.4, -6.0, -6.0, 0.0, 0.05)
HI = (1.0, 3.0, 3.0, 3.0, 1.0, 3000.0, 80.0, 0.3, 3000.0, 80.0, 0.0, 6.0, 6.0, 2.0, 1.0)
BOX = Box(NAMES, LO, HI)
#: The trailing leg's last step: its numbers and their box's ends (``tune stop --feet``
#: searches BOX and these: :data:`BOX_TRAIL`).
TRAIL = ("t_trail", "len_trail", "trail_hip", "trail_knee", "trail_ankle")
TRAIL_LO = (0.0, 0.05, 0.0, 0.0, -6.0)
TRAIL_HI = (2.0, 1.0, 12.0, 12.0, 6.0)
BOX_TRAIL = Box(NAMES + TRAIL, LO + TRAIL_LO, HI + TRAIL_HI)
#: A protocol without a trailing step, in BOX_TRAIL: no inputs, the times the box's centre.
TRAIL_OFF = {"t_trail": 1.0, "len_trail": 0.5, "trail_hip": 0.0, "trail_knee": 0.0,
             "trail_ankle": 0.0}
TRAIL_NEURONS = ("hip_flex", "knee_flex", "ankle_flex")
NEURONS = ("hip_flex_r", "hip_flex_l")
U0 = 6.0                   # the default's tonic input
#: [s] from list K to the limit cycle (the experiment's settle).
SETTLE = 20.0
#: [s]: t_hs is the first right heel strike this far or more into the walk from the start.
HS_AFTER = 0.3
#: [s] of the walk from the start whose strikes give t_hs and the period.
AHEAD = 8.0
P_STEPS = 4
#: A searched run's length after t_0 [s]; a check's runs are CHECK_AFTER.
RUN_AFTER = 13.0
CHECK_AFTER = 15.0
#: ``tiebreak``: the weight of each tie-breaking term.
TIEBREAK = 0.05
#: ``feet``: the feet's mean x distance [m] while standing at most this is feet together
#: (half the foot's heel-to-toe distance, 0.21 m, eq. 10's triangle), reached in
#: at most FEET_MAX_STEPS steps (2 strides); the score's stance scale [m] (the split stance
#: of the stop found without the trailing step, 0.60 m) and the weight of its steps.
FEET_TOGETHER = 0.10
FEET_MAX_STEPS = 4
FEET_SCALE = 0.6
FEET_STEPS_W = 0.25
#: The spreads' sizes by default: the onset's phase uniform +-PHASE_SPREAD [cycles];
#: every other protocol number x (1 + N(0, TIME_SPREAD)).
PHASE_SPREAD = 0.05
TIME_SPREAD = 0.01
#: A candidate whose nominal run falls within this many seconds of t_0 is not spread.
NOMINAL_CUTOFF = 2.0
#: The parts of the protocol an ablation can leave out (:func:`without`): their numbers.
PARTS = {"inputs": ("amp_r", "amp_l"), "knee": ("k_knee", "b_knee"),
         "ankle": ("k_ankle", "b_ankle"), "trail": ("trail_hip", "trail_knee", "trail_ankle")}

#: Where a stop is run: name -> (label, scheme, dt, configuration).
SETTINGS = {
    "coupled": ("mujoco coupled", Scheme(mode="coupled"), None, "default"),
    "reference": ("reference", Scheme(engine="reference"), None, "default"),
    "fine": ("mujoco coupled, dt 0.125 ms", Scheme(mode="coupled"), 1.25e-4, "default"),
    "mujoco-contact": ("mujoco contact, config mujoco", Scheme(mode="native", contact="mujoco"), None,
                       "mujoco"),
    "mujoco-contact-fine": ("mujoco contact, config mujoco, dt 0.125 ms",
                            Scheme(mode="native", contact="mujoco"), 1.25e-4, "mujoco"),
}


@dataclass(frozen=True)
class LimitCycleStart:
    """A stop's start: engine, controller and the state SETTLE s from list K (its clock at
    0), and the reference cycle of the walk on from there: ``t_hs``, ``period``; ``a0``
    the quiet-standing ankle angle the ankle's set angle is offset from."""

    eng: Any
    ctl: Any
    state: Any
    t_hs: float
    period: float
    a0: float


def stand_ankle_angle() -> float:
    """The quiet-standing ankle angle theta_shank - theta_foot of studies/standing.py."""
    q, _ = S.standing_posture(load_config("default"))
    th = q[B.TH]
    return float(th[B.SHANK_R] - th[B.FOOT_R])


def limit_cycle_start(scheme: Scheme, dt: float | None = None,
                      config: str = "default") -> LimitCycleStart:
    """The start of a stop of ``config`` on ``scheme`` (step ``dt``): the state SETTLE s
    from list K and the reference cycle of the AHEAD s walk on from it (the origin from
    HS_AFTER s, the period over the whole walk)."""
    cfg = load_config(config)
    if dt is not None:
        cfg = cfg.with_sim(dt=dt)
    cfg = scheme.configure(cfg)
    eng, ctl = scheme.make_engine(cfg), NeuralController(cfg)
    st = settled_state(eng, ctl, SETTLE, "default").copy()
    st.t, st.n_steps = 0.0, 0
    r = simulate(eng, ctl, AHEAD, state=st.copy(), record_dt=0.05)
    t_hs, period = reference_cycle(right_heel_strikes(r), HS_AFTER, periods_from=-math.inf)
    return LimitCycleStart(eng, ctl, st, t_hs, period, stand_ankle_angle())


def t_zero(p: dict[str, float], ref: LimitCycleStart) -> float:
    """The protocol's onset t_0 = t_hs + phase T."""
    return ref.t_hs + p["phase"] * ref.period


def trailing_side(phase: float) -> str:
    """The trailing side of a stop whose onset lies ``phase`` cycles after a right heel
    strike ("r" or "l"; the protocol's comment above)."""
    return "r" if phase % 1.0 < 0.5 else "l"


def events(p: dict[str, float], ref: LimitCycleStart) -> tuple[list, list, list]:
    """The protocol ``p`` from ``ref``: (u0 course [(t, u0)], changes [(t, key, value)],
    inputs [(neuron, amplitude, t_on, t_off)]), absolute times from the start."""
    t0 = t_zero(p, ref)
    u0 = [(0.0, U0), (t0, U0), (t0 + p["u_len"], p["u_end"])]
    ch: list[tuple[float, str, float]] = [
        (t0, "posture.ankle_angle", ref.a0 + p["a_ankle"]),
        (t0, "posture.knee_angle", p["knee_angle"])]
    for i in range(P_STEPS):
        f = (i + 1) / P_STEPS
        t = t0 + p["t_post"] + (p["post_len"] * i / (P_STEPS - 1) if P_STEPS > 1 else 0.0)
        for k in ("k_ankle", "b_ankle", "k_knee", "b_knee"):
            ch.append((t, f"posture.{k}", f * p[k]))
    on = t0 + p["t_in"]
    ins = [(n, p[a], on, on + p["len_in"]) for n, a in zip(NEURONS, ("amp_r", "amp_l"))]
    if "t_trail" in p:
        side, on = trailing_side(p["phase"]), t0 + p["t_trail"]
        ins += [(f"{n}_{side}", p[a], on, on + p["len_trail"])
                for n, a in zip(TRAIL_NEURONS, ("trail_hip", "trail_knee", "trail_ankle"))]
    return u0, ch, ins


def schedule(p: dict[str, float], ref: LimitCycleStart) -> Schedule:
    """The protocol as the loop's :class:`~taga_mj.sim.schedule.Schedule`."""
    u0, ch, ins = events(p, ref)
    return Schedule(u0=tuple(u0),
                    changes=tuple(ParameterChange(t, k, v) for t, k, v in ch),
                    periodic=tuple(PeriodicInput((n,), a, 0.0, math.pi / 2, on, off)
                                   for n, a, on, off in ins if a != 0.0))


def without(p: dict[str, float], parts: str) -> dict[str, float]:
    """The protocol ``p`` without the comma-separated ``parts`` (:data:`PARTS`: their
    numbers 0; an ablation)."""
    out = dict(p)
    for part in filter(None, parts.split(",")):
        if part not in PARTS:
            raise ValueError(f"--without: {part!r}; allowed: {', '.join(PARTS)}")
        out.update(dict.fromkeys((k for k in PARTS[part] if k in out), 0.0))
    return out


def experiment_toml(p: dict[str, float], ref: LimitCycleStart, name: str = "stop",
                    note: str = "", duration: float | None = None,
                    setting: str = "coupled") -> str:
    """The protocol as an experiment file (``start.from = "limit_cycle"``, settled SETTLE
    s), ``note`` as its head comment, on ``setting``'s configuration and contact; its
    duration by default to a whole second CHECK_AFTER + 1 s after t_0."""
    u0, ch, ins = events(p, ref)
    config = SETTINGS[setting][3]
    duration = float(round(t_zero(p, ref) + CHECK_AFTER + 1.0)) if duration is None else duration
    r = repr
    step = ", the trailing leg's last step" if "t_trail" in p else ""
    head = "".join(f"# {line}\n" for line in note.splitlines())
    rows = [head + f'''name = "{name}"
description = "the {config} configuration's limit cycle back to quiet standing: u0 down, the posture term on, brief hip inputs{step} (taga_mj/studies/stopping.py)"
config = "{config}"
duration = {duration!r}
measure = "stop"
{engine_rows(SETTINGS[setting][1])}[start]
from = "limit_cycle"
settle = {SETTLE!r}
[u0]
course = [{", ".join(f"[{r(t)}, {r(v)}]" for t, v in u0)}]''']
    for n, a, on, off in ins:
        if a != 0.0:
            rows.append(f'[[input]]\nneurons = ["{n}"]\namplitude = {r(a)}\nt_on = {r(on)}\n'
                        f't_off = {r(off)}')
    for t, k, v in sorted(ch, key=lambda c: c[0]):
        rows.append(f'[[change]]\nkey = "{k}"\nvalue = {r(v)}\nt = {r(t)}')
    return "\n".join(rows) + "\n"


# -- one run, its score, the spreads and a check -----------------------------------------

def run_one(ref: LimitCycleStart, p: dict[str, float], after: float,
            record_dt: float = 0.02, tiebreak: bool = False, feet: bool = False):
    """The protocol ``p`` from ``ref`` until ``after`` s after its t_0: (the simulate()
    result, :func:`judge`)."""
    t0 = t_zero(p, ref)
    r = simulate(ref.eng, ref.ctl, t0 + after, state=ref.state.copy(),
                 schedule=schedule(p, ref), record_dt=record_dt)
    return r, judge(r, t0, after, tiebreak, feet)


def judge(r, t0: float, after: float, tiebreak: bool = False, feet: bool = False) -> dict:
    """The run's score (the protocol's comment above) and its measures; ``together``
    whether it ends with the feet together (scored with ``feet``)."""
    if tiebreak and feet:
        raise ValueError("a stop is scored with the tie-break or with the feet, not both")
    m = measure(r, t0)
    out = {k: m[k] for k in ("status", "t_end", "steps", "strides", "t_last_step", "t_rest",
                             "stood_s", "stands")}
    out["t0"] = t0
    stance = (m.get("standing") or {}).get("stance_m") if m["stands"] else None
    out["stance_m"] = stance
    out["together"] = bool(stance is not None and abs(stance) <= FEET_TOGETHER
                           and m["steps"] <= FEET_MAX_STEPS)
    if m["fell"]:
        score = 0.5 * min(1.0, max(0.0, m["t_end"] - t0) / after)
    else:
        sp = pelvis_speed(r)
        v = float(np.mean(sp[r.t >= r.t[-1] - 2.0]))
        out["v_end"] = v
        score = 1.0 + 0.5 / (1.0 + v / 0.05) + 0.5 * min(1.0, m["stood_s"] / STAND_S)
        if m["stands"]:
            score = 2.0 + max(0.0, 1.0 - m["steps"] / 12.0)
            out["standing"] = m.get("standing")
            out["time_to_rest_s"] = m["time_to_rest_s"]
            split = 1.0 if stance is None else abs(stance)
            if feet:
                score = (2.0 + FEET_STEPS_W * max(0.0, 1.0 - m["steps"] / 12.0)
                         + (1.0 - FEET_STEPS_W) * max(0.0, 1.0 - split / FEET_SCALE))
            if tiebreak:
                score += TIEBREAK * (max(0.0, 1.0 - m["time_to_rest_s"] / after)
                                     + max(0.0, 1.0 - split))
    out["score"] = score
    return out


class Spreads:
    """``n`` seeded spreads (common random numbers): a phase shift uniform in
    +-``phase_spread`` cycles and a relative factor 1 + N(0, ``time_spread``) per other
    protocol number; spread 0 is the nominal one when ``nominal``."""

    def __init__(self, n: int, seed: int, nominal: bool = True,
                 phase_spread: float = PHASE_SPREAD, time_spread: float = TIME_SPREAD):
        if not (math.isfinite(phase_spread) and 0 <= phase_spread <= 0.5):
            raise ValueError(f"phase_spread {phase_spread!r} cycles must be in [0, 0.5]")
        if not (math.isfinite(time_spread) and 0 <= time_spread <= 0.1):
            raise ValueError(f"time_spread {time_spread!r} must be in [0, 0.1]")
        rng = np.random.default_rng(seed)
        self.dphase = rng.uniform(-phase_spread, phase_spread, n)
        others = rng.normal(0.0, time_spread, (n, len(NAMES)))
        self.fac = 1.0 + np.hstack([others, rng.normal(0.0, time_spread, (n, len(TRAIL)))])
        if nominal:
            self.dphase[0], self.fac[0] = 0.0, 1.0
        self.n = n

    def apply(self, i: int, p: dict[str, float]) -> dict[str, float]:
        """The protocol ``p`` (BOX's numbers, and TRAIL's when it has them) of spread ``i``."""
        fac = dict(zip(NAMES + TRAIL, self.fac[i]))
        out = {k: v * fac[k] for k, v in p.items()}
        out["phase"] = p["phase"] + self.dphase[i]
        return out


def check(p: dict[str, float], n: int, seed: int, settings: tuple[str, ...] = ("coupled",),
          *, phase_spread: float = PHASE_SPREAD, time_spread: float = TIME_SPREAD,
          path=None, say: Callable[[str], None] | None = None) -> dict:
    """The protocol ``p`` over ``n`` spreads (seed ``seed``, no nominal among them), and
    nominal, on each of ``settings`` (:data:`SETTINGS`), CHECK_AFTER s after t_0 each;
    on each, t_0 is timed from that walk's own right heel strike and period. Written to
    ``path`` (JSON) after each setting; ``say`` hears each run."""
    say = say or (lambda _: None)
    sp = Spreads(n, seed, nominal=False, phase_spread=phase_spread, time_spread=time_spread)
    result = {"protocol": p, "spreads": {"n": n, "seed": seed, "dphase": sp.dphase.tolist(),
                                         "phase_spread": phase_spread,
                                         "time_spread": time_spread},
              "check_after_s": CHECK_AFTER, "settings": []}
    for name, scheme, dt, config in (SETTINGS[s] for s in settings):
        t_start = time.time()
        ref = limit_cycle_start(scheme, dt, config=config)
        _, nominal = run_one(ref, p, CHECK_AFTER)
        runs = []
        for i in range(n):
            _, ji = run_one(ref, sp.apply(i, p), CHECK_AFTER, record_dt=0.05)
            runs.append(ji)
            say(f"  {name} spread {i}: {ji['status']} {ji['t_end']:.2f} s, steps "
                f"{ji['steps']}, stands {ji['stands']}"
                + (f", stance {ji['stance_m']:+.2f} m" if ji["stance_m"] is not None else ""))
        ok = [x["stands"] for x in runs]
        together = [x["together"] for x in runs]
        row = {"setting": name, "scheme": scheme.as_dict(), "config": config,
               "t_hs": ref.t_hs, "period_s": ref.period, "nominal": nominal, "runs": runs,
               "stood": int(sum(ok)), "fraction": float(np.mean(ok)),
               "fell": int(sum(x["status"] != "completed" for x in runs)),
               "steps_of_standing": [x["steps"] for x in runs if x["stands"]],
               "stance_of_standing_m": [x["stance_m"] for x in runs if x["stands"]],
               "together": int(sum(together)), "together_fraction": float(np.mean(together)),
               "wall_s": time.time() - t_start}
        result["settings"].append(row)
        say(f"{name}: nominal {nominal['status']} {nominal['t_end']:.2f} s steps "
            f"{nominal['steps']} stands {nominal['stands']}; spreads stand {sum(ok)}/{n}, "
            f"{sum(together)}/{n} with the feet together")
        if path is not None:
            save_json(path, result)
    return result
