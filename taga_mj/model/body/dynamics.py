"""The reference Newton-Euler engine, exactly as the paper's Appendix A-D.

State: the 24 inertial coordinates phi = (x, y, theta) of the 8 segments and
their rates (eq. 16), plus the controller's state, integrated together.

Equations (with M the diagonal of masses and inertias, eq. 1):

* eq. 16: ``phi'' = Omega F + Psi`` with ``Omega = M^-1 Phi^T`` (the columns of
  eq. 10 that multiply the 14 constraint forces F = (F_x1..7, F_y1..7)) and
  ``Psi = M^-1 (Q_ground + Q_gravity + C (T_p + T_a))`` (the remaining terms of
  eq. 10: ground forces and their moments, gravity, and joint torques through
  :data:`taga_mj.body.JOINT_TORQUE_MAP`).
* eq. 17: ``Phi phi'' = eta``, the constraints of eq. 13 differentiated twice
  (eq. 14), from :class:`taga_mj.body.ConstraintMatrices`.
* eq. 18: ``F = (Phi Omega)^-1 (eta - Phi Psi)`` and ``phi'' = Omega F + Psi``.
  The paper inverts ``Phi Omega`` by Gauss-Jordan elimination; here the system is
  solved by Gaussian elimination with partial pivoting (:func:`gauss_solve`): the
  same linear system, without forming the inverse.
* eq. 19: after every step the velocities are projected back onto the
  constraint subspace, ``phi' <- phi' - Omega (Phi Omega)^-1 Phi phi'``.

Every equation is a kernel (:mod:`taga_mj.jit`); the RK4 step itself is
:func:`taga_mj.loop.step_reference`, the one loop's.

Integration: **classical fourth-order Runge-Kutta** at ``sim.dt`` (0.25 ms) over
body and controller state together. The paper used the Runge-Kutta-Gill variant,
which has the same order and stage times and differs only in its coefficients'
rounding-error behaviour (it was designed to save memory); at this step the two
agree to far below the model's other uncertainties. Ground latches (eq. 11) are
held during a step and updated after it, with the projection.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import segments as B
from .segments import N_JOINT, N_Q, N_SEG, BodyArrays, constraint_jacobian, constraint_rhs
from .coords import Coordinates
from ...jit import inline_kernel, kernel
from ...config.params import Config

N_F = 2 * N_JOINT
#: C of eq. 10 (taga_mj.body.JOINT_TORQUE_MAP) as a kernel constant.
_JTM = np.ascontiguousarray(B.JOINT_TORQUE_MAP)


class RefWork(NamedTuple):
    """Work arrays of eq. 16-19 (:func:`new_ref_work`): Phi (14, 24), PhiOm (14, 14),
    rhs, F, eta (14,), Q, Psi (24,)."""

    Phi: np.ndarray
    PhiOm: np.ndarray
    rhs: np.ndarray
    F: np.ndarray
    eta: np.ndarray
    Q: np.ndarray
    Psi: np.ndarray


def new_ref_work() -> RefWork:
    return RefWork(np.zeros((N_F, N_Q)), np.zeros((N_F, N_F)), np.zeros(N_F), np.zeros(N_F),
                   np.zeros(N_F), np.zeros(N_Q), np.zeros(N_Q))


@kernel
def gauss_solve(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """Solve A x = b by Gaussian elimination with partial pivoting (A and b are
    overwritten)."""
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
        for i in range(k + 1, n):
            f = A[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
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
def phi_row_dot(Phi: np.ndarray, a: int, x: np.ndarray) -> float:
    """(Phi x)_a, skipping Phi's zeros (four non-zeros per row, eq. 17)."""
    s = 0.0
    for i in range(N_Q):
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
def phi_omega(Phi: np.ndarray, minv: np.ndarray, out: np.ndarray) -> None:
    """Phi Omega = Phi M^-1 Phi^T of eq. 18, (14, 14), into ``out``. Phi has four
    non-zeros per row (eq. 17); the zero products are skipped."""
    for a in range(N_F):
        for b in range(a, N_F):
            s = 0.0
            for i in range(N_Q):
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
    Phi, eta = ws.Phi, ws.eta
    minv = body.minv
    for i in range(N_Q):
        ws.Psi[i] = minv[i] * ws.Q[i]
    for a in range(N_F):
        ws.rhs[a] = eta[a] - phi_row_dot(Phi, a, ws.Psi)
    phi_omega(Phi, minv, ws.PhiOm)
    gauss_solve(ws.PhiOm, ws.rhs, ws.F)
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
    Phi = ws.Phi
    minv = body.minv
    for a in range(N_F):
        ws.rhs[a] = phi_row_dot(Phi, a, qd)
    phi_omega(Phi, minv, ws.PhiOm)
    gauss_solve(ws.PhiOm, ws.rhs, ws.F)
    for i in range(N_Q):
        out[i] = qd[i] - minv[i] * phi_column_dot(Phi, i, ws.F)


# -- the engine -----------------------------------------------------------------------

class ReferenceEngine:
    """Eq. 10-19 integrated by classical RK4 with velocity projection, in the one loop
    (:func:`taga_mj.loop.step_reference`).

    Args:
      cfg: the configuration (body, passive, ground, sim).
      gravity, ground, passive: switch the gravity, eq. 11 and eq. 12 terms
        (all on for the model; off for invariance tests).
      project: apply the velocity projection of eq. 19 after each step.
    """

    name = "reference"

    def __init__(self, cfg: Config, *, gravity: bool = True, ground: bool = True,
                 passive: bool = True, project: bool = True):
        from .ground import Terrain
        self.cfg = cfg
        self.geom = B.Geometry.from_params(cfg.body)
        self.constraints = B.ConstraintMatrices(self.geom)
        self.terrain = Terrain(cfg.ground)
        self.coords = Coordinates(cfg.body)   # to MuJoCo's minimal coordinates (analyses)
        self.dt = cfg.sim.dt
        self.use_gravity, self.use_ground, self.use_passive = gravity, ground, passive
        self.project_velocities = project
        self.body_arrays = self.geom.arrays()
        self._runners: dict = {}

    def kernel_model(self, ctrl_kind: int, n_c: int, torque: dict | None):
        from ...sim.engines import common as engine_model
        return engine_model.build(self, ctrl_kind, n_c, torque, scheme="reference")

    def after_run(self, st) -> None:
        pass

    def initial(self, controller, q: np.ndarray | None = None,
                qd: np.ndarray | None = None, t: float = 0.0):
        """The start state: list K's body (unless given), the controller's initial
        state, and latches for every point already below the ground."""
        from ...sim.engines import common as engine_model
        return engine_model.initial_state(self, controller, q, qd, t)

    def frame(self, q, qd, latch):
        """Contact kinematics, ground forces (eq. 11) and passive torques (eq. 12)."""
        from ...sim.engines import common as engine_model
        return engine_model.frame(self, q, qd, latch)

    def evaluate(self, t: float, q: np.ndarray, qd: np.ndarray, c: np.ndarray, latch,
                 controller) -> dict[str, np.ndarray]:
        """Everything at one instant, for analysis: ``qdd``, ``F`` (constraint
        forces, eq. 18), ``F_g``, ``T_p``, ``T_a``, ``dc``, ``pos``, ``vel``."""
        from ...sim.engines import common as engine_model
        return engine_model.evaluate(self, t, q, qd, c, latch, controller)

    def solve(self, q: np.ndarray, qd: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 18: accelerations (24,) and constraint forces F (14,) for external
        generalised forces Q."""
        ws = new_ref_work()
        ws.Q[:] = Q
        qdd = np.empty(N_Q)
        solve_eq18(np.asarray(q, float), np.asarray(qd, float), self.body_arrays, ws, qdd)
        return qdd, ws.F.copy()

    def project(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Eq. 19: velocity projection onto the constraint subspace."""
        out = np.empty(N_Q)
        project_velocities(np.asarray(q, float), np.asarray(qd, float), self.body_arrays,
                           new_ref_work(), out)
        return out

    def step(self, st, controller):
        """Advance ``st`` by one step (in place; returns it), through the one loop."""
        from ...sim.engines import common as engine_model
        return engine_model.step(self, st, controller)
