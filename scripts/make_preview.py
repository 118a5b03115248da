"""Make renders/preview.gif, the animation in the README: the default configuration
walking, two gait cycles from a right heel strike after the transient, with the
ground-force arrows and the neural strip.

    .venv/bin/python scripts/make_preview.py            # simulates 14 s (about 15 s)
    .venv/bin/python scripts/make_preview.py --run renders/walk   # reuse a run

It must stay under 2 MB (checked here); the size, frame rate and the simulated
span are below.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "renders" / "preview.gif"
WIDTH, HEIGHT, FPS = 800, 450, 15
SIM_S = 14.0          # simulated; the preview starts after gait.TRANSIENT_S
CYCLES = 2
MAX_BYTES = 2_000_000


def simulate_default(out_dir: Path) -> Path:
    """Run the default configuration for SIM_S on the MuJoCo engine, written as
    ``taga-mj walk --engine mujoco`` writes it."""
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim.engines.mujoco import MujocoEngine
    from taga_mj.config.load import load_config
    from taga_mj.files import save_json, save_npz
    from taga_mj.sim.simulate import simulate
    cfg = load_config("default")
    res = simulate(MujocoEngine(cfg), NeuralController(cfg), SIM_S, record_dt=cfg.sim.record_dt)
    if not res.success:
        sys.exit(f"make_preview: the default configuration did not walk: {res.message}")
    save_npz(out_dir / "trajectory.npz", res.arrays())
    save_json(out_dir / "metrics.json", {"status": res.status, "config": cfg.to_dict()})
    return out_dir


def heel_strikes(run_dir: Path, side: str = "r") -> np.ndarray:
    """Times of the touchdowns of one heel (from the latch events of eq. 11)."""
    from taga_mj.model.body.segments import CONTACTS
    with np.load(run_dir / "trajectory.npz") as a:
        ev = a["contact_events"]
    k = CONTACTS.index(f"heel_{side}")
    return ev[(ev[:, 1] == k) & (ev[:, 2] == 1), 0]


def main(argv=None) -> int:
    from taga_mj.media import render
    from taga_mj.analysis.gait import TRANSIENT_S
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default=None, help="an existing run directory (default: simulate)")
    ap.add_argument("--out", default=str(OUT))
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(a.run) if a.run else simulate_default(Path(tmp))
        hs = heel_strikes(run_dir)
        hs = hs[hs > TRANSIENT_S]
        if len(hs) < CYCLES + 1:
            sys.exit(f"make_preview: fewer than {CYCLES + 1} right heel strikes after "
                     f"{TRANSIENT_S:g} s in {run_dir}")
        start, span = float(hs[0]), float(hs[CYCLES] - hs[0])
        stats = render.render(run_dir, a.out, WIDTH, HEIGHT, FPS, start=start, duration=span)
    print(render.summary(stats))
    if stats["bytes"] > MAX_BYTES:
        sys.exit(f"make_preview: {a.out} is {stats['bytes'] / 1e6:.2f} MB, over "
                 f"{MAX_BYTES / 1e6:g} MB; lower WIDTH, HEIGHT or FPS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
