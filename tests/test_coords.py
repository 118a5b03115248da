"""The map between MuJoCo's coordinates and the paper's (taga_mj.model.body.coords): round
trips, agreement with body.assemble, the constraints, the Jacobian. Where MuJoCo's
compiled model is the other side of a check (frames, the tree, gears), the test is
in test_mjcf.py."""

from __future__ import annotations

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.body import coords as C

N_RANDOM = 200
POS_TOL = 1e-12          # m / rad: rounding of the kinematic chain


def test_map_round_trips_both_ways(coords, random_qpos):
    rng = np.random.default_rng(2)
    qpos, qvel = random_qpos(rng, N_RANDOM)
    for p, v in zip(qpos, qvel):
        q, qd = coords.to_inertial(p, v)
        p2, v2 = coords.from_inertial(q, qd)
        assert np.max(np.abs(p2 - p)) < POS_TOL and np.max(np.abs(v2 - v)) < 1e-11
        q2, qd2 = coords.to_inertial(p2, v2)
        assert np.max(np.abs(q2 - q)) < POS_TOL and np.max(np.abs(qd2 - qd)) < 1e-11


def test_map_agrees_with_assemble(coords, random_qpos):
    """to_inertial(qpos, qvel) equals body.assemble from the pelvis and the angles."""
    rng = np.random.default_rng(3)
    qpos, qvel = random_qpos(rng, N_RANDOM)
    for p, v in zip(qpos, qvel):
        q, qd = coords.to_inertial(p, v)
        P = B.PELVIS
        qa, qda = B.assemble(q[B.X][P], q[B.Y][P], q[B.TH], qd[B.X][P], qd[B.Y][P], qd[B.TH],
                             geom=coords.geom)
        assert np.max(np.abs(q - qa)) < POS_TOL and np.max(np.abs(qd - qda)) < 1e-11


def test_velocities_satisfy_the_constraints(coords, random_qpos):
    """Phi qd = 0 (eq. 17): MuJoCo's minimal coordinates meet the constraints exactly."""
    cm = B.ConstraintMatrices(coords.geom)
    rng = np.random.default_rng(4)
    qpos, qvel = random_qpos(rng, N_RANDOM)
    for p, v in zip(qpos, qvel):
        q, qd = coords.to_inertial(p, v)
        assert np.max(np.abs(cm.phi(q[B.TH]) @ qd)) < 1e-11


def test_jacobian_and_centripetal_terms_by_finite_differences(coords, random_qpos):
    rng = np.random.default_rng(5)
    qpos, qvel = random_qpos(rng, 20)
    eps = 1e-6
    for p, v in zip(qpos, qvel):
        J = coords.jacobian(p)
        _, qd = coords.to_inertial(p, v)
        assert np.max(np.abs(J @ v - qd)) < 1e-11
        Jfd = np.stack([(coords.to_inertial(p + eps * e, v)[0] - coords.to_inertial(p - eps * e, v)[0])
                        / (2 * eps) for e in np.eye(C.NQ)], axis=1)
        assert np.max(np.abs(J - Jfd)) < 1e-8
        # d/dt (J qvel) at qacc = 0 is Jdot qvel
        qd_fd = (coords.to_inertial(p + eps * v, v)[1] - coords.to_inertial(p - eps * v, v)[1]) / (2 * eps)
        assert np.max(np.abs(coords.centripetal(p, v) - qd_fd)) < 1e-6


def test_flat_foot_angle_levels_heel_and_toe(cfg):
    th = C.flat_foot_angle(cfg.body)
    off = B.foot_offsets(th, cfg.body)
    assert off["heel"][1] == pytest.approx(off["toe"][1], abs=1e-15)
    assert th == pytest.approx(0.9849, abs=5e-4)            # reading foot_neutral
