"""Body conventions (readings angles, sides, foot_triangle and initial_posture) and list K's initial posture."""

from __future__ import annotations

import numpy as np
import pytest

from taga_mj.model.body import segments as B


def test_axis_convention():
    # theta = pi/2 is vertical (distal end down), theta < pi/2 puts the distal end forward.
    assert np.allclose(B.axis(np.pi / 2), [0.0, -1.0])
    assert B.axis(1.0)[0] > 0 and B.axis(2.0)[0] < 0


def test_foot_triangle_is_flat_at_0_9849(cfg):
    off = B.foot_offsets(0.9849, cfg.body)
    assert off["heel"][1] == pytest.approx(off["toe"][1], abs=2e-4)
    assert np.linalg.norm(off["toe"] - off["heel"]) == pytest.approx(0.21, abs=0.005)
    assert off["ankle"][1] - off["heel"][1] == pytest.approx(0.095, abs=0.002)
    # at the paper's 0.9948 the toe is about 2.1 mm below the heel (reading foot_neutral)
    off2 = B.foot_offsets(0.9948, cfg.body)
    assert off2["heel"][1] - off2["toe"][1] == pytest.approx(0.0021, abs=3e-4)
    # heel behind the ankle, toe in front of it
    assert off["heel"][0] < off["ankle"][0] < off["toe"][0]


def test_list_K_posture(cfg, geom):
    q, qd = B.initial_state(cfg, geom)
    assert np.abs(B.constraint_violation(q, geom)).max() < 1e-15
    pos, vel, _ = B.contact_kinematics(q, qd, cfg.body)
    i = {n: k for k, n in enumerate(B.CONTACTS)}
    # left foot flat, heel and toe about 1 cm below the ground (reading initial_posture)
    assert -0.012 < pos[i["heel_l"], 1] < -0.008
    assert -0.012 < pos[i["toe_l"], 1] < -0.008
    assert abs(pos[i["heel_l"], 1] - pos[i["toe_l"], 1]) < 0.001
    # right leg swings: heel about 13 cm up, hip flexed ~54 deg, knee ~44 deg
    assert pos[i["heel_r"], 1] == pytest.approx(0.13, abs=0.01)
    th = q[B.TH]
    assert np.degrees(th[B.PELVIS] - th[B.THIGH_R]) == pytest.approx(53.5, abs=1.0)
    assert np.degrees(th[B.SHANK_R] - th[B.THIGH_R]) == pytest.approx(43.6, abs=1.0)
    # velocities consistent with the constraints
    from taga_mj.model.body.segments import ConstraintMatrices
    assert np.abs(ConstraintMatrices(geom).phi(th) @ qd).max() < 1e-14
    assert qd[B.X][B.PELVIS] == 0.7


def test_assemble_is_consistent_with_finite_differences(cfg, geom):
    rng = np.random.default_rng(1)
    th = np.array(cfg.initial.theta) + rng.normal(0, 0.2, 8)
    dth = rng.normal(0, 2, 8)
    h = 1e-6
    q0, qd = B.assemble(0.3, 0.9, th, 0.5, -0.1, dth, geom=geom)
    q1, _ = B.assemble(0.3 + 0.5 * h, 0.9 - 0.1 * h, th + dth * h, geom=geom)
    assert np.allclose((q1 - q0) / h, qd, atol=1e-5)


def test_point_velocity_matches_finite_difference(cfg, geom):
    rng = np.random.default_rng(2)
    th = np.array(cfg.initial.theta) + rng.normal(0, 0.2, 8)
    dth = rng.normal(0, 3, 8)
    h = 1e-7
    q0, qd = B.assemble(0.0, 1.0, th, 0.7, 0.1, dth, geom=geom)
    q1, _ = B.assemble(0.7 * h, 1.0 + 0.1 * h, th + dth * h, geom=geom)
    p0, v0, _ = B.contact_kinematics(q0, qd, cfg.body)
    p1, _, _ = B.contact_kinematics(q1, qd, cfg.body)
    assert np.allclose((p1 - p0) / h, v0, atol=1e-5)


def test_joint_torque_map_is_action_reaction():
    # each joint torque acts on exactly two segments, equal and opposite (eq. 10)
    C = B.JOINT_TORQUE_MAP
    assert np.allclose(C.sum(axis=0), 0.0)
    assert np.all(np.abs(C).sum(axis=0) == 2)
