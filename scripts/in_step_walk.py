#!/usr/bin/env python
"""The default walking on ``mj_step`` with eq. 11 and eq. 12 inside it
(models/scene_paper.xml, :mod:`taga_mj.model.body.in_step`), and what the callbacks cost.

    .venv/bin/python scripts/in_step_walk.py --out docs/data/contact    # about 4 min

Two parts, one record (``in-step.json``):

* cost: ``mj_step`` (RK4, 0.25 ms) of the paper scene from list K with no joint torques,
  with the callbacks installed against the same model without them (bare ``mj_step``),
  interleaved, pinned to one core, median of the within-repeat ratios;
* the walk: the default configuration from list K for ``--duration`` s at each ``--dt``.
  ``mj_step`` integrates the body with eq. 11 and eq. 12 re-evaluated at each RK4 stage
  and the latches held over the step; the neural controller (eq. 5-30), which MuJoCo's
  step does not hold, is evaluated here at the start of each step from the body's
  frame, its state advanced by RK4 with the body held, and its torques T_a held over
  the step on the motors (as taga-mj's native scheme does). Reported: the pelvis's mean
  speed and the right heel's strike period over the last ``--duration - 20`` s (strikes
  on the step grid, the latch's first engaged step), the period's CV, the real-time
  factor of this Python loop.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from taga_mj.bench import pin_to_one_core
from taga_mj.config.load import load_config
from taga_mj.files import write_text
from taga_mj.model.body import in_step, mjcf
from taga_mj.model.body import segments as B
from taga_mj.model.body.ground import ContactLatch
from taga_mj.model.neural.controller import NeuralController
from taga_mj.model.torques import ZeroTorques
from taga_mj.sim.engines import common
from taga_mj.sim.engines.factory import Scheme

SETTLE_S = 20.0
PELVIS_X, PELVIS_Y = B.PELVIS, B.N_SEG + B.PELVIS
HEEL_R = B.CONTACTS.index("heel_r")


def paper_model(cfg) -> mujoco.MjModel:
    return mjcf.compile_model(mjcf.build_specs(cfg).paper)


def cost(cfg, n_steps: int, repeats: int, say=print) -> dict:
    """us per step of mj_step with the callbacks and without, interleaved."""
    m = paper_model(cfg)
    eng = Scheme(mode="native", switching="held").make_engine(cfg.with_sim(switching="held"))
    st = eng.initial(ZeroTorques())

    def us(installed: bool) -> float:
        (in_step.install if installed else in_step.uninstall)()
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:] = eng.coords.from_inertial(st.q, st.qd)
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=n_steps)
        return 1e6 * (time.perf_counter() - t0) / n_steps

    rows = []
    for rep in range(repeats):
        bare, with_cb = us(False), us(True)
        rows.append((bare, with_cb))
        say(f"  repeat {rep + 1}/{repeats}: bare {bare:.2f} us, with eq. 11 and eq. 12 "
            f"{with_cb:.2f} us ({with_cb / bare:.2f}x)")
    in_step.install()
    return {"steps": n_steps, "repeats": repeats,
            "bare_us_per_step": statistics.median(b for b, _ in rows),
            "in_step_us_per_step": statistics.median(w for _, w in rows),
            "over_bare": statistics.median(w / b for b, w in rows),
            "repeats_us_per_step": rows}


def walk(cfg, duration: float, say=print) -> dict:
    """The default on mj_step with the paper's forces inside (see the module docstring)."""
    m = paper_model(cfg)
    in_step.install(m)
    eng = Scheme(mode="native", switching="held").make_engine(cfg.with_sim(switching="held"))
    ctl = NeuralController(cfg)
    st = eng.initial(ctl)
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = eng.coords.from_inertial(st.q, st.qd)
    c, dt = st.c.copy(), m.opt.timestep
    n = int(round(duration / dt))
    every = max(1, int(round(0.01 / dt)))
    track, strikes, was_down, fell = [], [], True, None
    t0 = time.perf_counter()
    for i in range(n):
        mujoco.mj_forward(m, d)                  # the latches at this state
        engaged, x_rest = in_step.latches(m, d)
        q, qd = eng.coords.to_inertial(d.qpos, d.qvel)
        frame = common.frame(eng, q, qd, ContactLatch(engaged.copy(), x_rest))
        T_a, k1 = ctl(d.time, frame, c)
        _, k2 = ctl(d.time + dt / 2, frame, c + dt / 2 * k1)
        _, k3 = ctl(d.time + dt / 2, frame, c + dt / 2 * k2)
        _, k4 = ctl(d.time + dt, frame, c + dt * k3)
        if engaged[HEEL_R] and not was_down:
            strikes.append(d.time)
        was_down = bool(engaged[HEEL_R])
        if i % every == 0:
            track.append((d.time, q[PELVIS_X]))
        if q[PELVIS_Y] < 0.6:
            fell = d.time
            break
        d.ctrl[:B.N_JOINT] = T_a
        mujoco.mj_step(m, d)
        c = c + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if (i + 1) % int(round(10.0 / dt)) == 0:
            say(f"    {d.time:.0f} s of {duration:g} s")
    wall = time.perf_counter() - t0
    track = np.array(track)
    late = track[track[:, 0] >= SETTLE_S]
    periods = np.diff([t for t in strikes if t >= SETTLE_S])
    out = {"dt": dt, "duration_s": duration, "fell_at_s": fell, "wall_s": wall,
           "realtime_factor": d.time / wall}
    if fell is None and len(late) > 1 and len(periods) > 1:
        out.update(speed=float((late[-1, 1] - late[0, 1]) / (late[-1, 0] - late[0, 0])),
                   cycle_s=float(periods.mean()),
                   cycle_cv_percent=float(100 * periods.std() / periods.mean()),
                   strides=int(len(periods)))
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--dt", type=float, nargs="+", default=[0.00025, 0.000125])
    ap.add_argument("--steps", type=int, default=40000, help="steps per cost repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("renders"))
    args = ap.parse_args(argv)
    cpu = pin_to_one_core()
    base = load_config("default")
    print("cost of the callbacks, mj_step RK4 at 0.25 ms:")
    record = {"config": "default", "cpu_pinned": cpu,
              "cost": cost(base, args.steps, args.repeats), "walks": []}
    c = record["cost"]
    print(f"  bare {c['bare_us_per_step']:.2f} us, with {c['in_step_us_per_step']:.2f} us "
          f"per step: {c['over_bare']:.2f}x")
    for dt in args.dt:
        print(f"the default on mj_step with eq. 11 and eq. 12 inside, dt {dt * 1e3:g} ms:")
        r = walk(base.with_sim(dt=dt), args.duration)
        record["walks"].append(r)
        if "speed" in r:
            print(f"  {r['speed']:.4f} m/s, cycle {r['cycle_s']:.5f} s, CV "
                  f"{r['cycle_cv_percent']:.4f} % over {r['strides']} strides; "
                  f"{r['realtime_factor']:.1f}x real time")
        else:
            print(f"  fell at {r['fell_at_s']} s")
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "in-step.json"
    write_text(path, json.dumps(record, indent=1) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
