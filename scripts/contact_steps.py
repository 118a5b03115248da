#!/usr/bin/env python3
"""What makes a walk on MuJoCo's own contact depend on the step: one part at a time, at three steps.

    python scripts/contact_steps.py [--rows KEY,KEY,...] [--dts 0.00025,0.000125,0.0000625]
                                    [--duration 30] [--jobs 2] [--out renders/contact_steps.json]

Each row is a configuration and scheme on MuJoCo's own contact (``--contact mujoco``),
run ``--duration`` s from list K at each step of ``--dts``; a row changes one part of
the path from the 'mujoco' configuration's native walk (the first row): the tangential
damping as a fixed rate instead of a rate per step (``mujoco_contact.friction_damping``),
the scheme (coupled: one RK4 over ``mj_forward`` with every force, the controller's
included, re-evaluated at every stage, against native ``mj_step`` holding the
controller's torques over the step), MuJoCo's solver iterations and tolerances, the
impedance at first touch (solimp's d_max, so that d_min / d_max, the force's share at
zero penetration, is smaller), eq. 12's joints instead of MuJoCo's limits, the
integrator; then combinations, and rows from the default configuration. Prints a
markdown table (outcome; speed, cycle period and stride CV when it walks; real-time
factor = simulated s / wall s of the loop, one process per run, two at a time on a
shared machine, so read it as a ratio between rows) and writes every run as JSON.
``--list`` prints the rows' keys. Measured, not asserted: the tables of
docs/contact.md ("What makes the walk depend on the step") are this script's output.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from taga_mj.analysis.gait import run_metrics
from taga_mj.config.load import load_config
from taga_mj.config.params import apply_overrides
from taga_mj.files import save_json
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import make_engine
from taga_mj.sim.simulate import simulate

DTS = (0.00025, 0.000125, 0.0000625)

#: The fixed tangential damping rate equal to the per-step one at 0.25 ms (0.5 / dt).
FRICTION_DAMPING = 2000.0
_FD = {"mujoco_contact.friction_damping": FRICTION_DAMPING}
_LOC = {"sim.switching": "located"}
_TIGHT = {"iterations": 1000, "tolerance": 1e-14, "ls_iterations": 200, "ls_tolerance": 1e-6}
_NATIVE = {"mode": "native", "integrator": "rk4"}
_COUPLED = {"mode": "coupled"}
#: The 'mujoco' configuration's three departures (the default's too), for rows built on
#: another configuration; and the values derived from eq. 11 without them.
MJ = {"mujoco_contact.friction": 10.0, "mujoco_contact.damping_scale": 0.5,
      "mujoco_contact.ramp_width": 0.002}
DERIVED = {"mujoco_contact.friction": 1.0, "mujoco_contact.damping_scale": 1.0,
           "mujoco_contact.ramp_width": 0.01}

#: key -> (label, configuration, overrides, engine keywords, MjModel.opt changes,
#: factor on the contacts' solimp d_max).
ROWS: dict[str, tuple[str, str, dict, dict, dict, float]] = {
    "base": ("'mujoco', native RK4 (as shipped)", "mujoco", {}, _NATIVE, {}, 1.0),
    "a": ("(a) tangential damping a fixed 2000 1/s", "mujoco", _FD, _NATIVE, {}, 1.0),
    "b": ("(b) coupled RK4 over mj_forward", "mujoco", {}, _COUPLED, {}, 1.0),
    "ab": ("(a) + (b)", "mujoco", {**_FD}, _COUPLED, {}, 1.0),
    "c": ("(c) solver: 1000 iterations, tolerance 1e-14, 200 line-search iterations",
          "mujoco", {}, _NATIVE, _TIGHT, 1.0),
    "c_noslip": ("(c) noslip solver, 20 iterations", "mujoco", {}, _NATIVE,
                 {"noslip_iterations": 20}, 1.0),
    "d": ("(d) solimp d_max x 10 (d at zero penetration 0.5 % of full, was 5 %)", "mujoco",
          {}, _NATIVE, {}, 10.0),
    "e": ("(e) eq. 12's joints (joints='paper')", "mujoco", {},
          {**_NATIVE, "joints": "paper"}, {}, 1.0),
    "f": ("(f) native implicitfast", "mujoco", {}, {"mode": "native", "integrator": "implicitfast"},
          {}, 1.0),
    "af": ("(a) + (f)", "mujoco", _FD, {"mode": "native", "integrator": "implicitfast"}, {}, 1.0),
    "ac": ("(a) + (c)", "mujoco", _FD, _NATIVE, _TIGHT, 1.0),
    "abc": ("(a) + (b) + (c)", "mujoco", {**_FD}, _COUPLED, _TIGHT, 1.0),
    "abe": ("(a) + (b) + (e)", "mujoco", {**_FD}, {**_COUPLED, "joints": "paper"}, {},
            1.0),
    "abL": ("(a) + (b), switches located (touchdowns at step ends)", "mujoco",
            {**_FD, **_LOC}, _COUPLED, {}, 1.0),
    "def": ("default, contact as derived from k_g, b_g, (a) + (b)", "default", {**DERIVED, **_FD},
            _COUPLED, {}, 1.0),
    "def_mj": ("default, the 'mujoco' contact values, (a) + (b)", "default",
               {**MJ, **_FD}, _COUPLED, {}, 1.0),
    "def_mjL": ("default, the 'mujoco' contact values, (a) + (b), located", "default",
                {**MJ, **_FD, **_LOC}, _COUPLED, {}, 1.0),
    "def_mj_e": ("default, the 'mujoco' contact values, eq. 12's joints, (a) + (b)", "default",
                 {**MJ, **_FD}, {**_COUPLED, "joints": "paper"}, {}, 1.0),
    "def_mj_eL": ("default, the 'mujoco' contact values, eq. 12's joints, (a) + (b), located",
                  "default", {**MJ, **_FD, **_LOC}, {**_COUPLED, "joints": "paper"}, {},
                  1.0),
}


def _config(name: str, over: dict):
    cfg = load_config(name)
    over = {"sim.switching": "held", **over}
    return apply_overrides(cfg, over, source="contact_steps")


def _run(job) -> dict:
    """One row at one step (in a worker process)."""
    key, dt, duration = job
    label, config, over, kw, opt, dmax = ROWS[key]
    cfg = _config(config, {**over, "sim.dt": dt})
    eng = make_engine(cfg, contact="mujoco", **kw)
    m = eng.model
    for k, v in opt.items():
        setattr(m.opt, k, v)
    if dmax != 1.0:                 # d_max up, the friction rows' damping B = damping / d_max kept
        m.pair_solimp[:, 1] *= dmax
        m.pair_solreffriction[:, 1] *= dmax
    ctl = NeuralController(cfg)
    simulate(eng, ctl, min(duration, 20 * dt))        # compiled code loaded before timing
    t0 = time.perf_counter()
    res = simulate(eng, NeuralController(cfg), duration)
    wall = time.perf_counter() - t0
    mt = run_metrics(res)
    out = {"key": key, "dt": dt, "status": mt["status"], "message": res.message,
           "t_fall": res.t_fall, "t_end": float(res.t[-1]), "wall_s": wall,
           "real_time_factor": float(res.t[-1]) / wall, "engine": eng.name,
           "warnings": eng.warnings()}
    for k in ("speed_mps", "cycle_period_s", "cycle_period_cv", "n_strides", "heel_first",
              "state_sequence_ok"):
        out[k] = mt.get(k)
    return out


def cell(o: dict) -> str:
    """A run as a table cell."""
    if o["status"] == "walking":
        return (f"walks {o['speed_mps']:.3f} m/s, {o['cycle_period_s']:.4f} s, "
                f"CV {o['cycle_period_cv']:.3%}, {o['real_time_factor']:.1f}x")
    return f"{o['status']} at {o['t_end']:.2f} s"


def spread(runs: list[dict], key: str) -> str:
    """max/min - 1 of ``key`` over the runs that walk (all of them), or '-'."""
    v = [r[key] for r in runs if r["status"] == "walking" and r.get(key)]
    if len(v) < len(runs) or not v:
        return "-"
    return f"{max(v) / min(v) - 1:.2%}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.splitlines()[2:]))
    ap.add_argument("--rows", default=",".join(ROWS), help="comma-separated row keys (--list)")
    ap.add_argument("--dts", default=",".join(f"{d:g}" for d in DTS), help="steps [s]")
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="runs in parallel (processes)")
    ap.add_argument("--out", default="renders/contact_steps.json")
    ap.add_argument("--list", action="store_true", help="print the rows' keys and labels")
    args = ap.parse_args()
    if args.list:
        for k, row in ROWS.items():
            print(f"{k:10s} {row[0]}")
        return
    keys = [k for k in args.rows.split(",") if k]
    bad = [k for k in keys if k not in ROWS]
    if bad:
        raise SystemExit(f"unknown rows {', '.join(bad)}; --list shows them")
    dts = [float(d) for d in args.dts.split(",")]
    t0 = time.perf_counter()
    jobs = [(k, dt, args.duration) for k in keys for dt in dts]
    with ProcessPoolExecutor(max(1, args.jobs)) as pool:
        runs = []
        for r in pool.map(_run, jobs):
            runs.append(r)
            print(f"  {r['key']} dt {r['dt'] * 1e3:g} ms: {cell(r)}", file=sys.stderr, flush=True)
    head = " | ".join(f"dt {d * 1e3:g} ms" for d in dts)
    print(f"| row | {head} | speed spread | cycle spread |\n|---|" + "---|" * (len(dts) + 2))
    rows = []
    for k in keys:
        rr = [r for r in runs if r["key"] == k]
        rows.append({"key": k, "label": ROWS[k][0], "config": ROWS[k][1],
                     "overrides": ROWS[k][2], "engine": ROWS[k][3], "opt": ROWS[k][4],
                     "solimp_dmax_factor": ROWS[k][5], "runs": rr})
        print(f"| {ROWS[k][0]} | " + " | ".join(cell(r) for r in rr)
              + f" | {spread(rr, 'speed_mps')} | {spread(rr, 'cycle_period_s')} |", flush=True)
    save_json(args.out, {"duration_s": args.duration, "dts": dts, "start": "list K",
                         "rows": rows, "wall_s": time.perf_counter() - t0})
    print(f"wrote {args.out} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
