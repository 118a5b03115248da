"""Walking runs: determinism, save/restore, and golden gait metrics (slow)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from taga_mj.model.neural.controller import NeuralController
from taga_mj.analysis.gait import run_metrics
from taga_mj.config.load import load_config
from taga_mj.sim.engines.reference import ReferenceEngine
from taga_mj.sim.simulate import load_state, save_state, simulate

DATA = Path(__file__).parent / "data"


def _engine(name, cfg):
    """The engine of ``taga-mj walk --engine NAME`` (MuJoCo: the default scheme)."""
    if name == "reference":
        return ReferenceEngine(cfg)
    from taga_mj.sim.engines.factory import make_engine
    return make_engine(cfg)


@pytest.mark.parametrize("engine", ["mujoco", "reference"])
def test_same_run_twice_is_bit_identical(default_cfg, engine):
    runs = [simulate(_engine(engine, default_cfg), NeuralController(default_cfg), 0.6)
            for _ in range(2)]
    a, b = (r.arrays() for r in runs)
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


@pytest.mark.parametrize("engine", ["mujoco", "reference"])
def test_restored_run_continues_bit_identically(default_cfg, engine, tmp_path):
    ctrl = NeuralController(default_cfg)
    whole = simulate(_engine(engine, default_cfg), ctrl, 0.8, record_dt=0.01)
    half = simulate(_engine(engine, default_cfg), ctrl, 0.4, record_dt=0.01)
    save_state(tmp_path / "state.npz", half.final)
    rest = simulate(_engine(engine, default_cfg), ctrl, 0.4, record_dt=0.01,
                    state=load_state(tmp_path / "state.npz"))
    assert np.array_equal(rest.final.q, whole.final.q)
    assert np.array_equal(rest.final.qd, whole.final.qd)
    assert np.array_equal(rest.final.c, whole.final.c)
    assert np.array_equal(rest.q, whole.q[40:])
    assert rest.final.t == whole.final.t


def _golden():
    return json.loads((DATA / "golden_default.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["mujoco", "reference"])
def test_default_configuration_walks_like_the_golden_run(default_cfg, engine):
    g = _golden()
    ref = g["engines"][engine]
    res = simulate(_engine(engine, default_cfg), NeuralController(default_cfg), g["duration_s"],
                   record_dt=default_cfg.sim.record_dt)
    m = run_metrics(res)
    assert m["status"] == "walking"
    assert m["heel_first"] and m["state_sequence_ok"]
    # on the default's limit cycle the stride-period CV is below 0.01 % (measured
    # 2.4e-6 % and 2.9e-6 %; the held native scheme's grid jitter gives 0.053 %)
    assert m["cycle_period_cv"] < 1e-4
    for key, tol in g["tolerances"].items():
        assert m[key] == pytest.approx(ref[key], rel=tol), key


def test_mujoco_config_on_the_paper_contact_is_the_q6_tuned_walk():
    """The 'mujoco' configuration changes MuJoCo's contact and limit parameters only (and
    holds the switches, which MuJoCo's own contact needs): on the paper's contact (eq. 11,
    eq. 12 as forces) it runs the walk of its base, q6-tuned, with held switches bit
    for bit."""
    from taga_mj.sim.engines.factory import make_engine
    held = load_config("q6-tuned", ["sim.switching=held"])
    mj_cfg = load_config("mujoco")
    assert mj_cfg.sim.switching == "held"
    runs = [simulate(make_engine(c, mode="native"), NeuralController(c), 0.5)
            for c in (held, mj_cfg)]
    assert np.array_equal(runs[0].q, runs[1].q) and np.array_equal(runs[0].c, runs[1].c)


@pytest.mark.slow
def test_mujoco_configuration_walks_on_the_mjcf_contact_like_the_golden_run():
    """`taga-mj walk --contact mujoco --config mujoco --duration 60`: the MJCF's own
    contact and joint limits carry the gait (tests/data/golden_mujoco.json)."""
    from taga_mj.sim.engines.mujoco import MujocoEngine
    g = json.loads((DATA / "golden_mujoco.json").read_text())
    ref = g["engines"]["mujoco_contact"]
    cfg = load_config("mujoco")
    res = simulate(MujocoEngine(cfg, mode="native", contact="mujoco"), NeuralController(cfg),
                   g["duration_s"], record_dt=cfg.sim.record_dt)
    m = run_metrics(res)
    assert m["status"] == "walking", res.message
    assert m["heel_first"] and m["state_sequence_ok"]
    assert m["cycle_period_cv"] < 0.005
    for key, tol in g["tolerances"].items():
        assert m[key] == pytest.approx(ref[key], rel=tol), key


def test_ctrl_c_raises_unless_the_run_is_to_be_kept():
    """Ctrl-C during `simulate` stops the loop cleanly between chunks and raises
    KeyboardInterrupt (a sweep's or a search's task must not take a cut-short run for a
    result); `keep_interrupted=True` (taga-mj walk) returns it marked interrupted."""
    import signal
    import subprocess
    import sys
    code = ("import sys, time\n"
            "from taga_mj.config.load import load_config\n"
            "from taga_mj.model.neural.controller import NeuralController\n"
            "from taga_mj.sim.engines.factory import make_engine\n"
            "from taga_mj.sim.simulate import simulate\n"
            "cfg = load_config('default'); eng = make_engine(cfg)\n"
            "simulate(eng, NeuralController(cfg), 0.1)\n"
            "print('go', flush=True)\n"
            "try:\n"
            "    r = simulate(eng, NeuralController(cfg), 600.0, keep_interrupted=KEEP)\n"
            "    print('returned', r.status, flush=True)\n"
            "except KeyboardInterrupt as e:\n"
            "    print('raised', e, flush=True)\n")
    for keep, expect in ((False, "raised interrupted at t ="), (True, "returned interrupted")):
        p = subprocess.Popen([sys.executable, "-c", code.replace("KEEP", str(keep))],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert p.stdout.readline().strip() == "go"
        import time
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=120)
        assert out.startswith(expect), out + err
