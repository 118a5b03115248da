"""Eq. 18 against an independent Lagrangian formulation, and eq. 10 as printed.

The reference engine (:mod:`taga_mj.sim.engines.reference`) builds eq. 10 generically from the
joint table of :mod:`taga_mj.model.body.segments` (``Omega = M^-1 Phi^T``, ``JOINT_TORQUE_MAP``,
``clockwise_moment``) and solves eq. 18. This file checks it against things written
here from the paper alone, sharing no code with the package's kinematics:

* an independent formulation: Lagrange's equations in the 10 generalised
  coordinates ``s = (x2, y2, theta1..theta8)`` (pelvis centre and the 8 inertial
  angles), derived below with sympy from the kinematic chain of eq. 13 (written
  out here by hand), ``T = sum m v^2/2 + I thetadot^2/2`` and ``V = sum m g y``:
  ``M(s) s'' + h(s, s') = Q_gen``, where ``M`` is the Hessian of ``T`` in ``s'``,
  ``h = (d^2T/ds' ds) s' - dT/ds + dV/ds``, and ``Q_gen`` is the virtual work of
  the joint torques (torque table :data:`TORQUE_TABLE_EQ10`, read off the printed
  eq. 10) and of the four ground forces at the heel/toe points of the foot
  triangle (reading foot_triangle) through the points' Jacobians;
* eq. 10 typed in row by row as printed (:func:`eq10_residual`), into which the
  reference's accelerations and constraint forces are substituted;
* eq. 14 typed in row by row (:func:`phi_eq14`), for the velocity projection of eq. 19.

The sympy derivation takes a few seconds and is cached at module level.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp

from taga_mj.model.body import segments as B
from taga_mj.config.params import paper_config
from taga_mj.model.body.dynamics import generalized_forces
from taga_mj.sim.engines.reference import ReferenceEngine

N_STATES = 256
SEED = 20250802
RTOL = 1e-9

#: Clockwise torque on segment i (row; HAT, pelvis, thigh r, thigh l, shank r,
#: shank l, foot r, foot l) from joint torque T_j (column j = 1..7), copied from
#: the torque terms of the printed eq. 10 (T_pj and T_aj enter alike):
#:   HAT -T1; pelvis +T1 -T2 -T3; thigh_r +T2 +T4; thigh_l +T3 +T5;
#:   shank_r -T4 -T6; shank_l -T5 -T7; foot_r +T6; foot_l +T7.
TORQUE_TABLE_EQ10 = np.array([
    # T1  T2  T3  T4  T5  T6  T7
    [-1,  0,  0,  0,  0,  0,  0],
    [+1, -1, -1,  0,  0,  0,  0],
    [0,  +1,  0, +1,  0,  0,  0],
    [0,   0, +1,  0, +1,  0,  0],
    [0,   0,  0, -1,  0, -1,  0],
    [0,   0,  0,  0, -1,  0, -1],
    [0,   0,  0,  0,  0, +1,  0],
    [0,   0,  0,  0,  0,  0, +1],
], dtype=float)

#: List K, the initial angles (theta_1..theta_8) and pelvis position.
LIST_K_THETA = np.array([1.714, 1.588, 0.653, 1.618, 1.418, 1.623, 0.543, 0.984])
LIST_K_PELVIS = np.array([1.000, 0.984])

PARAM_NAMES = ("m_H", "m_p", "m_t", "m_s", "m_f", "I_H", "I_p", "I_t", "I_s", "I_f",
               "l_H2", "l_p", "l_t", "l_s", "l_f1", "l_f2", "l_f3", "alpha1", "alpha2", "g")

# Generalised coordinate layout and where its entries sit in the reference's q (24,).
GEN_IN_Q = np.array([1, 9] + list(range(16, 24)))   # x2, y2, theta1..theta8


# -- the independent model, derived with sympy ------------------------------------

@functools.lru_cache(maxsize=None)
def lagrange_model():
    """Derive and lambdify Lagrange's equations in s = (x2, y2, theta1..theta8).

    Returns a dict of numeric functions, all taking ``(s, sd, p)`` (or
    ``(s, sd, sdd, p)``) with ``p`` the parameter vector in :data:`PARAM_NAMES` order:
    ``M`` (10, 10), ``h`` (10,), ``pos`` / ``vel`` / ``acc`` (24,) in the layout
    (x1..x8, y1..y8, theta1..theta8), ``contacts`` (4, 2) heel_r, heel_l, toe_r,
    toe_l positions and ``Jc`` (4, 2, 10) their Jacobians.
    """
    x2, y2 = sp.symbols("x2 y2")
    th = sp.symbols("th1:9")
    dx2, dy2 = sp.symbols("dx2 dy2")
    dth = sp.symbols("dth1:9")
    ddx2, ddy2 = sp.symbols("ddx2 ddy2")
    ddth = sp.symbols("ddth1:9")
    par = sp.symbols(" ".join(PARAM_NAMES))
    (m_H, m_p, m_t, m_s, m_f, I_H, I_p, I_t, I_s, I_f,
     l_H2, l_p, l_t, l_s, l_f1, l_f2, l_f3, al1, al2, g) = par
    s = sp.Matrix([x2, y2, *th])
    sd = sp.Matrix([dx2, dy2, *dth])
    sdd = sp.Matrix([ddx2, ddy2, *ddth])
    c, si = sp.cos, sp.sin
    t1, t2, t3, t4, t5, t6, t7, t8 = th

    # Eq. 13, solved segment by segment outwards from the pelvis.
    X2, Y2 = x2, y2
    X1, Y1 = X2 - l_p * c(t2) - l_H2 * c(t1), Y2 + l_p * si(t2) + l_H2 * si(t1)
    X3, Y3 = X2 + l_p * c(t2) + l_t * c(t3), Y2 - l_p * si(t2) - l_t * si(t3)
    X4, Y4 = X2 + l_p * c(t2) + l_t * c(t4), Y2 - l_p * si(t2) - l_t * si(t4)
    X5, Y5 = X3 + l_t * c(t3) + l_s * c(t5), Y3 - l_t * si(t3) - l_s * si(t5)
    X6, Y6 = X4 + l_t * c(t4) + l_s * c(t6), Y4 - l_t * si(t4) - l_s * si(t6)
    X7, Y7 = X5 + l_s * c(t5) + l_f1 * c(t7), Y5 - l_s * si(t5) - l_f1 * si(t7)
    X8, Y8 = X6 + l_s * c(t6) + l_f1 * c(t8), Y6 - l_s * si(t6) - l_f1 * si(t8)
    xs = [X1, X2, X3, X4, X5, X6, X7, X8]
    ys = [Y1, Y2, Y3, Y4, Y5, Y6, Y7, Y8]
    pos = sp.Matrix(xs + ys + list(th))

    # Heel and toe points of the foot triangle (reading foot_triangle); order F_g1..F_g4.
    def heel(Xf, Yf, t):
        return sp.Matrix([Xf - l_f2 * c(al1 - t), Yf - l_f2 * si(al1 - t)])

    def toe(Xf, Yf, t):
        return sp.Matrix([Xf - l_f3 * c(al2 + t), Yf + l_f3 * si(al2 + t)])

    contacts = [heel(X7, Y7, t7), heel(X8, Y8, t8), toe(X7, Y7, t7), toe(X8, Y8, t8)]

    # Lagrangian.
    masses = [m_H, m_p, m_t, m_t, m_s, m_s, m_f, m_f]
    inertias = [I_H, I_p, I_t, I_t, I_s, I_s, I_f, I_f]
    J = pos.jacobian(s)                                   # (24, 10)
    vel = J * sd
    T = sum(m * (vel[i] ** 2 + vel[8 + i] ** 2) / 2 + I * vel[16 + i] ** 2 / 2
            for i, (m, I) in enumerate(zip(masses, inertias)))
    V = sum(m * g * y for m, y in zip(masses, ys))
    dT_dsd = sp.Matrix([sp.diff(T, v) for v in sd])
    M = dT_dsd.jacobian(sd)                              # (10, 10), the Hessian in sd
    h = dT_dsd.jacobian(s) * sd - sp.Matrix([sp.diff(T - V, q) for q in s])
    # Second derivative of the chain: pos'' = J s'' + (d(J s')/ds) s'.
    acc = J * sdd + vel.jacobian(s) * sd
    Jc = [pt.jacobian(s) for pt in contacts]

    args = (s, sd, sp.Matrix(par))
    args_acc = (s, sd, sdd, sp.Matrix(par))
    lam = functools.partial(sp.lambdify, modules="numpy", cse=True)
    f_M, f_h = lam(args, M), lam(args, h)
    f_pos, f_vel, f_acc = lam(args, pos), lam(args, vel), lam(args_acc, acc)
    f_c = lam(args, sp.Matrix.vstack(*[pt.T for pt in contacts]))
    f_Jc = [lam(args, Jk) for Jk in Jc]

    def col(a):
        return np.asarray(a, dtype=float).reshape(-1)

    return {
        "M": lambda s_, sd_, p: np.asarray(f_M(s_, sd_, p), dtype=float),
        "h": lambda s_, sd_, p: col(f_h(s_, sd_, p)),
        "pos": lambda s_, sd_, p: col(f_pos(s_, sd_, p)),
        "vel": lambda s_, sd_, p: col(f_vel(s_, sd_, p)),
        "acc": lambda s_, sd_, sdd_, p: col(f_acc(s_, sd_, sdd_, p)),
        "contacts": lambda s_, sd_, p: np.asarray(f_c(s_, sd_, p), dtype=float),
        "Jc": lambda s_, sd_, p: np.stack([np.asarray(f(s_, sd_, p), dtype=float)
                                            for f in f_Jc]),
    }


def param_vector(body) -> np.ndarray:
    return np.array([float(getattr(body, n)) for n in PARAM_NAMES])


def lagrange_accelerations(model, s, sd, p, F_g, T_joint):
    """Solve M s'' = Q_gen - h, with Q_gen the virtual work of the joint torques
    T_joint (7,) (via :data:`TORQUE_TABLE_EQ10`) and ground forces F_g (4, 2)."""
    Q = np.zeros(10)
    Q[2:] += TORQUE_TABLE_EQ10 @ T_joint               # torque tau_i does work tau_i dtheta_i
    Jc = model["Jc"](s, sd, p)                          # (4, 2, 10)
    Q += np.einsum("kai,ka->i", Jc, F_g)               # sum_k (dr_k/ds)^T F_k
    return np.linalg.solve(model["M"](s, sd, p), Q - model["h"](s, sd, p))


# -- eq. 10 and eq. 14 as printed --------------------------------------------------

def eq10_residual(q, qdd, F, F_g, T_p, T_a, body):
    """The 24 equations of eq. 10 as printed, lhs - rhs, and a scale per row
    (1 + the sum of the absolute values of its terms).

    F = (F_x1..F_x7, F_y1..F_y7); F_g (4, 2) rows F_g1..F_g4; paper indices 1-based."""
    b = body
    th = lambda i: q[16 + i - 1]                                    # noqa: E731
    xdd = lambda i: qdd[i - 1]                                      # noqa: E731
    ydd = lambda i: qdd[8 + i - 1]                                  # noqa: E731
    thdd = lambda i: qdd[16 + i - 1]                                # noqa: E731
    Fx = lambda j: F[j - 1]                                         # noqa: E731
    Fy = lambda j: F[7 + j - 1]                                     # noqa: E731
    Fgx = lambda k: F_g[k - 1, 0]                                   # noqa: E731
    Fgy = lambda k: F_g[k - 1, 1]                                   # noqa: E731
    Tp = lambda j: T_p[j - 1]                                       # noqa: E731
    Ta = lambda j: T_a[j - 1]                                       # noqa: E731
    sin, cos = np.sin, np.cos
    m_H, m_p, m_t, m_s, m_f = b.m_H, b.m_p, b.m_t, b.m_s, b.m_f
    I_H, I_p, I_t, I_s, I_f = b.I_H, b.I_p, b.I_t, b.I_s, b.I_f
    l_H2, l_p, l_t, l_s = b.l_H2, b.l_p, b.l_t, b.l_s
    l_f1, l_f2, l_f3, a1, a2, g = b.l_f1, b.l_f2, b.l_f3, b.alpha1, b.alpha2, b.g

    rows = [  # (lhs, [rhs terms]) in the printed order
        (m_H * xdd(1), [Fx(1)]),
        (m_H * ydd(1), [Fy(1), -m_H * g]),
        (I_H * thdd(1), [-Fx(1) * l_H2 * sin(th(1)), -Fy(1) * l_H2 * cos(th(1)),
                         -Tp(1), -Ta(1)]),
        (m_p * xdd(2), [-Fx(1), Fx(2), Fx(3)]),
        (m_p * ydd(2), [-Fy(1), Fy(2), Fy(3), -m_p * g]),
        (I_p * thdd(2), [-Fx(1) * l_p * sin(th(2)), -Fy(1) * l_p * cos(th(2)),
                         -Fx(2) * l_p * sin(th(2)), -Fy(2) * l_p * cos(th(2)),
                         -Fx(3) * l_p * sin(th(2)), -Fy(3) * l_p * cos(th(2)),
                         Tp(1), -Tp(2), -Tp(3), Ta(1), -Ta(2), -Ta(3)]),
        (m_t * xdd(3), [-Fx(2), Fx(4)]),
        (m_t * ydd(3), [-Fy(2), Fy(4), -m_t * g]),
        (I_t * thdd(3), [-Fx(2) * l_t * sin(th(3)), -Fy(2) * l_t * cos(th(3)),
                         -Fx(4) * l_t * sin(th(3)), -Fy(4) * l_t * cos(th(3)),
                         Tp(2), Tp(4), Ta(2), Ta(4)]),
        (m_t * xdd(4), [-Fx(3), Fx(5)]),
        (m_t * ydd(4), [-Fy(3), Fy(5), -m_t * g]),
        (I_t * thdd(4), [-Fx(3) * l_t * sin(th(4)), -Fy(3) * l_t * cos(th(4)),
                         -Fx(5) * l_t * sin(th(4)), -Fy(5) * l_t * cos(th(4)),
                         Tp(3), Tp(5), Ta(3), Ta(5)]),
        (m_s * xdd(5), [-Fx(4), Fx(6)]),
        (m_s * ydd(5), [-Fy(4), Fy(6), -m_s * g]),
        (I_s * thdd(5), [-Fx(4) * l_s * sin(th(5)), -Fy(4) * l_s * cos(th(5)),
                         -Fx(6) * l_s * sin(th(5)), -Fy(6) * l_s * cos(th(5)),
                         -Tp(4), -Tp(6), -Ta(4), -Ta(6)]),
        (m_s * xdd(6), [-Fx(5), Fx(7)]),
        (m_s * ydd(6), [-Fy(5), Fy(7), -m_s * g]),
        (I_s * thdd(6), [-Fx(5) * l_s * sin(th(6)), -Fy(5) * l_s * cos(th(6)),
                         -Fx(7) * l_s * sin(th(6)), -Fy(7) * l_s * cos(th(6)),
                         -Tp(5), -Tp(7), -Ta(5), -Ta(7)]),
        (m_f * xdd(7), [-Fx(6), Fgx(1), Fgx(3)]),
        (m_f * ydd(7), [-Fy(6), Fgy(1), Fgy(3), -m_f * g]),
        (I_f * thdd(7), [-Fx(6) * l_f1 * sin(th(7)), -Fy(6) * l_f1 * cos(th(7)),
                         -Fgx(1) * l_f2 * sin(a1 - th(7)), Fgy(1) * l_f2 * cos(a1 - th(7)),
                         Fgx(3) * l_f3 * sin(th(7) + a2), Fgy(3) * l_f3 * cos(th(7) + a2),
                         Tp(6), Ta(6)]),
        (m_f * xdd(8), [-Fx(7), Fgx(2), Fgx(4)]),
        (m_f * ydd(8), [-Fy(7), Fgy(2), Fgy(4), -m_f * g]),
        (I_f * thdd(8), [-Fx(7) * l_f1 * sin(th(8)), -Fy(7) * l_f1 * cos(th(8)),
                         -Fgx(2) * l_f2 * sin(a1 - th(8)), Fgy(2) * l_f2 * cos(a1 - th(8)),
                         Fgx(4) * l_f3 * sin(th(8) + a2), Fgy(4) * l_f3 * cos(th(8) + a2),
                         Tp(7), Ta(7)]),
    ]
    # Printed order is segment by segment (x, y, theta); map to q's layout.
    res = np.zeros(24)
    scale = np.zeros(24)
    for n, (lhs, terms) in enumerate(rows):
        seg, kind = divmod(n, 3)
        k = 8 * kind + seg
        res[k] = lhs - sum(terms)
        scale[k] = 1.0 + abs(lhs) + sum(abs(t) for t in terms)
    return res, scale


def phi_eq14(q, body):
    """The coefficient matrix of the left-hand sides of eq. 14 as printed, (14, 24),
    rows ordered (x rows of joints 1..7, then y rows), as F in eq. 1."""
    b = body
    th = q[16:24]
    ls = {1: b.l_H2, 2: b.l_p, 3: b.l_t, 4: b.l_t, 5: b.l_s, 6: b.l_s, 7: b.l_f1, 8: b.l_f1}
    pairs = [(1, 2), (2, 3), (2, 4), (3, 5), (4, 6), (5, 7), (6, 8)]   # eq. 14's (a, b)
    P = np.zeros((14, 24))
    for j, (a, bb) in enumerate(pairs):
        # x_a'' - x_b'' - l_a sin th_a th_a'' - l_b sin th_b th_b''
        P[j, a - 1], P[j, bb - 1] = 1.0, -1.0
        P[j, 16 + a - 1] = -ls[a] * np.sin(th[a - 1])
        P[j, 16 + bb - 1] = -ls[bb] * np.sin(th[bb - 1])
        # y_a'' - y_b'' - l_a cos th_a th_a'' - l_b cos th_b th_b''
        P[7 + j, 8 + a - 1], P[7 + j, 8 + bb - 1] = 1.0, -1.0
        P[7 + j, 16 + a - 1] = -ls[a] * np.cos(th[a - 1])
        P[7 + j, 16 + bb - 1] = -ls[bb] * np.cos(th[bb - 1])
    return P


# -- random cases -------------------------------------------------------------------

@pytest.fixture(scope="module")
def setup():
    cfg = paper_config()
    eng = ReferenceEngine(cfg)
    return cfg, eng, lagrange_model(), param_vector(cfg.body)


def random_cases(n=N_STATES, seed=SEED):
    """Seeded states near list K's posture, with random rates, torques and ground forces."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        s = np.concatenate([LIST_K_PELVIS + rng.uniform(-0.3, 0.3, 2),
                            LIST_K_THETA + rng.uniform(-0.3, 0.3, 8)])
        sd = np.concatenate([rng.uniform(-2.0, 2.0, 2), rng.uniform(-5.0, 5.0, 8)])
        T_a = rng.uniform(-100.0, 100.0, 7)
        T_p = rng.uniform(-100.0, 100.0, 7)
        F_g = rng.uniform(-500.0, 500.0, (4, 2))
        yield s, sd, T_p, T_a, F_g


def reference_solution(eng, model, p, s, sd, T_p, T_a, F_g):
    """State from the independent chain, Q from taga_mj.model.body.dynamics.generalized_forces
    (the reference engine's eq. 10 kernel), eq. 18."""
    q = model["pos"](s, sd, p)
    qd = model["vel"](s, sd, p)
    pos = model["contacts"](s, sd, p)
    # offsets of the heels and toes from their feet's centres, from the independent chain
    feet = np.array(B.CONTACT_FOOT)
    r = np.column_stack([pos[:, 0] - q[feet], pos[:, 1] - q[B.N_SEG + feet]])
    Q = np.empty(B.N_Q)
    generalized_forces(q, r, np.asarray(F_g, float), np.asarray(T_p, float), np.asarray(T_a, float), np.zeros(B.N_Q), eng.body_arrays, eng.use_gravity, Q)
    qdd, F = eng.solve(q, qd, Q)
    return q, qd, qdd, F


def test_chain_matches_body_module(setup):
    """Sanity: the independent chain places segments and contacts as
    taga_mj.model.body.segments does (so that the comparisons below are of the dynamics,
    not of a different layout)."""
    cfg, eng, model, p = setup
    worst = 0.0
    for s, sd, *_ in random_cases(32, seed=SEED + 1):
        q, qd = B.assemble(s[0], s[1], s[2:], sd[0], sd[1], sd[2:], geom=eng.geom)
        pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
        worst = max(worst, np.max(np.abs(q - model["pos"](s, sd, p))),
                    np.max(np.abs(qd - model["vel"](s, sd, p))),
                    np.max(np.abs(pos - model["contacts"](s, sd, p))))
        assert np.max(np.abs(B.constraint_violation(q, eng.geom))) < 1e-14
    assert worst < 1e-12


def test_eq18_matches_lagrange(setup):
    """Test 1: eq. 18's accelerations equal Lagrange's in the 10 generalised coordinates,
    and the other 14 equal the chain's second derivative."""
    cfg, eng, model, p = setup
    worst_gen = worst_dep = 0.0
    n = 0
    for s, sd, T_p, T_a, F_g in random_cases():
        q, qd, qdd, F = reference_solution(eng, model, p, s, sd, T_p, T_a, F_g)
        sdd = lagrange_accelerations(model, s, sd, p, F_g, T_p + T_a)
        ref_gen = qdd[GEN_IN_Q]
        err = np.abs(ref_gen - sdd) / (1.0 + np.abs(sdd))
        worst_gen = max(worst_gen, err.max())
        assert np.all(err <= RTOL), (n, ref_gen, sdd)
        # All 24: the chain's second derivative at the reference's own s''.
        acc = model["acc"](s, sd, ref_gen, p)
        err_dep = np.abs(qdd - acc) / (1.0 + np.abs(acc))
        worst_dep = max(worst_dep, err_dep.max())
        assert np.all(err_dep <= RTOL), (n, qdd, acc)
        n += 1
    assert n >= 200
    print(f"eq18 vs Lagrange: worst relative error {worst_gen:.2e} (generalised), "
          f"{worst_dep:.2e} (dependent coordinates), {n} states")


def test_constraint_forces_satisfy_printed_eq10(setup):
    """Test 2: eq. 18's F, with its accelerations, satisfies eq. 10 as printed, every row."""
    cfg, eng, model, p = setup
    worst = 0.0
    for s, sd, T_p, T_a, F_g in random_cases():
        q, qd, qdd, F = reference_solution(eng, model, p, s, sd, T_p, T_a, F_g)
        res, scale = eq10_residual(q, qdd, F, F_g, T_p, T_a, cfg.body)
        rel = np.abs(res) / scale
        worst = max(worst, rel.max())
        assert np.all(rel < RTOL), (np.argmax(rel), rel.max())
        # eq. 17 / 14 holds for these accelerations too (eta as printed).
        th, w2 = q[16:], qd[16:] ** 2
        b = cfg.body
        ls = np.array([b.l_H2, b.l_p, b.l_t, b.l_t, b.l_s, b.l_s, b.l_f1, b.l_f1])
        pairs = np.array([(0, 1), (1, 2), (1, 3), (2, 4), (3, 5), (4, 6), (5, 7)])
        ia, ib = pairs[:, 0], pairs[:, 1]
        eta = np.concatenate([ls[ia] * np.cos(th[ia]) * w2[ia] + ls[ib] * np.cos(th[ib]) * w2[ib],
                              -ls[ia] * np.sin(th[ia]) * w2[ia] - ls[ib] * np.sin(th[ib]) * w2[ib]])
        P = phi_eq14(q, b)
        assert np.allclose(P @ qdd, eta, rtol=0, atol=RTOL * (1 + np.abs(qdd).max()))
    print(f"eq10 as printed: worst relative residual {worst:.2e}")


def test_eq10_residual_detects_errors(setup):
    """The eq. 10 check can fail: a perturbed F or a flipped torque breaks it."""
    cfg, eng, model, p = setup
    s, sd, T_p, T_a, F_g = next(random_cases(1, seed=SEED + 2))
    q, qd, qdd, F = reference_solution(eng, model, p, s, sd, T_p, T_a, F_g)
    F2 = F.copy()
    F2[5] += 1e-3                                        # F_x6 (right ankle)
    res, scale = eq10_residual(q, qdd, F2, F_g, T_p, T_a, cfg.body)
    assert np.max(np.abs(res) / scale) > 1e-7
    T_a2 = T_a.copy()
    T_a2[3] = -T_a2[3]
    res, scale = eq10_residual(q, qdd, F, F_g, T_p, T_a2, cfg.body)
    assert np.max(np.abs(res) / scale) > 1e-3


def test_lagrange_detects_torque_errors(setup):
    """Test 1 can fail: a wrongly signed torque changes the Lagrange accelerations."""
    cfg, eng, model, p = setup
    s, sd, T_p, T_a, F_g = next(random_cases(1, seed=SEED + 3))
    q, qd, qdd, F = reference_solution(eng, model, p, s, sd, T_p, T_a, F_g)
    for j in range(7):
        T = T_p + T_a
        T[j] = -T[j]
        sdd = lagrange_accelerations(model, s, sd, p, F_g, T)
        assert np.max(np.abs(qdd[GEN_IN_Q] - sdd) / (1 + np.abs(sdd))) > 1e-3


def test_projection_eq19(setup):
    """Test 3: eq. 19 gives Phi qd = 0 (Phi of eq. 14 as printed), leaves consistent
    velocities alone, and is the kinetic-energy-orthogonal projection onto the
    velocities of the chain, J (J^T M J)^-1 J^T M qd, with J^T M J the Lagrange M."""
    cfg, eng, model, p = setup
    rng = np.random.default_rng(SEED + 4)
    m_diag = np.concatenate([eng.geom.mass, eng.geom.mass, eng.geom.inertia])
    worst_phi = worst_fix = worst_proj = 0.0
    for s, sd, *_ in random_cases(64, seed=SEED + 5):
        q, qd = model["pos"](s, sd, p), model["vel"](s, sd, p)
        P = phi_eq14(q, cfg.body)
        assert np.allclose(P, eng.constraints.phi(q[16:]), rtol=0, atol=1e-15)
        # Consistent velocities are unchanged.
        qd_same = eng.project(q, qd)
        worst_fix = max(worst_fix, np.max(np.abs(qd_same - qd)) / (1 + np.max(np.abs(qd))))
        assert np.allclose(qd_same, qd, rtol=0, atol=1e-12 * (1 + np.max(np.abs(qd))))
        # Inconsistent velocities are projected onto Phi qd = 0.
        bad = qd + rng.uniform(-1.0, 1.0, 24)
        assert np.max(np.abs(P @ bad)) > 1e-2
        qp = eng.project(q, bad)
        worst_phi = max(worst_phi, np.max(np.abs(P @ qp)) / (1 + np.max(np.abs(bad))))
        assert np.max(np.abs(P @ qp)) <= 1e-12 * (1 + np.max(np.abs(bad)))
        # ... and it is the M-orthogonal projection onto range(J).
        J = np.column_stack([model["vel"](s, e, p) for e in np.eye(10)])   # (24, 10)
        Mg = model["M"](s, sd, p)
        assert np.allclose(Mg, J.T @ (m_diag[:, None] * J), rtol=1e-12, atol=1e-12)
        expect = J @ np.linalg.solve(Mg, J.T @ (m_diag * bad))
        worst_proj = max(worst_proj, np.max(np.abs(qp - expect)) / (1 + np.max(np.abs(bad))))
        assert np.allclose(qp, expect, rtol=0, atol=1e-11 * (1 + np.max(np.abs(bad))))
        # Idempotent.
        assert np.allclose(eng.project(q, qp), qp, rtol=0, atol=1e-12 * (1 + np.max(np.abs(bad))))
    print(f"eq19: |Phi qd~| {worst_phi:.1e}, consistent moved {worst_fix:.1e}, "
          f"vs M-projection {worst_proj:.1e}")
