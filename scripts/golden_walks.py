"""Remake tests/data/golden_default.json and golden_tuned.json (tuned-paper, tuned-human,
human-extended and human): 60 s from list K on
each engine with its default scheme, as ``taga-mj walk --engine E --duration 60``
runs it, and the metrics of ``taga_mj.analysis.gait.run_metrics``.

    python scripts/golden_walks.py            # both files
    python scripts/golden_walks.py default    # golden_default.json only
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np

from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import make_engine
from taga_mj.files import save_json
from taga_mj.analysis.gait import run_metrics
from taga_mj.config.load import load_config
from taga_mj.sim.simulate import simulate

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
DURATION = 60.0
#: The fitted configurations of golden_tuned.json.
TUNED = ("tuned-paper", "tuned-human", "human-extended", "human")
KEYS = ("speed_mps", "cycle_period_s", "cycle_period_cv", "stride_length_m",
        "stance_fraction", "double_support_fraction", "step_asymmetry", "n_strides",
        "heel_first", "state_sequence_ok")
TOLERANCES = {"speed_mps": 0.005, "cycle_period_s": 0.005, "stride_length_m": 0.005,
              "stance_fraction": 0.005, "double_support_fraction": 0.01}


def metrics(config: str, engine: str) -> dict:
    cfg = load_config(config)
    res = simulate(make_engine(cfg, engine), NeuralController(cfg), DURATION,
                   record_dt=cfg.sim.record_dt)
    m = run_metrics(res)
    if m["status"] != "walking":
        raise SystemExit(f"{config} on {engine}: {res.message}")
    print(f"{config:12s} {engine:9s} speed {m['speed_mps']:.5f} m/s, period "
          f"{m['cycle_period_s']:.7f} s, CV {m['cycle_period_cv']:.2e}", flush=True)
    return {k: m[k] for k in KEYS}


def made() -> str:
    return f"mujoco {mujoco.__version__}, numpy {np.__version__}"


def main(which: list[str]) -> int:
    which = which or ["default", "tuned"]
    engines = ("mujoco", "reference")
    if "default" in which:
        save_json(DATA / "golden_default.json", {
            "command": "taga-mj walk --engine {mujoco,reference} --duration 60 --out DIR "
                       "(default configuration; MuJoCo coupled RK4 / reference engine, "
                       "switches located), metrics by taga_mj.analysis.gait.run_metrics; remade by "
                       "python scripts/golden_walks.py default",
            "made with": made(), "duration_s": DURATION, "tolerances": TOLERANCES,
            "engines": {e: metrics("default", e) for e in engines}})
    if "tuned" in which:
        save_json(DATA / "golden_tuned.json", {
            "command": "taga-mj walk --config {tuned-paper,tuned-human,human-extended,human} "
                       "--engine {mujoco,reference} --duration 60 --out DIR (MuJoCo coupled RK4 / "
                       "reference engine, switches located), metrics by "
                       "taga_mj.analysis.gait.run_metrics; remade by python "
                       "scripts/golden_walks.py tuned",
            "made with": made(), "duration_s": DURATION, "tolerances": TOLERANCES,
            "configs": {c: {e: metrics(c, e) for e in engines}
                        for c in TUNED}})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
