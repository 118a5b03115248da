"""Gait initiation from quiet standing: what a start is measured by.

An initiation experiment (``taga-mj experiment initiation``: the shipped
``taga_mj/config/experiments/initiation.toml``, found by a CMA-ES search over spreads,
``taga-mj tune initiation``)
starts from quiet standing (:mod:`taga_mj.studies.standing`, ``start.from =
"standing"``) and applies a protocol of descending commands: a u0 time course, brief
inputs to chosen oscillators, the posture term's lean and release. Its file says
``measure = "initiation"``, and :func:`measure` adds to the experiment's summary
(``experiment.json``, key ``"initiation"``):

* the first toe-off ``t_first_toe_off`` (either foot; the start of walking);
* ``strides_to_cycle``: right-heel-strike cycles from the first toe-off until the cycle
  periods are within 1 % (:data:`TOLERANCE`) of the steady period of the configuration
  walking from list K, and stay there to the end
  (:func:`taga_mj.studies.experiment.recovery`), with ``t_cycle_from_toe_off``, the time
  from the first toe-off to the start of that stride; ``steady_period_s`` is the
  reference, the mean of the last 5 periods of 30 s from list K on the same scheme
  (:func:`steady_period`, :func:`taga_mj.analysis.gait.reference_cycle`);
* ``steps``: the first five steps after the first toe-off: step k ends at the k-th heel
  strike (either foot, 0.2 s apart at least, the first 0.2 s after the toe-off:
  :func:`taga_mj.analysis.gait.steps_after` with ``t0_is_lift``) and starts at the one
  before (the first at the toe-off); its speed is the pelvis's advance over its time;
* ``apa``: the anticipatory postural adjustment, the COP (eq. 22) and COG (eq. 20) in x
  before the first toe-off: at the protocol's start, the COP's least value and when, at
  the toe-off; ``cop_back_mm`` > 0 when the COP moves backward first, as in people.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np

from ..analysis.gait import (STEP_GAP, recovery, reference_cycle, right_heel_strikes,
                             step_foot_events, steps_after)
from ..config.load import load_config
from ..files import save_json
from ..model.body import segments as B
from ..model.neural.controller import NeuralController
from ..sim.engines.factory import Scheme
from ..sim.schedule import ParameterChange, PeriodicInput, Schedule
from ..sim.simulate import simulate
from . import standing as S
from .protocols import Box

#: The cycle is reached when the periods are within this fraction of the steady one.
TOLERANCE = 0.01
#: How many steps :func:`steps` reports.
N_STEPS = 5


def as_result(run):
    """What the measures read of a run folder's :class:`~taga_mj.analysis.run.Run`
    (``trajectory.npz``): its records, contact events and step, as a simulate() result
    holds them."""
    a = run.arrays
    return SimpleNamespace(t=a["t"], q=a["q"], dt=run.cfg.sim.dt, extra=a,
                           contact_initial=a["contact_initial"],
                           contact_events=a["contact_events"])


def first_toe_off(r) -> float:
    """The first toe-off of either foot of ``r`` (NaN if none)."""
    if not len(r.contact_events):
        return math.nan
    offs = np.concatenate([ev.toe_off_t for ev in step_foot_events(r).values()])
    return float(offs.min()) if len(offs) else math.nan


def steps(r, t0: float, n: int = N_STEPS) -> list[dict[str, Any]]:
    """The first ``n`` steps after ``t0`` (the first toe-off): side, the strike that ends
    it, its duration and speed (the pelvis's x advance over it / its time)."""
    xp = r.q[:, B.X][:, B.PELVIS]
    out, prev = [], t0
    for s in steps_after(r, t0, gap=STEP_GAP, t0_is_lift=True)[:n]:
        ts, side = s["t_strike"], s["side"]
        dx = float(np.interp(ts, r.t, xp) - np.interp(prev, r.t, xp))
        out.append({"side": side, "t_strike": ts, "duration_s": ts - prev,
                    "length_m": dx, "speed_mps": dx / (ts - prev)})
        prev = ts
    return out


def apa(r, t0: float) -> dict[str, float]:
    """The COP (eq. 22) and COG (eq. 20) in x [mm] before ``t0`` (the first toe-off):
    at the start, the COP's least value and when, and at ``t0``; ``cop_back_mm`` is how
    far the COP moved backward from the start."""
    cop, cog = r.extra["cop"][:, 0], r.extra["cog"][:, 0]
    before = (r.t <= t0) & np.isfinite(cop)
    idx = np.flatnonzero(before)
    i = int(idx[np.argmin(cop[before])])
    j = int(idx[-1])
    return {"cop_start_mm": 1e3 * float(cop[0]), "cop_min_mm": 1e3 * float(cop[i]),
            "t_cop_min": float(r.t[i]), "cop_at_toe_off_mm": 1e3 * float(cop[j]),
            "cop_back_mm": 1e3 * float(cop[0] - cop[i]),
            "cog_start_mm": 1e3 * float(cog[0]), "cog_at_toe_off_mm": 1e3 * float(cog[j]),
            "cog_at_cop_min_mm": 1e3 * float(cog[i])}


def steady_period(config: str, scheme: Scheme, dt: float | None = None,
                  duration: float = 30.0) -> float:
    """The steady cycle period of ``config`` on ``scheme``: ``duration`` s from list K,
    the mean of its last 5 right-heel-strike periods."""
    cfg = load_config(config, default="default")
    if dt is not None:
        cfg = cfg.with_sim(dt=dt)
    cfg = scheme.configure(cfg)
    r = simulate(scheme.make_engine(cfg), NeuralController(cfg), duration)
    return reference_cycle(right_heel_strikes(r), n=5)[1]


def strides_to_cycle(r, t0: float, ref: float, tol: float = TOLERANCE,
                     until: float = math.inf) -> tuple[int | None, float | None]:
    """Right-heel-strike strides from the first one at or after ``t0`` until the cycle
    periods are within ``tol`` of ``ref`` to the end (or to ``until``, a stop's onset),
    and the time from ``t0`` to the start of that stride; (None, None) if never or ``r``
    fell."""
    if not r.success or not math.isfinite(t0):
        return None, None
    s = right_heel_strikes(r)
    return _cycle_from(s[s <= until], t0, ref, tol)


def _cycle_from(s: np.ndarray, t0: float, ref: float, tol: float
                ) -> tuple[int | None, float | None]:
    """:func:`strides_to_cycle` of the right heel strikes ``s``."""
    periods = np.diff(s)
    k = (recovery(s[:-1], periods, t0, ref, tol)
         if len(periods) and math.isfinite(t0) else None)
    if k is None:
        return None, None
    after = s[:-1][s[:-1] >= t0]
    return k, float(after[k] - t0)


def describe(m: dict[str, Any]) -> str:
    """One line of the measures ``m`` (:func:`measure`) for the command line."""
    if m["t_first_toe_off"] is None:
        return f"initiation: no toe-off ({m['status']})"
    line = f"initiation: first toe-off at {m['t_first_toe_off']:.3f} s; "
    if m["reached_cycle"]:
        line += (f"the steady cycle ({m['steady_period_s']:.4f} s) {m['strides_to_cycle']} "
                 f"strides ({m['t_cycle_from_toe_off']:.2f} s) after it")
    else:
        line += f"the steady cycle not reached ({m['status']}"
        line += f", fell at {m['t_fall']:.2f} s)" if m["t_fall"] is not None else ")"
    if m.get("steps"):
        line += "; step speeds " + ", ".join(f"{s['speed_mps']:.2f}" for s in m["steps"]) + " m/s"
    if m.get("apa"):
        a = m["apa"]
        line += (f"; the COP {'back' if a['cop_back_mm'] > 0 else 'forward'} "
                 f"{abs(a['cop_back_mm']):.1f} mm before the toe-off")
    return line


def measure(r, ref: float, until: float = math.inf) -> dict[str, Any]:
    """The initiation measures of the run ``r`` (the module docstring) against the steady
    period ``ref`` [s], its cycles counted up to ``until`` [s] (a stop's onset)."""
    t0 = first_toe_off(r)
    out: dict[str, Any] = {"status": r.status, "t_fall": r.t_fall, "steady_period_s": ref,
                           "t_first_toe_off": t0 if math.isfinite(t0) else None}
    k, t_k = strides_to_cycle(r, t0, ref, until=until)
    out.update(strides_to_cycle=k, t_cycle_from_toe_off=t_k, reached_cycle=k is not None)
    if math.isfinite(t0):
        out["steps"] = steps(r, t0)
        out["apa"] = apa(r, t0)
    return out


# -- the protocol ----------------------------------------------------
#
# Only descending commands: no push. A protocol, from t = 0 (after the standing start of
# :func:`standing_start`, with the posture term of standing.POSTURE):
#
# - a forward lean (the anticipatory postural adjustment as a command): from ``t_lean``
#   over ``lean_len`` s, in LEAN_STEPS equal steps, the posture term's ankle set angle
#   ``posture.ankle_angle`` goes up by ``lean`` rad (dorsiflexion: the shank rotates
#   forward over the foot) and its ankle stiffness down to ``k_frac`` of its own;
# - a u0 time course: 0 until ``t_u``, up to ``u_peak`` over ``u_len`` s, down to the
#   default's u0 (6) over ``u_dec`` s, then held (the steady cycle is the default's);
# - brief constant inputs ``amp1``, ``amp2``, ``amp3`` to hip_flex_l, hip_ext_r and
#   knee_flex_l over [t_in, t_in + len_in) (the left leg swings first);
# - the posture term released: its ankle k and b to 0 in REL_STEPS equal steps from
#   ``t_rel`` over ``rel_len`` s.

#: The protocol's numbers, and the box they are searched in (:func:`box`).
NAMES = ("lean", "t_lean", "lean_len", "k_frac", "t_u", "u_len", "u_peak", "u_dec",
         "t_rel", "rel_len", "amp1", "amp2", "amp3", "t_in", "len_in")
LO = (0.0, 0.0, 0.05, 0.1, 0.0, 0.05, 6.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05)
HI = (0.25, 1.0, 1.0, 1.0, 2.0, 2.0, 9.0, 3.0, 3.0, 1.0, 4.0, 4.0, 4.0, 3.0, 1.0)
#: The wider box's upper ends (``wide``).
WIDE_HI = {"u_peak": 12.0, "u_dec": 6.0, "amp1": 8.0, "amp2": 8.0, "amp3": 8.0,
           "rel_len": 2.0}
NEURONS = ("hip_flex_l", "hip_ext_r", "knee_flex_l")
U0 = 6.0                   # the default's tonic input
LEAN_STEPS = 5
REL_STEPS = 5
#: A searched run's length [s]; a check's runs are CHECK_DURATION.
DURATION = 15.0
CHECK_DURATION = 20.0
#: The standing before the protocol [s] (the searches before the rest start).
STAND_S = 3.0
#: The rest start (``Spreading.rest``). The posture of standing.standing_posture is not
#: the closed loop's rest: from it the body leans 45 mm forward over the first 2 s and
#: comes to rest only after about 30 s, so that STAND_S s after it the body is still
#: moving. With ``rest`` the nominal start is standing.rest_offset's: the set angle
#: lowered so that the body comes to rest with its COG over the feet's middle (its
#: cog_ahead), stood REST_S s; a spread starts from that rest with the set angle of the
#: posture cog_ahead + c (with the same offset) and stands SPREAD_REST_S s more (from the
#: geometric posture a spread of +2 mm falls within 4 s).
REST_S = S.REST_S
SPREAD_REST_S = 20.0
#: The spreads' sizes by default: cog_ahead uniform +-COG_SPREAD [m]; every protocol
#: number x (1 + N(0, TIME_SPREAD)).
COG_SPREAD = 0.005
TIME_SPREAD = 0.01
#: A run that reaches the cycle k strides after the first toe-off scores 2 + (1 - k / K_SCALE).
K_SCALE = 15.0
#: With a stride goal G (``tune initiation --stride-goal G``) it scores 3 for k <= G, and
#: 2 + GOAL_MISSED (1 - (k - G) / K_SCALE) beyond it: reaching the cycle within G strides
#: outweighs reaching it at all.
GOAL_MISSED = 0.5
#: A searched candidate whose nominal run falls within this many seconds is not spread
#: (every spread counts at the nominal's score: it saves the runs of a loser).
NOMINAL_CUTOFF = 3.0


#: How the protocol's times are numbered (``timing``): "absolute", each from t = 0; or
#: "relative", the release ``t_rel`` and the inputs' ``t_in`` counted from the rhythm's
#: onset ``t_u`` (a motor program with one trigger; a spread of each number is then a
#: spread of that interval, in proportion to it). Their box in "relative": RELATIVE_BOX.
TIMINGS = ("absolute", "relative")
RELATIVE_BOX = {"t_rel": (-1.0, 2.0), "t_in": (-1.0, 2.0)}
_FROM_ONSET = ("t_rel", "t_in")


def box(wide: bool = False, timing: str = "absolute"):
    """The protocol's box (:class:`taga_mj.studies.protocols.Box`); ``wide``: WIDE_HI;
    ``timing`` "relative": RELATIVE_BOX for the times counted from t_u."""
    lo, hi = np.array(LO), np.array(HI)
    if wide:
        for k, v in WIDE_HI.items():
            hi[NAMES.index(k)] = v
    if timing == "relative":
        for k, (a, b) in RELATIVE_BOX.items():
            lo[NAMES.index(k)], hi[NAMES.index(k)] = a, b
    return Box(NAMES, lo, hi)


def absolute(p: dict[str, float], timing: str = "absolute") -> dict[str, float]:
    """The protocol ``p`` of the ``timing`` family with every time from t = 0 (a time
    before 0 is 0)."""
    if timing == "absolute":
        return p
    if timing != "relative":
        raise ValueError(f"timing {timing!r}; allowed: {', '.join(TIMINGS)}")
    return {k: (max(0.0, p["t_u"] + v) if k in _FROM_ONSET else v) for k, v in p.items()}


def relative(p: dict[str, float]) -> dict[str, float]:
    """The absolute protocol ``p`` in the "relative" family's numbers."""
    return {k: (v - p["t_u"] if k in _FROM_ONSET else v) for k, v in p.items()}


def events(p: dict[str, float], a0: float) -> tuple[list, list, list]:
    """The protocol ``p`` from the set angle ``a0``: (u0 course [(t, u0)], changes
    [(t, key, value)], inputs [(neuron, amplitude, t_on, t_off)])."""
    k0, b0 = S.POSTURE["k_ankle"], S.POSTURE["b_ankle"]
    t1 = p["t_u"] + p["u_len"]
    u0 = [(0.0, 0.0)] + ([(p["t_u"], 0.0)] if p["t_u"] > 1e-9 else []) + [
        (t1, p["u_peak"]), (t1 + p["u_dec"], U0)]
    ch: list[tuple[float, str, float]] = []
    for i in range(LEAN_STEPS):
        f = (i + 1) / LEAN_STEPS
        t = p["t_lean"] + p["lean_len"] * i / (LEAN_STEPS - 1)
        ch.append((t, "posture.ankle_angle", a0 + f * p["lean"]))
        if t < p["t_rel"]:          # the release below sets k from t_rel on
            ch.append((t, "posture.k_ankle", k0 * (1 - f * (1 - p["k_frac"]))))
    for i in range(REL_STEPS):
        f = 1.0 - (i + 1) / REL_STEPS
        t = p["t_rel"] + p["rel_len"] * i / (REL_STEPS - 1)
        ch.append((t, "posture.k_ankle", k0 * p["k_frac"] * f))
        ch.append((t, "posture.b_ankle", b0 * f))
    ins = [(n, p[a], p["t_in"], p["t_in"] + p["len_in"])
           for n, a in zip(NEURONS, ("amp1", "amp2", "amp3"))]
    return u0, ch, ins


def schedule(p: dict[str, float], a0: float):
    """The protocol as the loop's :class:`~taga_mj.sim.schedule.Schedule`."""
    u0, ch, ins = events(p, a0)
    # equal times: the loop applies changes sorted by time (stable), release rows last
    return Schedule(u0=tuple(u0),
                    changes=tuple(ParameterChange(t, k, v) for t, k, v in ch),
                    periodic=tuple(PeriodicInput((n,), a, 0.0, math.pi / 2, on, off)
                                   for n, a, on, off in ins))


def experiment_toml(p: dict[str, float], a0: float, name: str, note: str = "",
                    duration: float = CHECK_DURATION, settle: float = STAND_S,
                    rest: bool = False, config: str = "default", cog_ahead: float = 0.0,
                    engine: str = "") -> str:
    """The protocol as an experiment file of ``config`` (``start.from = "standing"`` at
    ``cog_ahead``, stood ``settle`` s; ``rest``: at the closed loop's rest,
    ``start.rest``; ``engine``: its ``[engine]`` rows), measured as an initiation,
    ``note`` as its head comment; ``a0`` the set angle the lean starts from."""
    u0, ch, ins = events(p, a0)
    r = repr
    head = "".join(f"# {line}\n" for line in note.splitlines())
    walker = "the default's" if config == "default" else f"the {config} configuration's"
    rows = [head + S.experiment_head(
        name, f"quiet standing to {walker} walking: a forward lean, a u0 course, brief "
        "inputs, the posture term released (taga_mj/studies/initiation.py)", duration,
        settle, config=config, measure="initiation", engine=engine, cog_ahead=cog_ahead)
        + ("\nrest = true" if rest else "") + f'''
[u0]
course = [{", ".join(f"[{r(t)}, {r(v)}]" for t, v in u0)}]''']
    for n, a, on, off in ins:
        rows.append(f'[[input]]\nneurons = ["{n}"]\namplitude = {r(a)}\nt_on = {r(on)}\n'
                    f't_off = {r(off)}')
    for t, k, v in sorted(ch, key=lambda c: c[0]):
        rows.append(f'[[change]]\nkey = "{k}"\nvalue = {r(v)}\nt = {r(t)}')
    return "\n".join(rows) + "\n"


# -- the standing starts -----------------------------------------------------------------

def base_config(dt: float | None = None, config: str = "default"):
    """``config`` at u0 = 0 with the posture term of standing.POSTURE (and step ``dt``)."""
    cfg = load_config(config)
    cfg = dataclasses.replace(cfg, oscillator=dataclasses.replace(cfg.oscillator, u0=0.0),
                              posture=dataclasses.replace(cfg.posture, **S.POSTURE))
    if dt is not None:
        cfg = cfg.with_sim(dt=dt)
    return cfg


def _standing_config(scheme: Scheme, cog_ahead: float, dt: float | None, config: str,
                     offset: float = 0.0):
    cfg = base_config(dt, config)
    q, qd = S.standing_posture(cfg, cog_ahead)
    c = S.offset_set_angle(S.standing_config(cfg, q, 0.0, S.POSTURE), offset)
    return scheme.configure(c), q, qd


def set_angle(config: str, cog_ahead: float) -> float:
    """The posture term's ankle set angle of the standing posture ``cog_ahead``."""
    return _standing_config(Scheme(), cog_ahead, None, config)[0].posture.ankle_angle


def standing_start(scheme: Scheme, cog_ahead: float = 0.0, dt: float | None = None,
                   stand_s: float = STAND_S, config: str = "default", offset: float = 0.0):
    """(engine, controller, state after ``stand_s`` s of standing from the standing start
    of the posture ``cog_ahead``, its ankle set angle, ``offset`` rad off the posture's);
    the state's clock at 0."""
    cfg, q, qd = _standing_config(scheme, cog_ahead, dt, config, offset)
    eng, ctl = scheme.make_engine(cfg), NeuralController(cfg)
    st, _ = S.quiet_standing_state(cfg, eng, ctl, q, qd)
    return _stood(eng, ctl, st, stand_s, cfg.posture.ankle_angle)


def _stood(eng, ctl, st, stand_s: float, a0: float):
    r = simulate(eng, ctl, stand_s, state=st)
    if not r.success:
        raise RuntimeError(f"does not stand: {r.message}")
    st = r.final
    st.t, st.n_steps = 0.0, 0
    return eng, ctl, st, a0


_RESTS: dict = {}


def rest_start(scheme: Scheme, cog_ahead: float, c: float, dt: float | None = None,
               config: str = "default"):
    """As :func:`standing_start`, at rest over the feet (:data:`REST_S`): the posture
    ``cog_ahead`` with the set angle of :func:`taga_mj.studies.standing.rest_offset`
    stood REST_S s (once per process), then for ``c`` != 0 SPREAD_REST_S s more with the
    set angle of the posture ``cog_ahead + c`` and the same offset."""
    key = (scheme, cog_ahead, dt, config)
    if key not in _RESTS:
        offset = S.rest_offset(base_config(dt, config), scheme, cog_ahead, REST_S)
        _RESTS[key] = (offset, standing_start(scheme, cog_ahead, dt, REST_S, config, offset))
    offset, (eng, ctl, st0, a0) = _RESTS[key]
    if c == 0.0:
        return eng, ctl, st0, a0
    cfg, _, _ = _standing_config(scheme, cog_ahead + c, dt, config, offset)
    eng, ctl = scheme.make_engine(cfg), NeuralController(cfg)
    return _stood(eng, ctl, st0.copy(), SPREAD_REST_S, cfg.posture.ankle_angle)


# -- spreads, one run and its score ------------------------------------------------------

@dataclass(frozen=True)
class Spreading:
    """How a protocol's spreads are drawn and started: the standing posture's cog_ahead
    uniform in +-``cog_spread`` [m] (its own set angle: a person standing a little
    further forward or back) and every protocol number x (1 + N(0, ``time_spread``));
    ``lean_from`` "own" (the lean a command relative to the spread's own set angle) or
    "nominal" (an absolute target posture, as an experiment file's changes are: the
    posture term brings every spread to the same leaned set angle); ``rest``: start
    from the closed loop's rest (:func:`rest_start`), else :data:`STAND_S` s after the
    standing start."""

    cog_spread: float = COG_SPREAD
    time_spread: float = TIME_SPREAD
    lean_from: str = "own"
    rest: bool = False

    def __post_init__(self):
        if not (math.isfinite(self.cog_spread) and 0 <= self.cog_spread <= 0.02):
            raise ValueError(f"cog_spread {self.cog_spread!r} m must be in [0, 0.02]")
        if not (math.isfinite(self.time_spread) and 0 <= self.time_spread <= 0.1):
            raise ValueError(f"time_spread {self.time_spread!r} must be in [0, 0.1]")
        if self.lean_from not in ("own", "nominal"):
            raise ValueError(f"lean_from {self.lean_from!r} must be 'own' or 'nominal'")

    def start(self, scheme: Scheme, cog0: float, c: float, dt: float | None, config: str):
        """The standing start of the spread ``c`` about ``cog0``: (engine, controller,
        state, the set angle its lean starts from)."""
        if self.rest:
            eng, ctl, st, a0 = rest_start(scheme, cog0, c, dt, config)
            if self.lean_from == "nominal":
                a0 = rest_start(scheme, cog0, 0.0, dt, config)[3]
            return eng, ctl, st, a0
        eng, ctl, st, a0 = standing_start(scheme, cog0 + c, dt, config=config)
        if self.lean_from == "nominal":
            a0 = set_angle(config, cog0)
        return eng, ctl, st, a0

    @property
    def settle(self) -> float:
        """The experiment file's start.settle for the nominal start."""
        return REST_S if self.rest else STAND_S


class Spreads:
    """``n`` seeded spreads (common random numbers): cog_ahead and a relative factor per
    protocol number; spread 0 is the nominal one when ``nominal``."""

    def __init__(self, n: int, seed: int, nominal: bool = True,
                 spreading: Spreading = Spreading()):
        rng = np.random.default_rng(seed)
        self.cog = rng.uniform(-spreading.cog_spread, spreading.cog_spread, n)
        self.fac = 1.0 + rng.normal(0.0, spreading.time_spread, (n, len(NAMES)))
        if nominal:
            self.cog[0], self.fac[0] = 0.0, 1.0
        self.n = n

    def apply(self, i: int, p: dict[str, float]) -> dict[str, float]:
        return {k: v * f for (k, v), f in zip(p.items(), self.fac[i])}

    def apply_timed(self, i: int, p: dict[str, float], timing: str = "absolute"
                    ) -> dict[str, float]:
        """Spread ``i`` of the absolute protocol ``p`` with the numbers of the ``timing``
        family spread (:data:`TIMINGS`), every time from t = 0 again."""
        q = relative(p) if timing == "relative" else p
        return absolute(self.apply(i, q), timing)


def run_one(start, p: dict[str, float], duration: float, ref: float,
            record_dt: float = 0.01, stride_goal: int = 0, tol: float = TOLERANCE):
    """The protocol ``p`` from ``start`` (:meth:`Spreading.start`) for ``duration`` s:
    (the simulate() result, :func:`judge`)."""
    eng, ctl, st, a0 = start
    r = simulate(eng, ctl, duration, state=st.copy(), schedule=schedule(p, a0),
                 record_dt=record_dt)
    return r, judge(r, duration, ref, stride_goal, tol)


def cycle_score(k: int, stride_goal: int = 0) -> float:
    """The score of a run that reaches the cycle k strides after the first toe-off: 2 +
    max(0, 1 - k / K_SCALE); with a stride goal G > 0, 3 for k <= G and 2 + GOAL_MISSED
    max(0, 1 - (k - G) / K_SCALE) beyond."""
    if stride_goal <= 0:
        return 2.0 + max(0.0, 1.0 - k / K_SCALE)
    if k <= stride_goal:
        return 3.0
    return 2.0 + GOAL_MISSED * max(0.0, 1.0 - (k - stride_goal) / K_SCALE)


def judge(r, duration: float, ref: float, stride_goal: int = 0,
          tol: float = TOLERANCE) -> dict:
    """A run's score in [0, 3]: progress, 0.5 t_up / duration + 0.5 min(1, steps after
    the first toe-off / 12) (standing still without a fall scores 0.5); or
    :func:`cycle_score` of k (``stride_goal``) when it is up at the end with its
    right-heel-strike cycle periods within ``tol`` (TOLERANCE) of ``ref`` from k strides
    after the first toe-off on. A search at a ``tol`` below the check's TOLERANCE asks
    for a margin: a run it counts in the cycle is within the check's 1 % with room."""
    t_end = float(r.t_fall) if r.t_fall is not None else float(r.t[-1])
    out: dict[str, Any] = {"status": r.status, "t_end": t_end}
    t0 = first_toe_off(r) if len(r.contact_events) else math.nan
    out["t_first_toe_off"] = t0
    n = len(steps_after(r, t0, t0_is_lift=True)) if math.isfinite(t0) else 0
    out["strikes"] = n
    score = 0.5 * t_end / duration + 0.5 * min(1.0, n / 12.0)
    if r.status == "completed":
        s = right_heel_strikes(r)
        k, t_k = _cycle_from(s, t0, ref, tol)
        out["strides_to_cycle"] = k
        out["last_period"] = float(s[-1] - s[-2]) if len(s) > 1 else None
        if k is not None:
            score = cycle_score(k, stride_goal)
            out["t_cycle_from_toe_off"] = t_k
    out["score"] = score
    return out


#: Where a protocol is run: name -> (label, scheme, dt, configuration, the standing
#: start's cog_ahead about which the spreads are drawn). MuJoCo's own contact (the
#: ``mujoco`` configuration) does not stand 10 s from cog_ahead 0 or -10 mm with the
#: posture term of standing.POSTURE (it falls forward at 2.1-2.5 s, the knee term added or
#: not); from -20 mm it stands. ``adaptive``: the error-controlled step at the configuration's
#: tolerances, where the standing is 4x cheaper than on the fixed step (on which the standing
#: heels' and toes' one-sided damper of eq. 11 switches on and off about twice a step).
SETTINGS = {
    "coupled": ("mujoco coupled", Scheme(mode="coupled"), None, "default", 0.0),
    "reference": ("reference", Scheme(engine="reference"), None, "default", 0.0),
    "fine": ("mujoco coupled dt 0.125 ms", Scheme(mode="coupled"), 1.25e-4, "default", 0.0),
    "adaptive": ("mujoco coupled, adaptive step", Scheme(mode="coupled", step="adaptive"), None,
                 "default", 0.0),
    "mujoco-contact": ("mujoco contact (config mujoco, cog_ahead -20 mm)",
                       Scheme(mode="native", contact="mujoco"), None, "mujoco", -0.02),
    "mujoco-contact-fine": ("mujoco contact (config mujoco, cog_ahead -20 mm), dt 0.125 ms",
                            Scheme(mode="native", contact="mujoco"), 1.25e-4, "mujoco", -0.02),
}


def check(p: dict[str, float], n: int, seed: int,
          settings: tuple[str, ...] = ("coupled", "reference", "fine"),
          spreading: Spreading = Spreading(), timing: str = "absolute", *, path=None,
          say: Callable[[str], None] | None = None) -> dict:
    """The protocol ``p`` over ``n`` spreads (seed ``seed``, no nominal among them) on
    each of ``settings`` (:data:`SETTINGS`), CHECK_DURATION s each; the nominal run's
    steps and APA on each. ``timing`` "relative": the numbers spread are those of
    :func:`relative` (:data:`TIMINGS`). Written to ``path`` (JSON) after each setting;
    ``say`` hears each run."""
    say = say or (lambda _: None)
    sp = Spreads(n, seed, nominal=False, spreading=spreading)
    q = relative(p) if timing == "relative" else p      # the nominal, read as the timing reads it
    result = {"protocol": p, "timing": timing,
              "spreads": {"n": n, "seed": seed, "cog_ahead_m": sp.cog.tolist(),
                          "cog_spread_m": spreading.cog_spread,
                          "time_spread": spreading.time_spread,
                          "lean_from": spreading.lean_from, "rest": spreading.rest},
              "settings": []}
    for name, scheme, dt, config, cog0 in (SETTINGS[s] for s in settings):
        t0 = time.time()
        ref = steady_period(config, scheme, dt)
        nom_start = spreading.start(scheme, cog0, 0.0, dt, config)
        r, j = run_one(nom_start, absolute(q, timing), CHECK_DURATION, ref)
        nominal = dict(j)
        if r.status == "completed" and math.isfinite(j.get("t_first_toe_off", math.nan)):
            nominal["steps"] = steps(r, j["t_first_toe_off"])
            nominal["apa"] = apa(r, j["t_first_toe_off"])
        elif len(r.contact_events):
            tt = first_toe_off(r)
            if math.isfinite(tt):
                nominal["t_first_toe_off"] = tt
                nominal["apa"] = apa(r, tt)
        runs = []
        for i in range(n):
            _, ji = run_one(spreading.start(scheme, cog0, sp.cog[i], dt, config),
                            sp.apply_timed(i, p, timing),
                            CHECK_DURATION, ref, record_dt=0.05)
            runs.append(ji)
            say(f"  {name} spread {i}: {ji['status']} {ji['t_end']:.2f} s, strides "
                f"{ji.get('strides_to_cycle')}")
        ok = [x.get("strides_to_cycle") is not None for x in runs]
        row = {"setting": name, "ref_period_s": ref, "nominal": nominal, "runs": runs,
               "reached": int(sum(ok)), "fraction": float(np.mean(ok)),
               "fell": int(sum(x["status"] != "completed" for x in runs)),
               "wall_s": time.time() - t0}
        result["settings"].append(row)
        say(f"{name}: reference period {ref:.5f} s; nominal {nominal['status']} "
            f"{nominal['t_end']:.2f} s strides {nominal.get('strides_to_cycle')}; spreads "
            f"reach the cycle {sum(ok)}/{n}")
        if path is not None:
            save_json(path, result)
    return result
