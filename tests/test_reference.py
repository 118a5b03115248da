"""The reference engine (eq. 10-19): invariants and an analytic static case."""

from __future__ import annotations

import numpy as np
from scipy.optimize import fsolve

from taga_mj.analysis.checks import assert_restore_reproduces, flight_energy_error, standing_state
from taga_mj.model.body import segments as B
from taga_mj.model.body.dynamics import N_F, gauss_solve, new_ref_work, phi_omega, phi_row_dot
from taga_mj.model.body.segments import constraint_jacobian
from taga_mj.model.torques import PostureHold, RandomTorques, ZeroTorques
from taga_mj.model.body.passive import joint_angles
from taga_mj.sim.engines.reference import ReferenceEngine
from taga_mj.sim.simulate import simulate


def test_energy_is_conserved_in_flight(cfg):
    # measured: 2.6e-11 J over 2 s at 0.25 ms, the round-off floor (~eps * 686 J * sqrt(n))
    assert flight_energy_error(cfg, 0.00025) < 1e-6


def test_energy_error_has_order_four(cfg):
    # At 0.25 ms the truncation error (~3e-12 J) is below the round-off floor, so the
    # order is measured where truncation dominates: 2 ms -> 1 ms (measured ratio 15.9).
    e2, e1 = flight_energy_error(cfg, 0.002), flight_energy_error(cfg, 0.001)
    assert 12.0 < e2 / e1 < 20.0


def test_constraints_hold_over_20_s_of_driven_motion(cfg, geom):
    """Seeded random joint torques on a body held up by stiff joints, ground and
    passive torques on: the constraint violation stays below 1e-8 m."""
    eng = ReferenceEngine(cfg)
    q, qd = standing_state(cfg, geom, sink=0.008)
    rt = RandomTorques(np.random.default_rng(20), amplitude=60.0)
    ctrl = PostureHold(joint_angles(q[B.TH]), extra=rt)
    st = eng.initial(ctrl, q, qd)
    worst, y_min, moved = 0.0, np.inf, 0.0
    th0 = st.q[B.TH].copy()
    # the one loop, the state recorded every 20 steps
    res = simulate(eng, ctrl, 20.0, state=st, record_dt=20 * eng.dt, stop_on_fall=False)
    assert res.final.n_steps == int(20.0 / eng.dt) and len(res.t) >= int(20.0 / eng.dt) // 20
    for qi in res.q:
        worst = max(worst, np.abs(B.constraint_violation(qi, geom)).max())
        y_min = min(y_min, qi[B.Y][B.PELVIS])
        moved = max(moved, np.abs(qi[B.TH] - th0).max())
    st = res.final
    assert np.isfinite(st.q).all()
    assert y_min > 0.9        # standing, not lying on the floor
    assert moved > 0.01       # and really moving
    assert worst < 1e-8


def _ground_law(d: float, k_g: float) -> float:
    """Vertical force of one point at penetration d, at rest (eq. 11 with its ramp)."""
    return 100 * k_g * d * d if d < 0.01 else k_g * d


def test_standing_body_settles_at_the_predicted_penetration(cfg, geom):
    """Body with stiff joints on flat feet: statics plus eq. 11 predict the heel and
    toe penetrations (below 1 cm a point carries 100 k_g d^2); the simulated body
    stays there to 2 %."""
    k_g, W = cfg.ground.k_g, geom.total_mass * cfg.body.g
    q_flat, _ = standing_state(cfg, geom)
    th0 = q_flat[B.TH]

    def posture(x):
        sink, tilt = x
        q, qd = B.assemble(0.0, q_flat[B.Y][B.PELVIS] - sink, th0 + tilt, geom=geom)
        return q, qd

    def residual(x):
        q, qd = posture(x)
        pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
        d = -pos[:, 1]
        F = np.array([_ground_law(max(di, 0.0), k_g) for di in d])
        x_cg = B.center_of_gravity(q, geom)[0]
        return [F.sum() / W - 1.0, F @ (pos[:, 0] - x_cg) / W]

    sol = fsolve(residual, [0.008, 0.0], xtol=1e-13)
    q, qd = posture(sol)
    pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
    predicted = -pos[:, 1]
    assert np.all(predicted > 0) and np.all(predicted < 0.01)   # on the ramp

    eng = ReferenceEngine(cfg)
    ctrl = PostureHold(joint_angles(th0))
    st = eng.initial(ctrl, q, qd)
    # the one loop, the state recorded every 10 steps
    res = simulate(eng, ctrl, 2.0, state=st, record_dt=10 * eng.dt, stop_on_fall=False)
    assert res.final.n_steps == int(2.0 / eng.dt) and len(res.t) >= int(2.0 / eng.dt) // 10
    pens = []
    for qi, qdi in zip(res.q, res.qd):
        p, _, _ = B.contact_kinematics(qi, qdi, cfg.body)
        pens.append(-p[:, 1])
    pens = np.array(pens)
    # the joints' small give under the load (PD gain 2e4 N m/rad) rocks the body a
    # little at first; over the second second it rests at the prediction
    late = pens[len(pens) // 2:]
    assert np.abs(late.mean(axis=0) / predicted - 1).max() < 0.02
    assert np.abs(pens / predicted - 1).max() < 0.05
    # and the prediction is not the trivial one: heel and toe loads differ
    assert abs(predicted[0] - predicted[2]) > 0.001


def test_projection_restores_consistent_velocities(cfg, geom):
    eng = ReferenceEngine(cfg)
    q, qd = B.initial_state(cfg, geom)
    bad = qd + np.random.default_rng(3).normal(0, 0.1, qd.shape)
    good = eng.project(q, bad)
    Phi = eng.constraints.phi(q[B.TH])
    assert np.abs(Phi @ bad).max() > 1e-3
    assert np.abs(Phi @ good).max() < 1e-13


def test_state_copy_restores_bit_identically(cfg):
    assert_restore_reproduces(ReferenceEngine(cfg), RandomTorques(np.random.default_rng(5)), 200)


def test_initial_latches_the_left_foot(cfg):
    st = ReferenceEngine(cfg).initial(ZeroTorques())
    assert st.latch.engaged.tolist() == [False, True, False, True]


def test_the_posture_hold_is_the_loops_torque_controller(cfg, geom):
    """model.torques.PostureHold: its Python call and the compiled loop's TORQUE
    controller are the one kernel (hold_torques); the extensor signs are eq. 15's (a
    positive knee torque increases d, the others decrease it), and a joint displaced
    from d0 is pushed back."""
    from taga_mj.model.torques import EXTENSOR_SIGN
    from taga_mj.model.frame import BodyFrame

    assert EXTENSOR_SIGN.tolist() == [-1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0]
    q, qd = standing_state(cfg, geom)
    d0 = joint_angles(q[B.TH])
    hold = PostureHold(d0 + 0.1, K=100.0, D=0.0)
    T, _ = hold(0.0, BodyFrame(q, qd, None, None, None, None, None), np.zeros(0))
    # d = d0 - 0.1 of the hold's posture: each torque moves d up (T sign_j > 0)
    assert np.all(T * EXTENSOR_SIGN > 0) and np.allclose(np.abs(T), 10.0)
    eng = ReferenceEngine(cfg)
    res = simulate(eng, hold, 0.01, state=eng.initial(hold, q, qd), record_dt=eng.dt,
                   stop_on_fall=False)
    assert np.array_equal(res.T_a[0], T)


def _dense_phi_omega(Phi, minv):
    """Phi M^-1 Phi^T summed over all 24 columns, skipping zero products (the sum the
    sparse kernel must reproduce to the bit)."""
    n = Phi.shape[0]
    out = np.zeros((n, n))
    for a in range(n):
        for b in range(a, n):
            s = 0.0
            for i in range(Phi.shape[1]):
                if Phi[a, i] != 0.0 and Phi[b, i] != 0.0:
                    s += Phi[a, i] * minv[i] * Phi[b, i]
            out[a, b] = out[b, a] = s
    return out


def _dense_gauss(A, b):
    """Gaussian elimination with partial pivoting over every entry (no zero skipped)."""
    A, b = A.copy(), b.copy()
    n = A.shape[0]
    for k in range(n):
        p = k + int(np.argmax(np.abs(A[k:, k])))       # the first largest pivot
        if p != k:
            A[[k, p], k:] = A[[p, k], k:]
            b[[k, p]] = b[[p, k]]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    x = np.zeros(n)
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * x[j]
        x[i] = s / A[i, i]
    return x


def test_eq18s_sparse_sums_are_the_dense_sums_to_the_bit(cfg, geom):
    """Phi Omega over each row's four columns (eq. 17), Phi x the same, and the
    elimination that skips the pivot row's zeros: equal, bit for bit, to the sums over
    all 24 columns and the dense elimination, at seeded random postures; and the
    solution solves the system (numpy)."""
    arr = geom.arrays()
    rng = np.random.default_rng(18)
    ws = new_ref_work()
    for _ in range(20):
        th = rng.uniform(-np.pi, np.pi, B.N_SEG)
        constraint_jacobian(th, arr.ja, arr.jb, arr.la, arr.lb, ws.Phi)
        cols = arr.phi_cols
        nonzero = {(a, i) for a, i in zip(*np.nonzero(ws.Phi))}
        assert nonzero <= {(a, int(i)) for a in range(N_F) for i in cols[a]}
        assert np.all(np.diff(cols, axis=1) > 0)
        phi_omega(ws.Phi, cols, arr.minv, ws.PhiOm)
        dense = _dense_phi_omega(ws.Phi, arr.minv)
        assert np.array_equal(ws.PhiOm, dense)
        x = rng.normal(size=B.N_Q)
        for a in range(N_F):
            want = 0.0
            for i in range(B.N_Q):
                if ws.Phi[a, i] != 0.0:
                    want += ws.Phi[a, i] * x[i]
            assert phi_row_dot(ws.Phi, cols, a, x) == want
        rhs = rng.normal(size=N_F)
        want = _dense_gauss(dense, rhs)
        A, b, got = dense.copy(), rhs.copy(), np.zeros(N_F)
        gauss_solve(A, b, got, ws.nz)
        assert np.array_equal(got, want)
        np.testing.assert_allclose(dense @ got, rhs, rtol=0, atol=1e-9 * np.abs(rhs).max())
