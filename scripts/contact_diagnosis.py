#!/usr/bin/env python3
"""Which feature of MuJoCo's contact loses the gait: eq. 11 changed one feature at a time.

    python scripts/contact_diagnosis.py [--config q6-tuned] [--duration 20] [--jobs N]
                                        [--out renders/contact_diagnosis.json]

Each row runs the configuration for ``--duration`` s on MuJoCo native implicitfast
(eq. 11 and eq. 12 applied as forces, unless the row says MuJoCo's own contact), from
two starts: list K, and the limit cycle (the end state of a 60 s walk on the paper's
contact). A row changes one feature of eq. 11 toward what MuJoCo's soft contact does
(GroundParams.damping, .spring_ramp, .tangential, b_g), or several together; or
switches to the MJCF's own contact, its own joint limits and damping, or both; or
changes MuJoCo's contact and limit parameters (group mujoco_contact) one at a time and
in combination, up to the 'mujoco' configuration and around it. Prints a markdown
table (walks, or when and how it falls; speed and cycle period when it walks) and
writes it as JSON. Measured, not asserted; the table in models/README.md is this
script's output.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import make_engine
from taga_mj.files import save_json
from taga_mj.analysis.gait import run_metrics
from taga_mj.config.load import load_config
from taga_mj.config.params import apply_overrides
from taga_mj.sim.simulate import simulate

#: The three departures of the 'mujoco' configuration (taga_mj/config/configs/mujoco.toml).
MJ = {"mujoco_contact.friction": 10.0, "mujoco_contact.damping_scale": 0.5,
      "mujoco_contact.ramp_width": 0.002}
_F, _D, _W = ({k: v} for k, v in MJ.items())


def _mj(**changes) -> dict:
    """The 'mujoco' configuration's departures with ``changes`` (short names) on top."""
    return {**MJ, **{f"mujoco_contact.{k}": v for k, v in changes.items()}}


#: (label, overrides of the configuration, contact, joints) of each row.
ROWS: tuple[tuple[str, dict, str, str], ...] = (
    ("eq. 11 as printed (paper contact)", {}, "paper", "paper"),
    ("two-sided damper, b_g = 1000", {"ground.damping": "two-sided"}, "paper", "paper"),
    ("two-sided damper, b_g = 500", {"ground.damping": "two-sided", "ground.b_g": 500.0},
     "paper", "paper"),
    ("two-sided damper, b_g = 250", {"ground.damping": "two-sided", "ground.b_g": 250.0},
     "paper", "paper"),
    ("two-sided damper, b_g = 100", {"ground.damping": "two-sided", "ground.b_g": 100.0},
     "paper", "paper"),
    ("spring ramp 1(p)^2", {"ground.spring_ramp": "square"}, "paper", "paper"),
    ("viscous tangential (b_t = 2000), no latched spring", {"ground.tangential": "viscous"},
     "paper", "paper"),
    ("two-sided (b_g = 250) + ramp^2 + viscous tangential",
     {"ground.damping": "two-sided", "ground.b_g": 250.0, "ground.spring_ramp": "square",
      "ground.tangential": "viscous"}, "paper", "paper"),
    ("eq. 11 ground + MuJoCo's joint limits and damping (not eq. 12)", {}, "paper", "mujoco"),
    ("MuJoCo's contact as derived (friction 1, b = b_g, 1 cm ramp) + eq. 12 joints", {},
     "mujoco", "paper"),
    ("MuJoCo's contact as in 'mujoco' (friction 10, b = b_g / 2, 2 mm ramp) + eq. 12 joints",
     MJ, "mujoco", "paper"),
    ("MuJoCo's contact and limits as derived (`--contact mujoco --config q6-tuned`)", {},
     "mujoco", "mujoco"),
    ("... friction 10", _F, "mujoco", "mujoco"),
    ("... b = b_g / 2", _D, "mujoco", "mujoco"),
    ("... 2 mm ramp", _W, "mujoco", "mujoco"),
    ("... friction 10, b = b_g / 2", {**_F, **_D}, "mujoco", "mujoco"),
    ("... friction 10, 2 mm ramp", {**_F, **_W}, "mujoco", "mujoco"),
    ("... b = b_g / 2, 2 mm ramp", {**_D, **_W}, "mujoco", "mujoco"),
    ("all three: the 'mujoco' configuration (`--contact mujoco --config mujoco`)", MJ,
     "mujoco", "mujoco"),
    ("'mujoco', friction 5", _mj(friction=5.0), "mujoco", "mujoco"),
    ("'mujoco', friction 20", _mj(friction=20.0), "mujoco", "mujoco"),
    ("'mujoco', friction 50", _mj(friction=50.0), "mujoco", "mujoco"),
    ("'mujoco', b = 0.25 b_g", _mj(damping_scale=0.25), "mujoco", "mujoco"),
    ("'mujoco', b = 0.45 b_g", _mj(damping_scale=0.45), "mujoco", "mujoco"),
    ("'mujoco', b = 0.55 b_g", _mj(damping_scale=0.55), "mujoco", "mujoco"),
    ("'mujoco', b = 0.75 b_g", _mj(damping_scale=0.75), "mujoco", "mujoco"),
    ("'mujoco', 1 mm ramp", _mj(ramp_width=0.001), "mujoco", "mujoco"),
    ("'mujoco', 5 mm ramp", _mj(ramp_width=0.005), "mujoco", "mujoco"),
    ("'mujoco', limit damping width 0.02 rad", _mj(limit_width=0.02), "mujoco", "mujoco"),
    ("'mujoco', limit damping width 0.1 rad", _mj(limit_width=0.1), "mujoco", "mujoco"),
    ("'mujoco', tangential damping rate 0.2 per step", _mj(friction_rate=0.2), "mujoco",
     "mujoco"),
    ("'mujoco', contact spheres of 1 mm (5 mm as derived)", _mj(radius=0.001), "mujoco",
     "mujoco"),
    ("'mujoco', contact spheres of 10 mm", _mj(radius=0.01), "mujoco", "mujoco"),
    ("'mujoco' contact with eq. 12 joints, spheres of 1 mm", _mj(radius=0.001), "mujoco",
     "paper"),
)


def _row(job):
    """One row from both starts (run in a worker process)."""
    label, over, contact, joints, config, duration, cycle = job
    cfg0 = load_config(config)
    cfg = apply_overrides(cfg0, over, source=label) if over else cfg0
    eng = make_engine(cfg, integrator="implicitfast", contact=contact, joints=joints)
    row = {"label": label, "overrides": over, "contact": contact, "joints": joints}
    for start, state in (("list_K", None), ("limit_cycle", cycle)):
        res = simulate(eng, NeuralController(cfg), duration, state=state)
        row[start] = _outcome(res)
    return row


def _outcome(res) -> dict:
    m = run_metrics(res)
    out = {"status": m["status"], "message": res.message, "t_fall": res.t_fall}
    for k in ("speed_mps", "cycle_period_s", "cycle_period_cv", "heel_first",
              "state_sequence_ok"):
        out[k] = m.get(k)
    return out


def _cell(o: dict) -> str:
    if o["status"] == "walking":
        return (f"walks: {o['speed_mps']:.3f} m/s, period {o['cycle_period_s']:.4f} s, "
                f"CV {o['cycle_period_cv']:.2%}")
    return f"{o['status']} at {o['t_fall']:.2f} s ({o['message'].split(' at t')[0]})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="q6-tuned")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="rows run in parallel (processes)")
    ap.add_argument("--out", default="renders/contact_diagnosis.json")
    args = ap.parse_args()
    cfg0 = load_config(args.config)
    t0 = time.perf_counter()
    base = simulate(make_engine(cfg0, integrator="implicitfast"), NeuralController(cfg0), 60.0)
    if not base.success:
        raise SystemExit(f"the 60 s walk on the paper contact did not walk: {base.message}")
    cycle = base.final.copy()
    cycle.t, cycle.n_steps = 0.0, 0
    jobs = [(label, over, contact, joints, args.config, args.duration, cycle)
            for label, over, contact, joints in ROWS]
    print("| configuration | from list K | from the limit cycle |\n|---|---|---|")
    with ProcessPoolExecutor(max(1, args.jobs)) as pool:
        rows = []
        for row in pool.map(_row, jobs):            # in order, each printed when done
            rows.append(row)
            print(f"| {row['label']} | {_cell(row['list_K'])} | {_cell(row['limit_cycle'])} |",
                  flush=True)
    save_json(args.out, {"config": args.config, "duration_s": args.duration,
                         "integrator": "implicitfast", "rows": rows,
                         "wall_s": time.perf_counter() - t0})
    print(f"wrote {args.out} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
