"""The default on MuJoCo's own contact beside eq. 11's: 60 s from list K at dt 0.25, 0.125
and 0.0625 ms, and the seeded list-K spreads of the scorecard's claim 5 (20 seeds, sigma
0.01 rad on the angles, 10 sigma rad/s on the rates, 20 s each: the same cycle within 1 %
of list K's period) at 0.25 ms, on both contacts. Writes JSON (``--out``)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from taga_mj.analysis.gait import run_metrics
from taga_mj.config.load import load_config
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.simulate import simulate
from taga_mj.studies import robustness as R
from taga_mj.studies.scorecard import IC_SEEDS, IC_SIGMA

DTS = (0.00025, 0.000125, 0.0000625)
CONTACTS = {"paper": Scheme(), "mujoco": Scheme(contact="mujoco")}


def walk(job):
    contact, dt, duration = job
    cfg = load_config("default", [f"sim.dt={dt}"])
    res = simulate(CONTACTS[contact].make_engine(cfg), NeuralController(cfg), duration)
    m = run_metrics(res)
    return {"contact": contact, "dt": dt, "status": m["status"], "speed_mps": m.get("speed_mps"),
            "cycle_period_s": m.get("cycle_period_s"), "cycle_period_cv": m.get("cycle_period_cv"),
            "t_fall": res.t_fall, "realtime": duration / res.wall_s}


def spread(job):
    contact, seed, period0 = job
    setup = R.Setup(config="default", scheme=CONTACTS[contact])
    return {"contact": contact, **R.ic_run((IC_SIGMA, seed, setup, period0))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="renders/contact-spreads.json")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--duration", type=float, default=60.0)
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        walks = list(ex.map(walk, [(c, dt, a.duration) for c in CONTACTS for dt in DTS]))
        for w in walks:
            print(json.dumps(w), flush=True)
        base = {c: R.walks(R.Setup(config="default", scheme=s).load(),
                           R.Setup(config="default", scheme=s))["cycle_period_s"]
                for c, s in CONTACTS.items()}
        spreads = list(ex.map(spread, [(c, k, base[c]) for c in CONTACTS
                                       for k in range(IC_SEEDS)]))
    frac = {c: sum(r["same_cycle"] for r in spreads if r["contact"] == c) for c in CONTACTS}
    print("same cycle of", IC_SEEDS, frac, f"wall {time.perf_counter() - t0:.0f} s", flush=True)
    out = {"command": "python scripts/contact_spreads.py " + " ".join(sys.argv[1:]),
           "walks": walks, "period0": base, "spreads_same_cycle": frac, "spreads": spreads}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
