"""What the error-controlled step costs and how near it walks to the fine fixed step, by
tolerance.

  python scripts/adaptive_cost.py [--engine coupled|reference] [--tolerances 1e-3:1e-5,...]

For the fixed step at 0.25 ms and the adaptive step at each (rtol, atol): the default
walked 10 s from list K (steps accepted and rejected, the mean step, switches located,
wall time as a real-time factor; this process, pinned to one core, at this moment), and
the largest difference of q over the first 3 s from the fixed step at 0.0625 ms.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from taga_mj.bench import pin_to_one_core
from taga_mj.config.load import load_config
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.simulate import Runner, simulate


def _engine(engine: str, sets):
    sch = Scheme(engine="reference") if engine == "reference" else Scheme(mode="coupled")
    cfg = sch.configure(load_config("default", list(sets)))
    return sch.make_engine(cfg), NeuralController(cfg)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--engine", default="coupled", choices=("coupled", "reference"))
    ap.add_argument("--tolerances", default="1e-3:1e-5,1e-4:1e-6,1e-5:1e-7,1e-6:1e-8")
    ap.add_argument("--duration", type=float, default=10.0)
    a = ap.parse_args(argv)
    pin_to_one_core()
    eng, ctl = _engine(a.engine, ["sim.dt=0.0000625"])
    fine = simulate(eng, ctl, 3.0)
    print("| step | accepted | rejected | mean step [ms] | switches located | x real time "
          "| max abs q - fine over 3 s |\n|---|---|---|---|---|---|---|")
    for tol in ["fixed"] + a.tolerances.split(","):
        sets = [] if tol == "fixed" else ["sim.step=adaptive", f"sim.rtol={tol.split(':')[0]}",
                                          f"sim.atol={tol.split(':')[1]}"]
        eng, ctl = _engine(a.engine, sets)
        simulate(eng, ctl, 0.01)                          # compiled (or loaded) here
        r = Runner(eng, ctl)
        st = eng.initial(ctl)
        n = int(round(a.duration / eng.dt))
        res = simulate(eng, ctl, a.duration)              # timed: the whole run, records
        r.advance(st, n, every=int(round(eng.cfg.sim.record_dt / eng.dt)))
        acc, rej, _ = r.scratch.ad_stats if tol != "fixed" else (n, 0, 0)
        err = np.abs(simulate(eng, ctl, 3.0).q - fine.q).max()
        name = "fixed 0.25 ms" if tol == "fixed" else f"adaptive {tol}"
        print(f"| {name} | {acc} | {rej} | {1e3 * a.duration / acc:.3f} | "
              f"{r.scratch.stats[0]} | {a.duration / res.wall_s:.1f} | {err:.1e} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
