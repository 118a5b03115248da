#!/usr/bin/env python3
"""Find the smallest change of the paper's (d) and (e) that makes the model walk.

The paper (section 4.6) held the initial conditions and the values of (a), (b),
(c) and (f) fixed and fine-tuned only the rhythmic force coefficients (d),
p_1..p_18, and the sensory input strengths (e), q_1..q_8, by trial and error.
This script does the same, reproducibly:

  stage "global": all of (d) scaled by one factor and all of (e) by another,
                  on a grid;
  stage "single": one value at a time, each of the 26 scaled by a grid of factors.

A CMA-ES search of the same values is ``taga-mj tune paper --groups d,e``
(:mod:`taga_mj.studies.tune`, the one search driver: parallel candidates,
checkpoints, a walking constraint, the distance to the published values).

Every evaluation runs list K's initial conditions for ``--horizon`` seconds on
the chosen engine and scores it (see :func:`score`); results are appended to
``OUT/evaluations.jsonl`` (one JSON object per line: the changed values, the
metrics, the score), so a search can be resumed and audited. A change's size
is the relative change of each altered value; changes of (d) beyond +-10% (the
paper's robustness range for (d)) are flagged.

    python scripts/search_gait.py --stage global --horizon 20 --out renders/search
    python scripts/search_gait.py --stage single --horizon 20 --out renders/search
    python scripts/search_gait.py --check "rhythmic.p5=13.5" --horizon 60

Kept as the provenance of the q6-tuned configuration (stage "single" found its one
change).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from taga_mj.analysis.gait import run_metrics
from taga_mj.config.load import load_config
from taga_mj.config.params import paper_config

PAPER = paper_config()
D_NAMES = [f"p{i}" for i in range(1, 19)]
E_NAMES = [f"q{i}" for i in range(1, 9)]
KEYS = [f"rhythmic.{n}" for n in D_NAMES] + [f"sensory.{n}" for n in E_NAMES]
SPEED_RANGE = (0.8, 1.8)


def paper_value(key: str) -> float:
    group, name = key.split(".")
    return float(getattr(getattr(PAPER, group), name))


def sets_from_factors(factors: dict[str, float], base_sets=()) -> list[str]:
    return list(base_sets) + [f"{k}={paper_value(k) * f!r}" for k, f in factors.items()
                              if f != 1.0]


def change_size(factors: dict[str, float]) -> dict:
    """Relative change of each altered value, and the flags the walking issue asks for."""
    rel = {k: f - 1.0 for k, f in factors.items() if abs(f - 1.0) > 1e-12}
    return {"n_changed": len(rel), "relative": rel,
            "l1": float(sum(abs(v) for v in rel.values())),
            "d_beyond_10pct": sorted(k for k, v in rel.items()
                                     if k.startswith("rhythmic.") and abs(v) > 0.10 + 1e-12)}


def score(m: dict, horizon: float) -> float:
    """Higher is better. Below 1: the fraction of the horizon survived. From 1:
    survived; +1 each for heel-first strikes, the state sequence of Fig. 3, a
    speed in 0.8-1.8 m/s, and a cycle-period CV below 0.5 %."""
    if m["status"] in ("fell", "diverged"):
        return float(m["t_end"]) / horizon
    s = 1.0
    s += 1.0 if m.get("heel_first") else 0.0
    s += 1.0 if m.get("state_sequence_ok") else 0.0
    v = m.get("speed_mps") or 0.0
    s += 1.0 if SPEED_RANGE[0] <= v <= SPEED_RANGE[1] else max(0.0, 1 - abs(v - 1.3) / 1.3)
    cv = m.get("cycle_period_cv")
    s += 1.0 if (cv is not None and cv < 0.005) else (0.5 if cv is not None and cv < 0.05 else 0.0)
    return s


def evaluate(job: tuple) -> dict:
    """Run one candidate; returns a JSON-able record."""
    factors, base_sets, horizon, engine_name = job
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim.simulate import simulate
    cfg = load_config("paper", sets_from_factors(factors, base_sets))
    if engine_name == "reference":
        from taga_mj.sim.engines.reference import ReferenceEngine
        eng = ReferenceEngine(cfg)
    else:
        from taga_mj.sim.engines.mujoco import MujocoEngine
        eng = MujocoEngine(cfg)
    t0 = time.perf_counter()
    res = simulate(eng, NeuralController(cfg), horizon, record_dt=0.005)
    m = run_metrics(res, transient=min(10.0, horizon / 2))
    m = {k: v for k, v in m.items() if not isinstance(v, np.ndarray)}
    return {"factors": factors, "base_sets": list(base_sets), "horizon": horizon,
            "engine": engine_name, "metrics": m, "message": res.message,
            "score": score(m, horizon), "change": change_size(factors),
            "wall_s": time.perf_counter() - t0}


class Log:
    """Append-only JSON-lines log of evaluations, keyed for resumption."""

    def __init__(self, path: Path):
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self.done: dict[str, dict] = {}
        if path.exists():
            for line in path.read_text().splitlines():
                if line.strip():
                    r = json.loads(line)
                    self.done[self.key(r["factors"], r["base_sets"], r["horizon"], r["engine"])] = r

    @staticmethod
    def key(factors, base_sets, horizon, engine) -> str:
        f = {k: round(v, 12) for k, v in sorted(factors.items()) if v != 1.0}
        return json.dumps([f, list(base_sets), horizon, engine], sort_keys=True)

    def add(self, r: dict) -> None:
        self.done[self.key(r["factors"], r["base_sets"], r["horizon"], r["engine"])] = r
        with open(self.path, "a") as fh:
            fh.write(json.dumps(r) + "\n")
            fh.flush()
            os.fsync(fh.fileno())


def run_jobs(jobs: list[tuple], log: Log, n_proc: int) -> list[dict]:
    todo = [j for j in jobs if log.key(j[0], j[1], j[2], j[3]) not in log.done]
    print(f"{len(jobs)} candidates, {len(jobs) - len(todo)} already evaluated", file=sys.stderr)
    t0 = time.perf_counter()
    if todo:
        with Pool(n_proc) as pool:
            for i, r in enumerate(pool.imap_unordered(evaluate, todo), 1):
                log.add(r)
                m = r["metrics"]
                print(f"[{i}/{len(todo)} {time.perf_counter() - t0:6.0f} s] score {r['score']:.3f} "
                      f"{m['status']:8s} t_end {m['t_end']:5.1f} v {m['speed_mps']:.2f} "
                      f"{_fmt(r['factors'])}", file=sys.stderr, flush=True)
    return [log.done[log.key(j[0], j[1], j[2], j[3])] for j in jobs]


def _fmt(factors: dict) -> str:
    return " ".join(f"{k.split('.')[1]}x{v:.3f}" for k, v in factors.items() if v != 1.0) or "paper"


def stage_global(args, log):
    d_grid = [0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2]
    e_grid = [0.85, 1.0, 1.15, 1.35]
    jobs = []
    for dfac, efac in itertools.product(d_grid, e_grid):
        f = {k: dfac for k in KEYS if k.startswith("rhythmic.")}
        f.update({k: efac for k in KEYS if k.startswith("sensory.")})
        jobs.append((f, tuple(args.set), args.horizon, args.engine))
    return run_jobs(jobs, log, args.jobs)


def stage_single(args, log):
    grid = [0.7, 0.8, 0.9, 1.1, 1.2, 1.3]
    jobs = [({k: g}, tuple(args.set), args.horizon, args.engine) for k in KEYS for g in grid]
    return run_jobs(jobs, log, args.jobs)


def summarise(log: Log, out: Path) -> None:
    rows = sorted(log.done.values(), key=lambda r: (-r["score"], r["change"]["l1"]))
    lines = ["| score | status | t_end | speed | cv | heel first | states | n changed | L1 | d>10% | change |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows[:40]:
        m = r["metrics"]
        cv = m.get("cycle_period_cv")
        lines.append(
            f"| {r['score']:.2f} | {m['status']} | {m['t_end']:.1f} | {m['speed_mps']:.2f} | "
            f"{'-' if cv is None else f'{cv:.4f}'} | {m.get('heel_first')} | {m.get('state_sequence_ok')} | "
            f"{r['change']['n_changed']} | {r['change']['l1']:.2f} | "
            f"{','.join(k.split('.')[1] for k in r['change']['d_beyond_10pct']) or '-'} | "
            f"{_fmt(r['factors'])} |")
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:22]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stage", choices=("global", "single"), default=None)
    ap.add_argument("--check", action="append", default=None, metavar="GROUP.NAME=VALUE",
                    help="evaluate one candidate given as absolute --set values")
    ap.add_argument("--factors", nargs="+", default=None, metavar="KEY=FACTOR[,KEY=FACTOR]",
                    help="evaluate these candidates (factors on the paper's values) in parallel")
    ap.add_argument("--set", action="append", default=[], help="fixed overrides for every candidate")
    ap.add_argument("--horizon", type=float, default=20.0)
    ap.add_argument("--engine", choices=("reference", "mujoco"), default="reference")
    ap.add_argument("--jobs", type=int, default=max(1, os.cpu_count() or 1))
    ap.add_argument("--out", default="renders/search")
    args = ap.parse_args()
    out = Path(args.out)
    log = Log(out / "evaluations.jsonl")
    if args.check:
        factors = {}
        for s in args.check:
            k, v = s.split("=", 1)
            factors[k] = float(v) / paper_value(k)
        r = run_jobs([(factors, tuple(args.set), args.horizon, args.engine)], log, 1)[0]
        print(json.dumps(r, indent=2))
    elif args.factors:
        jobs = []
        for spec in args.factors:
            f = {k: float(v) for k, v in (kv.split("=") for kv in spec.split(","))}
            for k in f:
                if k not in KEYS:
                    ap.error(f"--factors: {k!r} is not one of (d) or (e): {', '.join(KEYS)}")
            jobs.append((f, tuple(args.set), args.horizon, args.engine))
        run_jobs(jobs, log, args.jobs)
    elif args.stage == "global":
        stage_global(args, log)
    elif args.stage == "single":
        stage_single(args, log)
    summarise(log, out)


if __name__ == "__main__":
    main()
