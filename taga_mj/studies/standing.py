"""Quiet standing: where the paper's "future study" starts.

"How a steady gait is generated starting from a quiet-standing posture should be the
subject of a future study" (section 5). Before a gait can start from standing, the
model has to stand. This module finds the standing start and measures whether the
closed loop holds it.

**The standing start** (:func:`quiet_standing_state`), found in three steps:

1. **The posture.** HAT and pelvis at eq. 30's pelvis reference angle, 0.55 pi, so
   that the trunk and hip terms of eq. 30 are at rest. Both legs straight (the knees
   at eq. 12's extension limit) and parallel, at the one lean that puts the centre of
   gravity (eq. 20) ``cog_ahead`` metres ahead of the middle between heel and toe.
   Both feet flat (theta_f = 0.9849, where the printed alpha_1 and alpha_2 make the
   sole level, reading foot_neutral). The lean is found by a root-find (brentq).
2. **The ground.** The soles sink W / (4 k_g) below the ground: with the COG over
   the middle of the feet, the four springs of eq. 11 carry the weight W. Every heel
   and toe is latched where it stands.
3. **The neurons.** The state of eq. 8 at which du/dt = dv/dt = 0 with the body held
   in that posture, with the sensory inputs and couplings of that frame (eq. 27, 28)
   and the tonic input ``u0``. It is found by a root-find (scipy.optimize.fsolve from
   u = v = 0; the residual is reported).

The closed loop then runs from that state with zero velocities, for ``duration``
seconds. It reports whether it stands (no fall, by the loop's own criteria) and,
after ``settle`` s:
- the COG's sway (its range and SD in x);
- the COP's excursion (eq. 22 over the four points, its range in x);
- the range of each joint angle (eq. 12);
- the range of the neurons' u (zero: no rhythm).

**What the paper's equations do.** With every posture gain 0, the paper's model, the
body falls forward about its ankles and then folds at the knees: the pelvis is below
0.6 m at 1.212 s on either engine. Eq. 30 gives the ankles viscosity only, and its knee
and ankle terms act only in each limb's half of the cycle (s_rst, s_lst of eq. 26),
which is zero in quiet double stance; the trunk and hip terms hold the upper body,
and the rest is an inverted pendulum on the feet. The paper says what it would take:
"In case there is no output from the neural rhythm generator and both limbs touch
the ground, the model could maintain a standing posture by increasing the stiffness
and viscosity at all of the joints". :class:`taga_mj.config.params.PostureParams`
gives the knees and ankles stiffness and viscosity while that foot is on the ground.
The smallest part of it that stands is the ankles' (:data:`POSTURE`); the knees'
alone falls (``taga-mj experiment standing`` measures each). It is off in every
shipped configuration.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..config.load import load_config
from ..config.params import Config
from ..files import write_analysis
from ..model.body import segments as B
from ..model.body.passive import joint_angles
from ..model.neural.controller import NeuralController
from ..model.neural.motor import PELVIS_REFERENCE
from ..sim.engines.factory import Scheme
from ..sim.simulate import simulate
from ..sim.state import SimState

#: The sole is level at this foot angle with the printed alpha_1, alpha_2 (reading foot_neutral).
FLAT_FOOT = 0.9849
#: The tonic input of quiet standing: low enough that the rhythm generator stays at
#: its fixed point (u0 = 6 walks).
STAND_U0 = 0.0
#: The posture term that lets the model stand: the ankles' stiffness and viscosity, about
#: the standing posture's ankle angle (:func:`standing_config`). Chosen by hand, not by a
#: search: k 300, 500 and 2000 N m/rad with b 100 fall, and b 100 or more at 0.25 ms
#: overdrives the light feet (b 200 diverges within 20 ms); k 1000, b 50 stands.
POSTURE = {"k_ankle": 1000.0, "b_ankle": 50.0}
#: Knee gains of the ablation (:data:`VARIANTS`).
KNEES = {"k_knee": 1000.0, "b_knee": 50.0}
#: The engines the standing is measured on.
SCHEMES: tuple[tuple[str, Scheme], ...] = (
    ("reference", Scheme(engine="reference")),
    ("mujoco coupled", Scheme(mode="coupled")),
)


def standing_posture(cfg: Config, cog_ahead: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(q, qd) of quiet standing (the module docstring, steps 1-2): the lean of the
    straight legs that puts the COG ``cog_ahead`` m ahead of the middle between heel
    and toe, feet flat, soles sunk W / (4 k_g), at rest."""
    geom = B.Geometry.from_params(cfg.body)

    def pose(lean: float):
        th = np.array([PELVIS_REFERENCE, PELVIS_REFERENCE, lean, lean, lean, lean,
                       FLAT_FOOT, FLAT_FOOT])
        return B.assemble(0.0, 1.0, th, geom=geom)

    def ahead(lean: float) -> float:
        q, qd = pose(lean)
        pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
        return B.cog(q, geom.mass)[0] - 0.5 * (pos[0, 0] + pos[2, 0]) - cog_ahead

    from scipy.optimize import brentq     # deferred: 0.3 s to import; every command imports this
    lean = brentq(ahead, 0.35 * math.pi, 0.65 * math.pi, xtol=1e-12)
    q, qd = pose(lean)
    pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
    weight = float(geom.mass.sum()) * cfg.body.g
    q[B.Y] -= pos[:, 1].min() + weight / (4.0 * cfg.ground.k_g)
    return q, qd


def standing_config(cfg: Config, q: np.ndarray, u0: float = STAND_U0,
                    posture: dict[str, float] | None = None) -> Config:
    """``cfg`` with the tonic input ``u0`` and the posture term ``posture`` (None: the
    configuration's own, the paper's 0), its set angles the posture's (knees straight,
    the ankle angle of ``q``)."""
    th = q[B.TH]
    post = dataclasses.replace(cfg.posture, **(posture or {}), knee_angle=0.0,
                               ankle_angle=float(th[B.SHANK_R] - th[B.FOOT_R]))
    return dataclasses.replace(cfg, oscillator=dataclasses.replace(cfg.oscillator, u0=u0),
                               posture=post)


def quiet_standing_state(cfg: Config, engine, controller, q: np.ndarray,
                         qd: np.ndarray) -> tuple[SimState, float]:
    """The standing start (step 3): latches where each point stands, and the neurons at
    the fixed point of eq. 8 with the body held at (q, qd). Returns it with the largest
    |du/dt|, |dv/dt| left by the root-find."""
    st = engine.initial(controller, q, qd)
    frame = engine.frame(st.q, st.qd, st.latch)

    def rates(c):
        return controller(0.0, frame, c)[1]

    from scipy.optimize import fsolve     # deferred: 0.3 s to import; every command imports this
    c = fsolve(rates, np.zeros(controller.n_state), xtol=1e-13)
    return SimState(0.0, st.q, st.qd, c, st.latch), float(np.abs(rates(c)).max())


#: The settle of a rest start [s] (:func:`rest_offset`): from the standing start the
#: closed loop comes to rest within about 30 s (max |qd| 3e-6 at 40 s).
REST_S = 40.0
#: The first two guesses of the rest's set-angle offset [rad] (:func:`rest_offset`):
#: about the ankles' deflection under the weight (offset -0.0294 rad for cog_ahead 0 on
#: MuJoCo coupled).
REST_GUESS = (-0.03, -0.028)


def offset_set_angle(cfg: Config, offset: float) -> Config:
    """``cfg`` with the posture term's ankle set angle ``offset`` rad higher (the rest's
    offset of :func:`rest_offset`; 0 leaves ``cfg`` as it is)."""
    if not offset:
        return cfg
    return dataclasses.replace(cfg, posture=dataclasses.replace(
        cfg.posture, ankle_angle=cfg.posture.ankle_angle + offset))


def _feet_middle(cfg: Config, q: np.ndarray, qd: np.ndarray) -> float:
    pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
    return 0.5 * float(pos[0, 0] + pos[2, 0])


def settle_with_offset(cfg: Config, scheme: Scheme, cog_ahead: float, offset: float,
                       settle: float = REST_S):
    """The standing start of ``cog_ahead`` (``cfg`` with its posture term) with the
    posture term's ankle set angle ``offset`` rad off the posture's own, stood
    ``settle`` s: (its configuration, the simulate() result, the COG's x at the end
    less the feet's middle [m])."""
    q, qd = standing_posture(cfg, cog_ahead)
    c = scheme.configure(offset_set_angle(standing_config(cfg, q, cfg.oscillator.u0, None),
                                          offset))
    eng, ctl = scheme.make_engine(c), NeuralController(c)
    st, _ = quiet_standing_state(c, eng, ctl, q, qd)
    r = simulate(eng, ctl, settle, state=st, record_dt=0.05)
    return c, r, float(r.extra["cog"][-1, 0]) - _feet_middle(cfg, q, qd)


@functools.lru_cache(maxsize=16)
def rest_offset(cfg: Config, scheme: Scheme, cog_ahead: float = 0.0,
                settle: float = REST_S, xtol: float = 1e-6) -> float:
    """The offset of the posture term's ankle set angle [rad] at which the standing start
    of ``cog_ahead`` comes to rest with its COG ``cog_ahead`` m ahead of the feet's middle.

    The standing start's posture (:func:`standing_posture`) puts the COG there with every
    spring at rest, but it is not the closed loop's rest: the ankles' set-angle spring
    (:data:`POSTURE`) carries the body's weight only when deflected, so that from it the
    body leans about 45 mm forward and settles there after about 30 s (the heels carry a
    quarter of the weight). The rest over the feet's middle needs the set angle lowered
    by that deflection: a root-find of the offset (the secant method from
    :data:`REST_GUESS` to ``xtol``; the COG's rest is nearly linear in it, 4-5
    evaluations), each evaluation the closed loop stood ``settle`` s (a fall counts with
    its COG at the fall). RuntimeError when it does not converge."""
    from scipy.optimize import root_scalar    # deferred: 0.3 s to import

    def ahead(offset: float) -> float:
        return settle_with_offset(cfg, scheme, cog_ahead, offset, settle)[2] - cog_ahead

    sol = root_scalar(ahead, x0=REST_GUESS[0], x1=REST_GUESS[1], method="secant",
                      xtol=xtol, maxiter=12)
    if not sol.converged or not -0.2 < sol.root < 0.2:
        raise RuntimeError(f"the standing start of cog_ahead {cog_ahead:g} m has no rest over "
                           f"the feet's middle near the set angle ({sol.flag})")
    return float(sol.root)


def stand(cfg: Config, scheme: Scheme, duration: float = 15.0, settle: float = 5.0,
          cog_ahead: float = 0.0, rest: bool = False) -> dict[str, Any]:
    """The closed loop of ``cfg`` from its standing start on ``scheme`` for ``duration``
    s: whether it stands, and sway, COP, joint and neuron ranges after ``settle`` s.
    With ``rest`` the set angle is offset by :func:`rest_offset` and the ranges are
    taken over ``duration`` s after REST_S s (``settle`` is then REST_S)."""
    offset = rest_offset(cfg, scheme, cog_ahead) if rest else 0.0
    q, qd = standing_posture(cfg, cog_ahead)
    base = cfg
    cfg = offset_set_angle(standing_config(cfg, q, cfg.oscillator.u0, None), offset)
    if rest:
        settle, duration = REST_S, REST_S + duration
    ctl = NeuralController(cfg)
    eng = scheme.make_engine(cfg)
    st, resid = quiet_standing_state(cfg, eng, ctl, q, qd)
    t0 = time.perf_counter()
    res = simulate(eng, ctl, duration, state=st, record_dt=0.01)
    wall = time.perf_counter() - t0
    out: dict[str, Any] = {
        "stands": bool(res.success), "message": res.message, "t_end": float(res.t[-1]),
        "fixed_point_residual": resid, "wall_s": wall,
        "lean_deg": math.degrees(float(q[B.TH][B.SHANK_R]) - math.pi / 2),
        "neurons_active": int(np.sum(st.c[:14] > 0.0))}
    if rest:
        out.update(rest_offset_rad=offset, qd_max_at_rest=float(np.abs(res.final.qd).max()),
                   cog_ahead_at_rest_mm=1e3 * (float(res.extra["cog"][-1, 0])
                                               - _feet_middle(base, q, qd)))
    keep = res.t >= settle
    if res.success and keep.any():
        cog = res.extra["cog"][keep, 0]          # eq. 20, as the controller saw it
        cop = res.extra["cop"][keep, 0]          # eq. 22
        ja = np.degrees(np.array([joint_angles(x[B.TH]) for x in res.q[keep]]))
        out.update(
            cog_x_range_mm=1e3 * float(np.ptp(cog)), cog_x_sd_mm=1e3 * float(cog.std()),
            cop_x_range_mm=1e3 * float(np.nanmax(cop) - np.nanmin(cop)),
            joint_range_deg=dict(zip(B.JOINTS, map(float, np.ptp(ja, axis=0)))),
            joint_mean_deg=dict(zip(B.JOINTS, map(float, ja.mean(axis=0)))),
            neuron_u_range=float(np.ptp(res.c[keep, :14], axis=0).max()))
    return out



def experiment_head(name: str, description: str, duration: float, settle: float,
                    config: str = "default", measure: str | None = None, engine: str = "",
                    cog_ahead: float = 0.0) -> str:
    """The head of an experiment file that starts from quiet standing with the posture
    term :data:`POSTURE` at u0 = 0 (``[start] from = "standing"``, at ``cog_ahead`` m when
    not 0), settled ``settle`` s: name, description, ``config``, ``measure``, the
    ``engine`` rows (:func:`taga_mj.studies.protocols.engine_rows`), ``[set]`` and
    ``[start]``; the protocol's rows follow (``taga-mj tune initiation``)."""
    m = f'measure = "{measure}"\n' if measure else ""
    c = f"cog_ahead = {cog_ahead!r}\n" if cog_ahead else ""
    return f'''name = "{name}"
description = "{description}"
config = "{config}"
{m}duration = {duration!r}
{engine}[set]
"oscillator.u0" = 0.0
"posture.k_ankle" = {POSTURE["k_ankle"]!r}
"posture.b_ankle" = {POSTURE["b_ankle"]!r}
[start]
{c}from = "standing"
settle = {settle!r}'''


#: The variants of the posture term measured (name -> gains), from the paper's 0 up.
VARIANTS: tuple[tuple[str, dict[str, float]], ...] = (
    ("the paper (no posture term)", {}),
    ("knees only", dict(KNEES)),
    ("ankles only (POSTURE)", dict(POSTURE)),
    ("knees and ankles", {**KNEES, **POSTURE}),
)


#: Each variant is measured once more at half the configuration's step on this scheme:
#: with the feet flat, a foot's stiff mode on eq. 11's damper keeps the sway at 0.25 ms
#: from converging (7.01 mm held, 7.4-7.5 located; 7.5858 at 0.125 and 0.0625 ms).
HALF_STEP = ("reference", Scheme(engine="reference"))


def run(config: str = "default", sets: tuple[str, ...] = (), duration: float = 15.0,
        settle: float = 5.0, say=print) -> dict[str, Any]:
    """Every variant of :data:`VARIANTS` on every scheme of :data:`SCHEMES` at the
    configuration's step, and on :data:`HALF_STEP` at half of it, from the standing
    start of ``config`` (with ``sets``) at u0 = :data:`STAND_U0`; then the POSTURE
    variant at rest over the feet (:func:`rest_offset`; ``stand(..., rest=True)``)."""
    base = load_config(config, sets)
    rows = []
    t0 = time.perf_counter()
    dt = base.sim.dt
    for vname, gains in VARIANTS:
        for sname, scheme, h in [(n, sc, dt) for n, sc in SCHEMES] + [(*HALF_STEP, dt / 2)]:
            cfg = dataclasses.replace(
                base, oscillator=dataclasses.replace(base.oscillator, u0=STAND_U0),
                posture=dataclasses.replace(base.posture, **gains)).with_sim(dt=h)
            r = stand(cfg, scheme, duration, settle)
            rows.append({"variant": vname, "posture": gains, "engine": sname, "dt": h, **r})
            sname = f"{sname}, {h * 1e3:g} ms"
            _say_row(say, vname, sname, duration, r)
    vname = "ankles only (POSTURE), at rest"
    for sname, scheme, h in [(n, sc, dt) for n, sc in SCHEMES] + [(*HALF_STEP, dt / 2)]:
        cfg = dataclasses.replace(
            base, oscillator=dataclasses.replace(base.oscillator, u0=STAND_U0),
            posture=dataclasses.replace(base.posture, **POSTURE)).with_sim(dt=h)
        r = stand(cfg, scheme, duration, settle, rest=True)
        rows.append({"variant": vname, "posture": dict(POSTURE), "engine": sname, "dt": h,
                     **r})
        _say_row(say, vname, f"{sname}, {h * 1e3:g} ms", duration, r)
    return {"config": config, "sets": list(sets), "u0": STAND_U0, "duration_s": duration,
            "settle_s": settle, "rows": rows, "wall_s": time.perf_counter() - t0}


def _say_row(say, vname: str, sname: str, duration: float, r: dict) -> None:
    say(f"  {vname:30s} {sname:25s} "
        + (f"stands {duration:g} s: COG sway {r['cog_x_range_mm']:.3g} mm "
           f"(SD {r['cog_x_sd_mm']:.3g}), COP {r['cop_x_range_mm']:.3g} mm"
           if r["stands"] else f"falls: {r['message']}")
        + (f"; set angle {r['rest_offset_rad']:+.5f} rad, at rest |qd| <= "
           f"{r['qd_max_at_rest']:.1e}" if "rest_offset_rad" in r else ""))


def markdown(result: dict[str, Any]) -> str:
    """The table of :func:`run`."""
    lines = [f"Quiet standing from the standing start of '{result['config']}', u0 = "
             f"{result['u0']:g}, {result['duration_s']:g} s (ranges after "
             f"{result['settle_s']:g} s; the rows 'at rest' over {result['duration_s']:g} s "
             f"after {REST_S:g} s, with the set angle of standing.rest_offset)", "",
             "| posture term | engine | step [ms] | stands | COG x range / SD [mm] "
             "| COP x range [mm] | largest joint range [deg] | neurons' u range |",
             "|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        head = f"| {r['variant']} | {r['engine']} | {r['dt'] * 1e3:g} |"
        if r["stands"]:
            j = max(r["joint_range_deg"].items(), key=lambda kv: kv[1])
            lines.append(f"{head} yes | {r['cog_x_range_mm']:.3g} / "
                         f"{r['cog_x_sd_mm']:.3g} | {r['cop_x_range_mm']:.3g} | "
                         f"{j[1]:.3g} ({j[0]}) | {r['neuron_u_range']:.3g} |")
        else:
            lines.append(f"{head} no: {r['message']} | | | | |")
    return "\n".join(lines)


def main(out: Path, *, sets: tuple[str, ...] = ()) -> int:
    """``taga-mj experiment standing``: run, write OUT/standing.json and .md."""
    result = run(sets=sets)
    write_analysis(out, "standing", result, markdown(result))
    return 0
