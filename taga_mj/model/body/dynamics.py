"""The Newton-Euler dynamics of the body, exactly as the paper's Appendix A-D: the
equations of the reference engine (:mod:`taga_mj.sim.engines.reference`).

State: the 24 inertial coordinates phi = (x, y, theta) of the 8 segments and
their rates (eq. 16), plus the controller's state, integrated together.

Equations (with M the diagonal of masses and inertias, eq. 1):

* eq. 16: ``phi'' = Omega F + Psi`` with ``Omega = M^-1 Phi^T`` (the columns of
  eq. 10 that multiply the 14 constraint forces F = (F_x1..7, F_y1..7)) and
  ``Psi = M^-1 (Q_ground + Q_gravity + C (T_p + T_a))`` (the remaining terms of
  eq. 10: ground forces and their moments, gravity, and joint torques through
  :data:`taga_mj.model.body.segments.JOINT_TORQUE_MAP`).
* eq. 17: ``Phi phi'' = eta``, the constraints of eq. 13 differentiated twice
  (eq. 14), from :class:`taga_mj.model.body.segments.ConstraintMatrices`.
* eq. 18: ``F = (Phi Omega)^-1 (eta - Phi Psi)`` and ``phi'' = Omega F + Psi``.
  The paper inverts ``Phi Omega`` by Gauss-Jordan elimination; here the system is
  solved by Gaussian elimination with partial pivoting (:func:`gauss_solve`): the
  same linear system, without forming the inverse.
* eq. 19: after every step the velocities are projected back onto the
  constraint subspace, ``phi' <- phi' - Omega (Phi Omega)^-1 Phi phi'``.

Every equation is a kernel (:mod:`taga_mj.jit`); the RK4 step itself is
:func:`taga_mj.sim.loop.step_reference`, the one loop's.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import segments as B
from .segments import N_JOINT, N_Q, N_SEG, BodyArrays, constraint_jacobian, constraint_rhs
from ...jit import inline_kernel, kernel

N_F = 2 * N_JOINT
#: C of eq. 10 (taga_mj.model.body.segments.JOINT_TORQUE_MAP) as a kernel constant.
_JTM = np.ascontiguousarray(B.JOINT_TORQUE_MAP)


class RefWork(NamedTuple):
    """Work arrays of eq. 16-19 (:func:`new_ref_work`): Phi (14, 24), PhiOm (14, 14),
    rhs, F, eta (14,), Q, Psi (24,); nz (14,) int, the elimination's list of a pivot
    row's non-zeros (:func:`gauss_solve`)."""

    Phi: np.ndarray
    PhiOm: np.ndarray
    rhs: np.ndarray
    F: np.ndarray
    eta: np.ndarray
    Q: np.ndarray
    Psi: np.ndarray
    nz: np.ndarray


def new_ref_work() -> RefWork:
    return RefWork(np.zeros((N_F, N_Q)), np.zeros((N_F, N_F)), np.zeros(N_F), np.zeros(N_F),
                   np.zeros(N_F), np.zeros(N_Q), np.zeros(N_Q), np.zeros(N_F, dtype=np.int64))


@kernel
def gauss_solve(A: np.ndarray, b: np.ndarray, x: np.ndarray, nz: np.ndarray) -> None:
    """Solve A x = b by Gaussian elimination with partial pivoting (A and b are
    overwritten; ``nz`` (n,) int is work space). The row operations skip the pivot
    row's zeros: subtracting f * 0 leaves every entry's value as it was, so the
    solution is the dense elimination's to the bit."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        if p != k:
            for j in range(k, n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        piv = A[k, k]
        n_nz = 0
        for j in range(k + 1, n):
            if A[k, j] != 0.0:
                nz[n_nz] = j
                n_nz += 1
        for i in range(k + 1, n):
            f = A[i, k] / piv
            if f != 0.0:
                for t in range(n_nz):
                    j = nz[t]
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            if A[i, j] != 0.0:
                s -= A[i, j] * x[j]
        x[i] = s / A[i, i]


@inline_kernel
def generalized_forces(q: np.ndarray, r: np.ndarray, F_g: np.ndarray, T_p: np.ndarray,
                       T_a: np.ndarray, Q_ext: np.ndarray, body: BodyArrays,
                       gravity: bool, Q: np.ndarray) -> None:
    """All terms of eq. 10 except the constraint forces, (24,), into ``Q``: gravity,
    the ground forces on the feet and their clockwise moments (``r`` the contact
    offsets from the feet's centres), C (T_p + T_a), and external forces Q_ext."""
    for i in range(N_Q):
        Q[i] = Q_ext[i]
    if gravity:
        for i in range(N_SEG):
            Q[N_SEG + i] -= body.mass[i] * body.g
    for k in range(4):
        seg = B.CONTACT_FOOT[k]
        Q[seg] += F_g[k, 0]
        Q[N_SEG + seg] += F_g[k, 1]
        Q[2 * N_SEG + seg] += B.clockwise_moment(r[k, 0], r[k, 1], F_g[k, 0], F_g[k, 1])
    for i in range(N_SEG):
        s = 0.0
        for j in range(N_JOINT):
            s += _JTM[i, j] * (T_p[j] + T_a[j])
        Q[2 * N_SEG + i] += s


@kernel
def phi_row_dot(Phi: np.ndarray, cols: np.ndarray, a: int, x: np.ndarray) -> float:
    """(Phi x)_a over row a's columns ``cols`` (BodyArrays.phi_cols,
    :func:`taga_mj.model.body.segments.phi_columns`), skipping zeros."""
    s = 0.0
    for t in range(4):
        i = cols[a, t]
        if Phi[a, i] != 0.0:
            s += Phi[a, i] * x[i]
    return s


@kernel
def phi_column_dot(Phi: np.ndarray, i: int, F: np.ndarray) -> float:
    """(Phi^T F)_i, skipping Phi's zeros."""
    s = 0.0
    for a in range(N_F):
        if Phi[a, i] != 0.0:
            s += Phi[a, i] * F[a]
    return s


@kernel
def phi_omega(Phi: np.ndarray, cols: np.ndarray, minv: np.ndarray, out: np.ndarray) -> None:
    """Phi Omega = Phi M^-1 Phi^T of eq. 18, (14, 14), into ``out``. Phi has four
    non-zeros per row (eq. 17; their columns ``cols``, BodyArrays.phi_cols); only those
    products are summed, in ascending column order as a dense sum that skips zeros
    would."""
    for a in range(N_F):
        for b in range(a, N_F):
            s = 0.0
            for t in range(4):
                i = cols[a, t]
                if Phi[a, i] != 0.0 and Phi[b, i] != 0.0:
                    s += Phi[a, i] * minv[i] * Phi[b, i]
            out[a, b] = s
            out[b, a] = s


@inline_kernel
def solve_eq18(q: np.ndarray, qd: np.ndarray, body: BodyArrays, ws: RefWork,
               qdd: np.ndarray) -> None:
    """Eq. 16-18 for the generalised forces in ws.Q: qdd (24,) = Omega F + Psi with
    F = (Phi Omega)^-1 (eta - Phi Psi), Omega = M^-1 Phi^T, Psi = M^-1 Q; F into ws.F."""
    th, dth = q[2 * N_SEG:], qd[2 * N_SEG:]
    constraint_jacobian(th, body.ja, body.jb, body.la, body.lb, ws.Phi)
    constraint_rhs(th, dth, body.ja, body.jb, body.la, body.lb, ws.eta)
    Phi, eta, cols = ws.Phi, ws.eta, body.phi_cols
    minv = body.minv
    for i in range(N_Q):
        ws.Psi[i] = minv[i] * ws.Q[i]
    for a in range(N_F):
        ws.rhs[a] = eta[a] - phi_row_dot(Phi, cols, a, ws.Psi)
    phi_omega(Phi, cols, minv, ws.PhiOm)
    gauss_solve(ws.PhiOm, ws.rhs, ws.F, ws.nz)
    for i in range(N_Q):
        qdd[i] = minv[i] * phi_column_dot(Phi, i, ws.F) + ws.Psi[i]


@inline_kernel
def accelerations(q: np.ndarray, qd: np.ndarray, r: np.ndarray, F_g: np.ndarray,
                  T_p: np.ndarray, T_a: np.ndarray, Q_ext: np.ndarray, body: BodyArrays,
                  gravity: bool, ws: RefWork, qdd: np.ndarray) -> None:
    """Eq. 10 and 16-18: the 24 accelerations (into ``qdd``) and the constraint forces
    (ws.F) under ground forces, joint torques, gravity and Q_ext."""
    generalized_forces(q, r, F_g, T_p, T_a, Q_ext, body, gravity, ws.Q)
    solve_eq18(q, qd, body, ws, qdd)


@inline_kernel
def project_velocities(q: np.ndarray, qd: np.ndarray, body: BodyArrays, ws: RefWork,
                       out: np.ndarray) -> None:
    """Eq. 19: out = qd - Omega (Phi Omega)^-1 Phi qd, the velocities projected onto the
    constraint subspace."""
    constraint_jacobian(q[2 * N_SEG:], body.ja, body.jb, body.la, body.lb, ws.Phi)
    Phi, cols = ws.Phi, body.phi_cols
    minv = body.minv
    for a in range(N_F):
        ws.rhs[a] = phi_row_dot(Phi, cols, a, qd)
    phi_omega(Phi, cols, minv, ws.PhiOm)
    gauss_solve(ws.PhiOm, ws.rhs, ws.F, ws.nz)
    for i in range(N_Q):
        out[i] = qd[i] - minv[i] * phi_column_dot(Phi, i, ws.F)
