#!/usr/bin/env python3
"""Print the reference engine's invariants: energy drift in flight, its order,
and the constraint violation over 20 s of random-torque motion.

    python scripts/reference_invariants.py [--out renders/reference_invariants.json]

The same scenarios as tests/test_reference.py, with the figures printed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from taga_mj.model.body import segments as B
from taga_mj.analysis.checks import flight_energy_error, standing_state
from taga_mj.model.torques import PostureHold, RandomTorques
from taga_mj.config.params import paper_config
from taga_mj.model.body.passive import joint_angles
from taga_mj.sim.engines.reference import ReferenceEngine
from taga_mj.sim.simulate import simulate
from taga_mj.files import save_json


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="renders/reference_invariants.json")
    args = ap.parse_args()
    cfg = paper_config()
    out = {"energy_error_J": {}}
    for dt in (0.004, 0.002, 0.001, 0.0005, 0.00025, 0.000125):
        e = flight_energy_error(cfg, dt)
        out["energy_error_J"][f"{dt * 1e3:g} ms"] = e
        print(f"flight energy error over 2 s at {dt * 1e3:6.3f} ms: {e:.3e} J")
    eng = ReferenceEngine(cfg)
    geom = eng.geom
    q, qd = standing_state(cfg, geom, sink=0.008)
    ctrl = PostureHold(joint_angles(q[B.TH]),
                       extra=RandomTorques(np.random.default_rng(20), amplitude=60.0))
    st = eng.initial(ctrl, q, qd)
    t0 = time.perf_counter()
    res = simulate(eng, ctrl, 20.0, state=st, record_dt=eng.dt, stop_on_fall=False)
    worst = max(float(np.abs(B.constraint_violation(qi, geom)).max()) for qi in res.q)
    wall = time.perf_counter() - t0
    out["constraint_violation_20s_m"] = worst
    out["wall_s_per_sim_s"] = wall / 20.0
    print(f"max constraint violation over 20 s (every step): {worst:.3e} m")
    print(f"wall time: {wall / 20:.3f} s per simulated second (incl. recording every step "
          "and the violation check)")
    save_json(args.out, out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
