"""Cross-validation of the MuJoCo engine against the reference engine, one quantity
at a time over 1000 seeded random states, and over 1 s of motion."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.analysis import crossval
from taga_mj.analysis.crossval import QUANTITIES, TOLERANCE, TRAJECTORY_TOLERANCE
from taga_mj.config.load import load_config
from taga_mj.model.body.passive import passive_torques_q
from taga_mj.sim.engines.factory import make_engine

N_STATES = 1000
SEED = 0
#: Native mode drifts from the reference (held forces, first-order implicitfast);
#: measured 0.015 rad (RK4) and 0.018 rad (implicitfast) over 1 s, see models/README.md.
NATIVE_DRIFT_BOUND = 0.05


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def states(cfg):
    return crossval.random_states(cfg, N_STATES, np.random.default_rng(SEED))


@pytest.fixture(scope="module")
def errors(cfg, states):
    cmp = crossval.StateComparison(cfg)
    out = {k: np.empty(len(states)) for k in QUANTITIES}
    for i, s in enumerate(states):
        for k, v in cmp.evaluate(s).items():
            out[k][i] = v
    return out


def test_random_states_exercise_ground_and_joint_limits(cfg, states):
    """The comparisons below are not vacuous: most states have ground forces and most
    have an elastic joint limit of eq. 12 engaged."""
    ref = make_engine(cfg, "reference")
    with_ground = with_limit = 0
    for s in states:
        fr = ref.frame(s.q, s.qd, s.latch)
        with_ground += bool(np.any(fr.F_g[:, 1] > 0))
        with_limit += bool(np.any(passive_torques_q(s.q, np.zeros(B.N_Q), cfg.passive)))
    assert with_ground > 0.7 * len(states) and with_limit > 0.7 * len(states)
    assert len(states) >= 1000


@pytest.mark.parametrize("quantity", QUANTITIES)
def test_quantity_matches_the_reference(errors, quantity):
    worst = float(np.max(errors[quantity]))
    assert worst <= TOLERANCE, f"{quantity}: max relative error {worst:.3g} > {TOLERANCE:g}"


def test_a_wrong_body_fails_the_comparison(cfg, states):
    """The comparison can fail: MuJoCo built with a thigh 0.1 % heavier is caught."""
    wrong = dataclasses.replace(cfg, body=dataclasses.replace(cfg.body, m_t=cfg.body.m_t * 1.001))
    cmp = crossval.StateComparison(cfg)
    cmp.mj = crossval.MujocoEngine(wrong, mode="coupled")
    e = cmp.evaluate(states[0])
    assert e["mass_matrix"] > 100 * TOLERANCE and e["qacc"] > 100 * TOLERANCE


def test_a_body_override_reaches_both_engines():
    """A carried load (heavier HAT) and longer shanks: both engines still agree."""
    base = load_config()
    cfg = load_config(sets=["body.m_H=58.0", "body.I_H=1.7", "body.l_s=0.23"])
    states = crossval.random_states(cfg, 50, np.random.default_rng(1))
    cmp = crossval.StateComparison(cfg)
    assert cmp.mj.model.body("hat").mass[0] == 58.0 != base.body.m_H
    for s in states:
        e = cmp.evaluate(s)
        assert max(e.values()) <= TOLERANCE, e


@pytest.fixture(scope="module")
def trajectories(cfg):
    return crossval.compare_trajectories(cfg, duration=1.0, seed=SEED)


def test_coupled_mujoco_follows_the_reference_for_one_second(trajectories):
    d = trajectories["max_angle_diff"]["coupled"]
    assert d <= TRAJECTORY_TOLERANCE, f"coupled drifted {d:.3g} rad from the reference"
    assert trajectories["t"][-1] == pytest.approx(1.0)


def test_native_drift_is_bounded_and_larger_than_coupled(trajectories):
    for name in ("native_rk4", "native_implicitfast"):
        d = trajectories["max_angle_diff"][name]
        assert trajectories["max_angle_diff"]["coupled"] < d < NATIVE_DRIFT_BOUND, (name, d)


def test_compare_engines_writes_its_report(cfg, tmp_path):
    out = crossval.run(cfg, tmp_path, n_states=20, duration=0.05, seed=3, contact=False)
    data = json.loads((tmp_path / "engines.json").read_text())
    for key in ("n_states", "max_qacc_error", "max_angle_diff_coupled", "max_angle_diff_native",
                "duration_s", "errors", "wall_s_per_simulated_s"):
        assert key in data, key
    assert data == json.loads(json.dumps(out))
    assert data["n_states"] == 20 and data["duration_s"] == 0.05
    assert data["states_passed"] and data["coupled_passed"]
    assert (tmp_path / "engines.png").stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["engines.json", "engines.png"]


@pytest.mark.slow
def test_compare_engines_full_run(cfg, tmp_path):
    data = crossval.run(cfg, tmp_path)
    assert data["n_states"] == N_STATES and data["states_passed"] and data["coupled_passed"]
    sc = data["soft_contact"]["rigid_foot_full_weight"]
    assert sc["mujoco"]["sag_mm"] == pytest.approx(sc["paper"]["sag_mm"], rel=0.01)


def test_rigid_foot_on_eq11_settles_at_the_static_solution(cfg):
    """The rigid-foot integrator of the soft-contact comparison: each of heel and toe
    carries half the weight W, and eq. 11 at rest gives k_g 1(d) d = W / 2."""
    M = B.Geometry.from_params(cfg.body).total_mass
    k = cfg.ground.k_g
    for mass in (M / 2, M):
        per_point = mass * cfg.body.g / 2
        d = np.sqrt(per_point / (100 * k)) if per_point < 0.01 * k else per_point / k
        r = crossval.rigid_foot(cfg, mass, 0.0, crossval.FOOT_SETTLE_S)
        assert r["paper_penetration"][-1] == pytest.approx(d, rel=1e-4)
