"""The error-controlled step validated as a numerical scheme: its outcomes against the
fixed step at 0.0625 ms.

  python scripts/adaptive_validation.py [--out docs/data/numerics/adaptive-validation.json] [--jobs 2]
      [--tolerances 1e-3:1e-5,1e-4:1e-6] [--engines coupled,reference] [--quick]

For each engine and each (rtol, atol), and for the fixed step at 0.0625 ms:

* **outcomes**: two families of 10 s walks from list K: sensory.q6 over 2.4-3.2 on the
  ``paper`` configuration (81 values, the convergence study's sweep) and
  oscillator.u0 over 4-8 on the ``default`` configuration (81 values); a point agrees
  when both steps walk, or both fall with fall times within 10 ms;
* **gaits**: every shipped configuration walked 60 s: speed, cycle period and stride
  length, each relative to the fixed step's;
* the wall time of each family on each step (this machine at that moment).

Where a point disagrees, the fixed step at 0.03125 ms is run too: the table says how
many of the disagreements agree with it instead (the fixed 0.0625 ms step not converged
there).

Writes the JSON record and a Markdown table beside it (``.md``). ``--quick``: 9 values a
family and 20 s gaits, to try the script.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

FIXED_FINE = 0.0000625
FIXED_FINER = 0.00003125
FALL_TIME_TOL = 0.010
FAMILIES = {
    "q6": ("paper", "sensory.q6", 2.4, 3.2),
    "u0": ("default", "oscillator.u0", 4.0, 8.0),
}
CONFIGS = ("default", "paper", "mujoco", "q6-tuned", "tuned-paper", "tuned-human",
           "human-extended")


def _run(task):
    """One walk: (config, sets, engine, duration) -> its outcome and gait."""
    config, sets, engine, duration = task
    from taga_mj.analysis.gait import run_metrics
    from taga_mj.config.load import load_config
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim.engines.factory import Scheme
    from taga_mj.sim.simulate import simulate
    sch = Scheme(engine="reference") if engine == "reference" else Scheme(mode="coupled")
    cfg = sch.configure(load_config(config, list(sets)))
    res = simulate(sch.make_engine(cfg), NeuralController(cfg), duration)
    out = {"status": res.status, "t_fall": res.t_fall, "wall_s": res.wall_s,
           "sim_s": float(res.final.t)}
    if res.success:
        m = run_metrics(res)
        out.update(speed=m["speed_mps"], period=m["cycle_period_s"],
                   stride=m["stride_length_m"])
    return out


def _step_sets(step: str) -> list[str]:
    if step == "fixed":
        return [f"sim.dt={FIXED_FINE}", f"sim.record_dt={0.005}"]
    rtol, atol = step.split(":")
    return ["sim.step=adaptive", f"sim.rtol={rtol}", f"sim.atol={atol}"]


def _agree(a: dict, b: dict) -> bool:
    if a["status"] == "completed" and b["status"] == "completed":
        return True
    if a["t_fall"] is None or b["t_fall"] is None:
        return False
    return abs(a["t_fall"] - b["t_fall"]) <= FALL_TIME_TOL


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/data/numerics/adaptive-validation.json")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--tolerances", default="1e-3:1e-5,1e-4:1e-6")
    ap.add_argument("--engines", default="coupled,reference")
    ap.add_argument("--families", default="q6,u0")
    ap.add_argument("--configs", default=",".join(CONFIGS))
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    n, gait_s = (9, 20.0) if a.quick else (81, 60.0)
    steps = ["fixed"] + [t for t in a.tolerances.split(",") if t]
    engines = [e for e in a.engines.split(",") if e]
    fams = [f for f in a.families.split(",") if f]
    configs = [c for c in a.configs.split(",") if c]
    tasks, keys = [], []
    for eng in engines:
        for step in steps:
            for fam in fams:
                config, param, lo, hi = FAMILIES[fam]
                for v in np.linspace(lo, hi, n):
                    v = round(float(v), 9)
                    tasks.append((config, _step_sets(step) + [f"{param}={v}"], eng, 10.0))
                    keys.append((eng, step, fam, v))
            for config in configs:
                # every configuration on eq. 11's contact with its switches located (the
                # mujoco configuration holds them, for MuJoCo's own contact)
                tasks.append((config, _step_sets(step) + ["sim.switching=located"], eng,
                              gait_s))
                keys.append((eng, step, "gait", config))
    print(f"adaptive validation: {len(tasks)} walks on {a.jobs} processes", file=sys.stderr)
    t0 = time.time()
    results = {}
    with ProcessPoolExecutor(a.jobs) as pool:
        for i, (k, r) in enumerate(zip(keys, pool.map(_run, tasks, chunksize=1))):
            results[k] = r
            if (i + 1) % 20 == 0:
                print(f"  {i + 1}/{len(tasks)} done, {time.time() - t0:.0f} s", file=sys.stderr)
    # where a step disagrees with the fixed 0.0625 ms, the fixed step at half of it says
    # which of the two has converged
    todo = sorted({(k[0], k[2], k[3]) for k in keys if k[2] in fams and k[1] != "fixed"
                   and not _agree(results[k], results[(k[0], "fixed", k[2], k[3])])})
    finer = {}
    if todo:
        print(f"  {len(todo)} disagreements: the fixed step at {FIXED_FINER * 1e3:g} ms",
              file=sys.stderr)
        with ProcessPoolExecutor(a.jobs) as pool:
            sets = [f"sim.dt={FIXED_FINER}", "sim.record_dt=0.005"]
            jobs = [(FAMILIES[f][0], sets + [f"{FAMILIES[f][1]}={v}"], e, 10.0)
                    for e, f, v in todo]
            for k, r in zip(todo, pool.map(_run, jobs, chunksize=1)):
                finer[k] = r
    rows = []
    for eng in engines:
        for step in steps[1:]:
            row = {"engine": eng, "step": step}
            for fam in fams:
                vals = [k[3] for k in keys if k[:3] == (eng, "fixed", fam)]
                agree = [_agree(results[(eng, step, fam, v)], results[(eng, "fixed", fam, v)])
                         for v in vals]
                row[f"{fam}_agree"] = f"{sum(agree)}/{len(agree)}"
                row[f"{fam}_walkers"] = sum(results[(eng, step, fam, v)]["status"] == "completed"
                                            for v in vals)
                row[f"{fam}_walkers_fixed"] = sum(
                    results[(eng, "fixed", fam, v)]["status"] == "completed" for v in vals)
                bad = [v for v, ok in zip(vals, agree) if not ok]
                row[f"{fam}_disagree"] = bad
                # of those, where the step agrees with the finer fixed step instead
                row[f"{fam}_agree_with_finer"] = [
                    v for v in bad if _agree(results[(eng, step, fam, v)], finer[(eng, fam, v)])]
                for s in ("fixed", step):
                    w = sum(results[(eng, s, fam, v)]["wall_s"] for v in vals)
                    sim = sum(results[(eng, s, fam, v)]["sim_s"] for v in vals)
                    row[f"{fam}_x_real_time_{'fixed' if s == 'fixed' else 'adaptive'}"] = sim / w
            worst = 0.0
            gaits = {}
            for config in configs:
                r, f = results[(eng, step, "gait", config)], results[(eng, "fixed", "gait", config)]
                if r["status"] != "completed" or f["status"] != "completed":
                    gaits[config] = {"adaptive": r["status"], "fixed": f["status"]}
                    worst = float("inf") if r["status"] != f["status"] else worst
                    continue
                rel = {q: abs(r[q] - f[q]) / abs(f[q]) for q in ("speed", "period", "stride")}
                gaits[config] = {**{f"{q}_fixed": f[q] for q in rel}, **{f"rel_{q}": rel[q]
                                                                         for q in rel}}
                worst = max(worst, *rel.values())
            row["gaits"] = gaits
            row["gait_worst_rel"] = worst
            rows.append(row)
    out = {"fixed_reference_dt": FIXED_FINE, "fall_time_tol_s": FALL_TIME_TOL,
           "n_per_family": n, "gait_duration_s": gait_s, "families": {
               f: dict(zip(("config", "param", "lo", "hi"), FAMILIES[f])) for f in fams},
           "rows": rows, "wall_s": time.time() - t0,
           "finer": [{"engine": k[0], "family": k[1], "value": k[2], **r}
                     for k, r in finer.items()],
           "runs": [{"engine": k[0], "step": k[1], "family": k[2], "value": k[3], **results[k]}
                    for k in keys]}
    path = Path(a.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    for r in out["runs"] + out["finer"]:           # 10 digits: the file's size
        for k, v in r.items():
            if isinstance(v, float):
                r[k] = float(f"{v:.10g}")
    tmp.write_text(json.dumps(out, separators=(",", ":")))
    tmp.replace(path)
    lines = ["| engine | rtol:atol | " + " | ".join(
        f"{f} agree | {f} walkers (adaptive/fixed) | {f} x real time (adaptive/fixed)"
        for f in fams) + " | gaits: worst relative difference |",
        "|" + "---|" * (3 + 3 * len(fams))]
    for r in rows:
        cells = [r["engine"], r["step"]]
        for f in fams:
            extra = len(r[f"{f}_agree_with_finer"])
            cells += [r[f"{f}_agree"] + (f" (+{extra} with {FIXED_FINER * 1e3:g} ms)"
                                          if extra else ""),
                      f"{r[f'{f}_walkers']}/{r[f'{f}_walkers_fixed']}",
                      f"{r[f'{f}_x_real_time_adaptive']:.1f}/{r[f'{f}_x_real_time_fixed']:.1f}"]
        cells.append(f"{r['gait_worst_rel']:.1e}")
        lines.append("| " + " | ".join(cells) + " |")
    path.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
