"""Why the gait stops at about x1.38 of group (c), the neural connections: each member and
subgroup of list J(c) scaled alone, the stride-by-stride drift at and past the bound, and
the Floquet multipliers as the scale grows.

  python scripts/group_c.py [--out renders/] [--parts bounds,drift,floquet,readings,trunk]
      [--jobs 2]
      [--set sim.dt=0.000125]

Every run starts where the claims' range "from the cycle" starts
(:func:`taga_mj.studies.robustness.limit_cycle_state`: the default configuration 20 s from
list K) and walks 20 s with the scaled connections; it walks when it does not fall and its
strides after the first 10 s have a period CV below 1 % (:func:`robustness.walks`, the
claims' criterion).

Parts, each a key of ``OUT/group_c.json`` (``OUT/group_c_dt0.000125_drift-floquet.json``
with ``--set sim.dt=0.000125 --parts drift,floquet``: the set's name and value, then the
parts, when they are not all five):

* ``bounds``: for each scope of :data:`SCOPES` (the whole of J(c), as the claims scale it;
  each member alone; the subgroups the paper may have meant: eq. 27's w_1 and w_2, the
  left-right inhibitions, the fixed weights w0 of J(c); and every weight of eq. 8, J(c)
  with J(b)'s flexor-extensor inhibition w_flex_ext), the low and high bounds found as the
  claims find them (expand from x1 to the paper's x0.5 / x2 and beyond, bisect to 0.01;
  the same steps as :func:`robustness.bisect_side`), with every factor tried.
* ``drift``: the whole group at :data:`DRIFT_FACTORS`: stride by stride (right heel strike
  to right heel strike) the period, the time in each global state s_g1..s_g6, the phase
  (fraction of the stride after the right strike) at which the right hip flexor u_3, the
  right hip extensor u_4 and the trunk extensor u_2 turn on, the left strike's phase, which
  point of the right foot lands first and how long before the other, the lowest pelvis,
  the trunk's lean (least and most forward), the peaks of f(u_2) and f(u_4); and the end of the run (the fall's time and
  reason; in the last stride, the global angle's largest value in each single support).
* ``readings``: the whole group's high bound under each level of every reading of the
  printed text that has a switch (:data:`taga_mj.studies.readings.READINGS`, the
  literal-only levels and list K's start left out: the runs start on the cycle), the
  default walking 20 s from list K under it first.
* ``trunk``: the route of w0_24 = w0_26. The trunk oscillator reaches the limbs only
  through the trunk muscles' torques (eq. 29's T_mr1 = p_1 f(u_1), T_mr2 = p_2 f(u_2): no
  trunk neuron feeds Q_3..Q_14 of eq. 27, S_3..S_14 of eq. 28 or a limb's w0), so the
  trunk-hip connection scaled with the erector spinae's coefficient p_2 lowered
  (:data:`TRUNK_POINTS`), and p_2 raised alone: a test of that route, not a proposed change.
* ``floquet``: for the whole group and for w0_24 = w0_26 (the trunk-hip connection) alone,
  continued factor by factor (each factor's settling strides start at the previous
  factor's cycle), the Floquet multipliers of the loop's own return map (located
  switching, :class:`taga_mj.analysis.floquet.returnmap.LoopMap`) on the section "first
  touchdown of the right foot": the heel or the toe, whichever lands first, the other
  right point free (the package's own section asks for a heel-first strike, which the
  gait loses at x1.375). Newton's fixed point, DP by central differences at 1e-6 of each
  coordinate's range, its six largest multipliers, which point lands first, and the toe's
  touchdown minus the heel's.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from taga_mj.analysis import gait as G
from taga_mj.analysis.floquet.decay import multipliers
from taga_mj.analysis.floquet.newton import FD_STEP, TOL, fixed_point, orbit_scales
from taga_mj.analysis.floquet.returnmap import LoopMap, make_runner, right_touchdown
from taga_mj.analysis.floquet.section import HEEL_R, TOE_R, SectionError
from taga_mj.files import save_json
from taga_mj.model.body import segments as B
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim import loop
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.simulate import simulate
from taga_mj.sim.state import SimState
from taga_mj.studies import robustness as R

J_C = R.GROUPS["connections (c)"][1]
#: label -> the fields scaled together (``connections.*``; ``w_flex_ext`` is J(b)'s).
SCOPES: dict[str, tuple[str, ...]] = {
    "J(c), all six (the claims' group)": J_C,
    "w_1, w_2 (eq. 27 only)": ("w1", "w2"),
    "w_1": ("w1",),
    "w_2": ("w2",),
    "w0 of J(c): left-right and trunk-hip": ("w_hip_lr", "w_knee_lr", "w_ankle_lr",
                                             "w_trunk_hip"),
    "w0 left-right: hips, knees, ankles": ("w_hip_lr", "w_knee_lr", "w_ankle_lr"),
    "w0 hips left-right": ("w_hip_lr",),
    "w0 knees left-right": ("w_knee_lr",),
    "w0 ankles left-right": ("w_ankle_lr",),
    "w0_24 = w0_26 (hip extensors to trunk extensor)": ("w_trunk_hip",),
    "J(c) without w0_24 = w0_26": ("w_hip_lr", "w_knee_lr", "w_ankle_lr", "w1", "w2"),
    "w0_24 = w0_26 with w_1, w_2": ("w_trunk_hip", "w1", "w2"),
    "w0_24 = w0_26 with w0 hips": ("w_trunk_hip", "w_hip_lr"),
    "w0_24 = w0_26 with w0 ankles": ("w_trunk_hip", "w_ankle_lr"),
    "every weight of eq. 8: J(c) and w_flex_ext": J_C + ("w_flex_ext",),
    "w_flex_ext (J(b)) alone": ("w_flex_ext",),
}
DRIFT_FACTORS = (1.0, 1.3, 1.38, 1.4, 1.5)
#: (scope, factors) of the Floquet continuation.
FLOQUET = (
    ("J(c), all six (the claims' group)",
     (1.0, 1.2, 1.3, 1.35, 1.37, 1.375, 1.38, 1.385, 1.39, 1.395, 1.4)),
    ("w0_24 = w0_26 (hip extensors to trunk extensor)",
     (1.0, 1.3, 1.5, 1.54, 1.545, 1.55, 1.555, 1.56)),
)
#: (factor of w0_24 = w0_26, p_2) of the ``trunk`` part (p_2 is 10 in list J(d)).
TRUNK_POINTS = ((1.6, 10.0), (1.6, 8.0), (1.6, 7.0), (2.0, 10.0), (2.0, 7.0), (2.0, 5.0),
                (1.0, 13.0), (1.0, 15.0))
#: Strides walked at each factor before Newton starts.
SETTLE_STRIDES = 20
PARTS = ("bounds", "drift", "floquet", "readings", "trunk")


def scaled(cfg, fields, f: float):
    """``cfg`` with each of ``fields`` times ``f``."""
    c = {k: getattr(cfg.connections, k) * f for k in fields if k != "w_flex_ext"}
    cfg = dataclasses.replace(cfg, connections=dataclasses.replace(cfg.connections, **c))
    if "w_flex_ext" in fields:
        o = cfg.oscillator
        cfg = dataclasses.replace(cfg, oscillator=dataclasses.replace(
            o, w_flex_ext=o.w_flex_ext * f))
    return cfg


_CACHE: dict = {}


def _start(sets: tuple[str, ...]):
    """(setup, the default's state on its cycle, its configuration), once per process."""
    if sets not in _CACHE:
        setup = R.Setup(sets=sets)
        _CACHE[sets] = (setup, R.limit_cycle_state(setup), setup.load())
    return _CACHE[sets]


# -- bounds -------------------------------------------------------------------------

def bound(job) -> dict:
    """One side of one scope: :func:`robustness.bisect_side`'s expansion and bisection."""
    scope, side, sets = job
    setup, state, base = _start(sets)
    tried = []

    def ok(f: float) -> bool:
        r = R.walks(scaled(base, SCOPES[scope], f), setup, state)
        tried.append({"factor": f, **r})
        return r["walks"]

    lo, hi = R.GROUPS["connections (c)"][2]
    steps = ([hi, 1.5 * hi, 2 * hi, 4 * hi, R.FACTOR_MAX] if side == "high"
             else [lo, 0.5 * lo, 0.25 * lo, R.FACTOR_MIN])
    good, bad = 1.0, None
    for f in steps:
        if ok(f):
            good = f
        else:
            bad = f
            break
    while bad is not None and abs(bad - good) > R.TOLERANCE:
        mid = 0.5 * (good + bad)
        if ok(mid):
            good = mid
        else:
            bad = mid
    return {"scope": scope, "side": side, "bound": good, "first_fail": bad,
            "fields": list(SCOPES[scope]), "tried": tried}


def reading_bound(job) -> dict:
    """The whole group's high bound under one reading's level (its overrides ``sets``)."""
    name, level, sets = job
    try:
        r = bound(("J(c), all six (the claims' group)", "high", sets))
    except RuntimeError as e:                   # the default does not walk under it
        r = {"error": str(e)}
    return {"reading": name, "level": level, "sets": list(sets), **r}


def reading_jobs(sets: tuple[str, ...]) -> list[tuple[str, str, tuple[str, ...]]]:
    """(reading, level, overrides) of every switched level but the first (taga-mj's)."""
    from taga_mj.studies.readings import READINGS
    jobs = []
    for r in READINGS:
        if r.literal or all(k.startswith("initial.") for _, o in r.levels for k in o):
            continue
        for level, over in r.levels[1:]:
            jobs.append((r.key, level, sets + tuple(f"{k}={v}" for k, v in over.items())))
    return jobs


def trunk_point(job) -> dict:
    """One point of the ``trunk`` part: the walk from the cycle."""
    f, p2, sets = job
    setup, state, base = _start(sets)
    cfg = scaled(base, ("w_trunk_hip",), f)
    cfg = dataclasses.replace(cfg, rhythmic=dataclasses.replace(cfg.rhythmic, p2=p2))
    return {"w_trunk_hip_factor": f, "p2": p2, **R.walks(cfg, setup, state)}


# -- drift --------------------------------------------------------------------------

def _onset(t, x, a, T):
    up = np.flatnonzero((x[1:] > 0) & (x[:-1] <= 0))
    return float((t[up[0] + 1] - a) / T) if len(up) else None


def drift(job) -> dict:
    """The stride-by-stride record of the whole group at one factor (module docstring)."""
    f, sets = job
    setup, state, base = _start(sets)
    cfg = scaled(base, J_C, f)
    res = simulate(setup.engine(cfg), NeuralController(cfg), 20.0, state=state,
                   record_dt=0.0025)
    t, u, sg = res.t, res.c[:, :14], G.current_global_state(res.extra["s_g"])
    phi = res.extra["phi"]
    hs = G.right_heel_strikes(res)
    hsl = G.heel_strikes(float(t[0]), float(t[-1]), res.dt, res.contact_initial,
                         res.contact_events, side="l")
    ev = np.asarray(res.contact_events).reshape(-1, 3)
    down = {k: ev[(ev[:, 1] == B.CONTACTS.index(k)) & (ev[:, 2] == 1.0), 0]
            for k in ("heel_r", "toe_r")}
    strides = []
    for k in range(len(hs) - 1):
        a, b = hs[k], hs[k + 1]
        m = (t >= a) & (t < b)
        T = float(b - a)
        lh = hsl[(hsl >= a) & (hsl < b)]
        near = lambda times: times[np.abs(times - a) < 0.05]  # noqa: E731
        toe, heel = near(down["toe_r"]), near(down["heel_r"])
        th1 = np.degrees(res.q[m, 2 * B.N_SEG + B.HAT] - math.pi / 2)
        strides.append({
            "t_strike": float(a), "period_s": T,
            "state_s": [float(np.sum(sg[m] == j) * 0.0025) for j in range(1, 7)],
            "hip_flex_r_on": _onset(t[m], u[m, 2], a, T),
            "hip_ext_r_on": _onset(t[m], u[m, 3], a, T),
            "trunk_ext_on": _onset(t[m], u[m, 1], a, T),
            "left_strike_phase": float((lh[0] - a) / T) if len(lh) else None,
            "toe_minus_heel_ms": (float(1e3 * (toe[0] - heel[0]))
                                  if len(toe) and len(heel) else None),
            "pelvis_min_m": float(res.q[m, B.N_SEG + B.PELVIS].min()),
            "trunk_lean_min_deg": float(th1.min()), "trunk_lean_max_deg": float(th1.max()),
            "trunk_ext_peak": float(np.maximum(u[m, 1], 0).max()),
            "hip_ext_r_peak": float(np.maximum(u[m, 3], 0).max())})
    last = {}
    if len(hs):
        m = t >= hs[-1]
        for j, name in ((3, "right"), (6, "left")):   # s_g2-3 right, s_g5-6 left single
            w = m & ((sg == j - 1) | (sg == j))
            last[f"phi_max_deg_{name}_single_support"] = (
                float(np.degrees(phi[w].max())) if w.any() else None)
    return {"factor": f, "status": res.status, "t_fall": res.t_fall, "message": res.message,
            "strides": strides, "last_stride": last}


# -- floquet ------------------------------------------------------------------------

def foot_strike(runner, st: SimState, t_min: float = 0.2, t_max: float = 3.0,
                chunk: int = 100) -> tuple[SimState, int]:
    """The state the loop lands on at the right foot's next first touchdown (heel or toe,
    the other right point free), at least ``t_min`` s after ``st`` (stepped in place),
    and which point landed (:func:`taga_mj.analysis.floquet.returnmap.right_touchdown`)."""
    return right_touchdown(runner, st, t_min, t_max, chunk, points=(HEEL_R, TOE_R))


class FootMap(LoopMap):
    """:class:`LoopMap` on the section of :func:`foot_strike` (both right points free)."""

    def strike(self, st):
        return foot_strike(self.runner, st, self.t_min, self.t_max, self.chunk)[0]

    def to_z(self, st):
        free = st.copy()
        free.latch.engaged[HEEL_R] = free.latch.engaged[TOE_R] = False
        return self.section.to_z(free)


def _toe_minus_heel_ms(runner, st: SimState) -> float | None:
    """From a first touchdown, the other right point's touchdown: toe minus heel [ms]."""
    s = st.copy()
    rows: list = []
    runner.advance(s, int(round(0.05 / runner.engine.dt)), event_rows=rows)
    on = {int(r[loop.EV_POINT]): r[loop.EV_T] for r in rows[::-1]
          if r[loop.EV_ON] == 1.0 and int(r[loop.EV_POINT]) in (HEEL_R, TOE_R)}
    on.setdefault(HEEL_R if st.latch.engaged[HEEL_R] else TOE_R, st.t)
    if HEEL_R in on and TOE_R in on:
        return float(1e3 * (on[TOE_R] - on[HEEL_R]))
    return None


def floquet(job) -> list[dict]:
    """The continuation of one scope over its factors (module docstring)."""
    scope, factors, sets = job
    setup, state, base = _start(sets)
    out, last = [], None
    for f in factors:
        t0 = time.perf_counter()
        runner = make_runner(scaled(base, SCOPES[scope], f), Scheme())
        st = last.copy() if last is not None else state.copy()
        hits, points = [], []
        try:
            for k in range(SETTLE_STRIDES):
                hit, p = foot_strike(runner, st, t_min=0.2 if (last is not None or k) else 0.0)
                hits.append(hit.t)
                points.append(p)
                st = hit.copy()
            gap = _toe_minus_heel_ms(runner, hit)
            engaged = hit.latch.engaged.copy()
            engaged[HEEL_R] = engaged[TOE_R] = False
            pmap = FootMap(runner, engaged)
            z0 = pmap.to_z(hit)
            first = pmap.stride(z0)
            scale = orbit_scales(pmap, z0, period=first[1])
            fp = fixed_point(pmap.stride, z0, scale, fd_step=FD_STEP, tol=TOL, first=first)
            lam = multipliers(fp.jacobian)
            last = hit
            out.append({"factor": f, "period_s": fp.period, "fixed_point_residual": fp.residual,
                        "multipliers": [[float(v.real), float(v.imag)] for v in lam[:6]],
                        "abs": [float(abs(v)) for v in lam[:6]],
                        "first_point": "heel" if p == HEEL_R else "toe",
                        "toe_minus_heel_ms": gap,
                        "settling_periods_s": [float(x) for x in np.diff(hits)],
                        "wall_s": time.perf_counter() - t0})
        except SectionError as e:
            out.append({"factor": f, "error": str(e),
                        "settling_periods_s": [float(x) for x in np.diff(hits)]})
            last = None
        print(f"floquet {scope[:24]:24s} x{f:g}: " + (
            f"max |multiplier| {out[-1]['abs'][0]:.3f}, {out[-1]['first_point']} first"
            if "abs" in out[-1] else out[-1]["error"]), file=sys.stderr, flush=True)
    return [{"scope": scope, "fields": list(SCOPES[scope]), "points": out}]


# -- tables -------------------------------------------------------------------------

def _x(v) -> str:
    return "-" if v is None else f"x{v:.3f}"


def markdown(result: dict) -> str:
    """The tables of docs/claims.md from a result of :func:`main`."""
    out = []
    if result.get("bounds"):
        out += ["| scaled together | from the cycle: low .. high | first factor that falls "
                "(low / high) | meets x0.5 .. x2 |", "|---|---|---|---|"]
        for scope in dict.fromkeys(r["scope"] for r in result["bounds"]):
            side = {r["side"]: r for r in result["bounds"] if r["scope"] == scope}
            lo, hi = side.get("low"), side.get("high")
            meets = (lo is not None and hi is not None and lo["bound"] <= 0.5
                     and hi["bound"] >= 2.0)
            out.append(f"| {scope} | {_x(lo and lo['bound'])} .. {_x(hi and hi['bound'])} | "
                       f"{_x(lo and lo['first_fail'])} / {_x(hi and hi['first_fail'])} | "
                       f"{'yes' if meets else 'no'} |")
        out.append("")
    if result.get("readings"):
        out += ["| reading, level | the default walks under it | J(c)'s high bound from "
                "the cycle |", "|---|---|---|"]
        for r in result["readings"]:
            out.append(f"| {r['reading']} = {r['level']} | {'no' if 'error' in r else 'yes'} | "
                       + (f"{_x(r['bound'])} ({_x(r['first_fail'])} falls)" if "bound" in r
                          else "-") + " |")
        out.append("")
    if result.get("trunk"):
        out += ["| w0_24 = w0_26 | p_2 | from the cycle |", "|---|---|---|"]
        for r in result["trunk"]:
            out.append(f"| x{r['w_trunk_hip_factor']:g} | {r['p2']:g} | "
                       + ("walks" if r["walks"] else f"{r['status']} at {r['t_fall']:.2f} s"
                          if r["t_fall"] is not None else r["status"]) + " |")
        out.append("")
    for d in result.get("drift", []):
        out += [f"J(c) x{d['factor']:g}: {d['status']}"
                + (f", {d['message']}" if d["t_fall"] is not None else "") + "; last stride: "
                + ", ".join(f"{k} {v:.1f}" for k, v in d["last_stride"].items()
                            if v is not None), "",
                "| strike [s] | period [s] | s_g1 .. s_g6 [s] | u_3 on | u_4 on | u_2 on | "
                "left strike | toe - heel [ms] | pelvis min [m] | trunk lean [deg] | "
                "f(u_2), f(u_4) peak |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        f = lambda v, p=3: "-" if v is None else f"{v:.{p}f}"  # noqa: E731
        for s in d["strides"]:
            out.append(f"| {s['t_strike']:.3f} | {s['period_s']:.3f} | "
                       + " ".join(f"{v:.3f}" for v in s["state_s"])
                       + f" | {f(s['hip_flex_r_on'])} | {f(s['hip_ext_r_on'])} | "
                       f"{f(s['trunk_ext_on'])} | {f(s['left_strike_phase'])} | "
                       f"{f(s['toe_minus_heel_ms'], 2)} | {s['pelvis_min_m']:.3f} | "
                       f"{s['trunk_lean_min_deg']:+.1f} .. {s['trunk_lean_max_deg']:+.1f} | "
                       f"{s['trunk_ext_peak']:.2f}, {s['hip_ext_r_peak']:.2f} |")
        out.append("")
    for fl in result.get("floquet", []):
        out += [f"Floquet, {fl['scope']} (continued):", "",
                "| factor | period [s] | first right touchdown | toe - heel [ms] | "
                "largest multipliers |", "|---|---|---|---|---|"]
        for p in fl["points"]:
            if "error" in p:
                out.append(f"| x{p['factor']:g} | - | - | - | no cycle: {p['error']} |")
                continue
            lam = ", ".join(f"{a:.3f}" + ("" if abs(m[1]) < 1e-9 else f" ({m[0]:+.3f}"
                                           f"{m[1]:+.3f}i)")
                            for a, m in list(zip(p["abs"], p["multipliers"]))[:4:1])
            out.append(f"| x{p['factor']:g} | {p['period_s']:.4f} | {p['first_point']} | "
                       f"{'-' if p['toe_minus_heel_ms'] is None else format(p['toe_minus_heel_ms'], '+.2f')}"
                       f" | {lam} |")
        out.append("")
    return "\n".join(out)


# -- main ---------------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("renders"), help="output folder")
    ap.add_argument("--parts", default=",".join(PARTS),
                    help="comma-separated: " + ", ".join(PARTS))
    ap.add_argument("--jobs", type=int, default=2, help="worker processes")
    ap.add_argument("--set", dest="sets", action="append", default=[],
                    metavar="GROUP.NAME=VALUE", help="an override of every run "
                    "(e.g. sim.dt=0.000125)")
    ap.add_argument("--scopes", default=None,
                    help="bounds of these scopes only (labels of SCOPES, separated by ';')")
    ap.add_argument("--table", type=Path, default=None, metavar="JSON",
                    help="print the tables of a result file and exit")
    a = ap.parse_args(argv)
    if a.table is not None:
        import json
        print(markdown(json.loads(a.table.read_text())))
        return 0
    parts = [p for p in a.parts.split(",") if p]
    sets = tuple(a.sets)
    t0 = time.perf_counter()
    scopes = list(SCOPES) if a.scopes is None else a.scopes.split(";")
    jobs = []
    if "floquet" in parts:
        jobs += [("floquet", (s, fs, sets)) for s, fs in FLOQUET]
    if "drift" in parts:
        jobs += [("drift", (f, sets)) for f in DRIFT_FACTORS]
    if "bounds" in parts:
        jobs += [("bound", (s, side, sets)) for s in scopes for side in ("high", "low")]
    if "readings" in parts:
        jobs += [("reading", j) for j in reading_jobs(sets)]
    if "trunk" in parts:
        jobs += [("trunk", (f, p2, sets)) for f, p2 in TRUNK_POINTS]
    fns = {"floquet": floquet, "drift": drift, "bound": bound, "reading": reading_bound,
           "trunk": trunk_point}
    result: dict = {"config": "default", "sets": list(sets), "start": "the default's state "
                    "20 s from list K (the claims' start 'from the cycle')", "horizon_s": 20.0,
                    "criterion": "no fall in 20 s and a stride-period CV below 1 % after 10 s",
                    "scheme": R.Setup().scheme.as_dict(), "paper_range": [0.5, 2.0],
                    "bounds": [], "drift": [], "floquet": [], "readings": [], "trunk": []}
    with ProcessPoolExecutor(a.jobs, mp_context=get_context("spawn")) as ex:
        futs = [(kind, ex.submit(fns[kind], arg)) for kind, arg in jobs]
        for kind, fut in futs:
            r = fut.result()
            if kind == "bound":
                result["bounds"].append(r)
                print(f"bounds {r['scope'][:40]:40s} {r['side']:4s}: x{r['bound']:.3f}"
                      + (f" (x{r['first_fail']:.3f} fails)" if r["first_fail"] else ""),
                      file=sys.stderr, flush=True)
            elif kind == "reading":
                result["readings"].append(r)
                print(f"reading {r['reading']} = {r['level']}: "
                      + (f"x{r['bound']:.3f}" if "bound" in r else r["error"]),
                      file=sys.stderr, flush=True)
            elif kind == "trunk":
                result["trunk"].append(r)
                print(f"trunk w0_24 x{r['w_trunk_hip_factor']:g}, p_2 {r['p2']:g}: "
                      f"{r['status']}", file=sys.stderr, flush=True)
            elif kind == "drift":
                result["drift"].append(r)
                print(f"drift x{r['factor']:g}: {r['status']} {r['message']}",
                      file=sys.stderr, flush=True)
            else:
                result["floquet"] += r
    result["wall_s"] = time.perf_counter() - t0
    tag = "".join(f"_{s.split('.', 1)[-1].replace('=', '')}" for s in sets)
    if set(parts) != set(PARTS):
        tag += "_" + "-".join(parts)
    path = a.out / f"group_c{tag}.json"
    save_json(path, result)
    path.with_suffix(".md").write_text(markdown(result) + "\n")
    print(f"wrote {path} ({result['wall_s']:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
