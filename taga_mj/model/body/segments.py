"""The body: segment layout, conventions and kinematics (eq. 10, 13, 14, 20, 21).

Every convention of the model is written here once.

Segments (paper index i = 1..8, Python index i - 1)::

    0 hat      HAT (head, arms, trunk)     4 shank_r  right shank
    1 pelvis                               5 shank_l  left shank
    2 thigh_r  right thigh                 6 foot_r   right foot
    3 thigh_l  left thigh                  7 foot_l   left foot

Sides (reading sides): segments 3, 5, 7 are the right limb, with heel force F_g1 and
toe force F_g3; segments 4, 6, 8 and F_g2, F_g4 the left.

Angles (reading angles): theta_i is an *inertial* angle measured clockwise from the
forward horizontal (x forward, y up). A segment's axis, from its proximal
(upper) to its distal (lower) end, is ``u(theta) = (cos theta, -sin theta)``;
theta = pi/2 is vertical and theta < pi/2 puts the distal end forward. For the
HAT the axis runs from the head down to the trunk joint, so theta_1 > pi/2 leans
the trunk forward. Positive torques are clockwise (they increase theta).

Joints (eq. 13): joint j joins an upper segment ``a`` and a lower segment ``b``
at the point ``c_a + l_a u(theta_a) = c_b - l_b u(theta_b)``::

    j  name     a       l_a    b        l_b
    1  trunk    hat     l_H2   pelvis   l_p
    2  hip_r    pelvis  l_p    thigh_r  l_t
    3  hip_l    pelvis  l_p    thigh_l  l_t
    4  knee_r   thigh_r l_t    shank_r  l_s
    5  knee_l   thigh_l l_t    shank_l  l_s
    6  ankle_r  shank_r l_s    foot_r   l_f1
    7  ankle_l  shank_l l_s    foot_l   l_f1

The constraint force F_j = (F_xj, F_yj) acts on ``a`` and -F_j on ``b`` (eq. 10).
Joint torques T_j (passive T_pj and active T_aj) act on the segments as in
eq. 10 through :data:`JOINT_TORQUE_MAP`; positive joint torque is *extensor*
(trunk: erector spinae; hip: gluteus; knee: vastus; ankle: soleus).

Foot triangle (reading foot_triangle, from the moment arms of eq. 10), with centre c and
angle theta::

    ankle = c + l_f1 (-cos theta,              sin theta)
    heel  = c + l_f2 (-cos(alpha1 - theta),   -sin(alpha1 - theta))
    toe   = c + l_f3 (-cos(alpha2 + theta),    sin(alpha2 + theta))

State layout (engine-neutral, the paper's inertial coordinates, eq. 16):
``q = (x_1..x_8, y_1..y_8, theta_1..theta_8)`` of shape (24,), and its rate
``qd`` of the same shape; the slices :data:`X`, :data:`Y`, :data:`TH` name the parts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ...jit import inline_kernel, kernel
from ...config.params import BodyParams, Config

SEGMENTS: tuple[str, ...] = (
    "hat", "pelvis", "thigh_r", "thigh_l", "shank_r", "shank_l", "foot_r", "foot_l")
JOINTS: tuple[str, ...] = ("trunk", "hip_r", "hip_l", "knee_r", "knee_l", "ankle_r", "ankle_l")
CONTACTS: tuple[str, ...] = ("heel_r", "heel_l", "toe_r", "toe_l")  # F_g1 .. F_g4 (reading sides)

HAT, PELVIS, THIGH_R, THIGH_L, SHANK_R, SHANK_L, FOOT_R, FOOT_L = range(8)
N_SEG = 8
N_JOINT = 7
N_Q = 3 * N_SEG
X = slice(0, N_SEG)
Y = slice(N_SEG, 2 * N_SEG)
TH = slice(2 * N_SEG, 3 * N_SEG)

# Joint j = (upper segment a, its half-length symbol, lower segment b, its symbol), eq. 13.
JOINT_SEGMENTS: tuple[tuple[int, str, int, str], ...] = (
    (HAT, "l_H2", PELVIS, "l_p"),
    (PELVIS, "l_p", THIGH_R, "l_t"),
    (PELVIS, "l_p", THIGH_L, "l_t"),
    (THIGH_R, "l_t", SHANK_R, "l_s"),
    (THIGH_L, "l_t", SHANK_L, "l_s"),
    (SHANK_R, "l_s", FOOT_R, "l_f1"),
    (SHANK_L, "l_s", FOOT_L, "l_f1"),
)

# Foot segment of each contact point (reading sides) and whether it is a heel.
CONTACT_FOOT: tuple[int, ...] = (FOOT_R, FOOT_L, FOOT_R, FOOT_L)
CONTACT_IS_HEEL: tuple[bool, ...] = (True, True, False, False)

#: C_p = C_a of eq. 1: the clockwise torque on segment i (row) from joint torque j
#: (column), read off eq. 10.
JOINT_TORQUE_MAP = np.array([
    # T1  T2  T3  T4  T5  T6  T7
    [-1,  0,  0,  0,  0,  0,  0],   # HAT
    [+1, -1, -1,  0,  0,  0,  0],   # pelvis
    [0,  +1,  0, +1,  0,  0,  0],   # right thigh
    [0,   0, +1,  0, +1,  0,  0],   # left thigh
    [0,   0,  0, -1,  0, -1,  0],   # right shank
    [0,   0,  0,  0, -1,  0, -1],   # left shank
    [0,   0,  0,  0,  0, +1,  0],   # right foot
    [0,   0,  0,  0,  0,  0, +1],   # left foot
], dtype=float)


@dataclass(frozen=True, eq=False)
class Geometry:
    """Arrays derived from :class:`BodyParams` for the kinematics and dynamics.

    Attributes:
      mass: (8,) segment masses [kg].
      inertia: (8,) moments of inertia about the centres of mass [kg m^2].
      m_diag: (24,) the diagonal of M and I of eq. 1, in the layout of q.
      ja, jb: (7,) upper and lower segment of each joint.
      la, lb: (7,) the half-lengths from each segment's centre to the joint.
    """

    body: BodyParams
    mass: np.ndarray
    inertia: np.ndarray
    m_diag: np.ndarray
    ja: np.ndarray
    jb: np.ndarray
    la: np.ndarray
    lb: np.ndarray

    @classmethod
    def from_params(cls, body: BodyParams) -> "Geometry":
        mass = np.array([body.m_H, body.m_p, body.m_t, body.m_t, body.m_s, body.m_s,
                         body.m_f, body.m_f])
        inertia = np.array([body.I_H, body.I_p, body.I_t, body.I_t, body.I_s, body.I_s,
                            body.I_f, body.I_f])
        ja = np.array([j[0] for j in JOINT_SEGMENTS])
        jb = np.array([j[2] for j in JOINT_SEGMENTS])
        la = np.array([getattr(body, j[1]) for j in JOINT_SEGMENTS])
        lb = np.array([getattr(body, j[3]) for j in JOINT_SEGMENTS])
        for a in (mass, inertia, ja, jb, la, lb):
            a.setflags(write=False)
        m_diag = np.concatenate([mass, mass, inertia])
        m_diag.setflags(write=False)
        return cls(body, mass, inertia, m_diag, ja, jb, la, lb)

    @property
    def total_mass(self) -> float:
        return float(self.mass.sum())

    def arrays(self) -> "BodyArrays":
        """The geometry as the kernels take it."""
        b = self.body
        ja, jb = self.ja.astype(np.int64), self.jb.astype(np.int64)
        return BodyArrays(self.mass.copy(), 1.0 / self.m_diag, ja, jb, self.la.copy(),
                          self.lb.copy(), foot_params(b), float(b.g), phi_columns(ja, jb))


class BodyArrays(NamedTuple):
    """:class:`Geometry` as plain arrays for the kernels (built once per configuration).

    mass (8,); minv (24,) the inverse of eq. 1's diagonal M; ja, jb (7,) int; la, lb
    (7,); foot (5,) = (l_f1, l_f2, l_f3, alpha1, alpha2); g [m/s^2]; phi_cols (14, 4)
    int, the columns of each row of eq. 17's Phi that can be non-zero (:func:`phi_columns`).
    """

    mass: np.ndarray
    minv: np.ndarray
    ja: np.ndarray
    jb: np.ndarray
    la: np.ndarray
    lb: np.ndarray
    foot: np.ndarray
    g: float
    phi_cols: np.ndarray


def foot_params(body: BodyParams) -> np.ndarray:
    """(l_f1, l_f2, l_f3, alpha1, alpha2): the foot triangle (reading foot_triangle) as an array."""
    return np.array([body.l_f1, body.l_f2, body.l_f3, body.alpha1, body.alpha2])


def axis(theta: np.ndarray | float) -> np.ndarray:
    """Segment axis u(theta) = (cos theta, -sin theta), proximal to distal (reading angles)."""
    return np.stack([np.cos(theta), -np.sin(theta)], axis=-1)


# -- eq. 13, 14, 17: kinematic constraints --------------------------------------

def joint_points(q: np.ndarray, geom: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's position as seen from its upper and its lower segment, eq. 13.

    Returns (from_a, from_b), each (7, 2); they are equal when the constraints hold.
    """
    x, y, th = q[X], q[Y], q[TH]
    c = np.stack([x, y], axis=-1)
    ua, ub = axis(th[geom.ja]), axis(th[geom.jb])
    return c[geom.ja] + geom.la[:, None] * ua, c[geom.jb] - geom.lb[:, None] * ub


def constraint_violation(q: np.ndarray, geom: Geometry) -> np.ndarray:
    """Residual of eq. 13 at each joint, (7, 2) [m]."""
    pa, pb = joint_points(q, geom)
    return pa - pb


@kernel
def constraint_jacobian(theta: np.ndarray, ja: np.ndarray, jb: np.ndarray, la: np.ndarray,
                        lb: np.ndarray, Phi: np.ndarray) -> None:
    """Phi(phi) of eq. 17, (14, 24), written into ``Phi``: eq. 13 differentiated.

    Rows are ordered as F = (F_x1..F_x7, F_y1..F_y7) of eq. 1, so that the
    constraint forces enter eq. 10 through Phi^T: Omega = M^-1 Phi^T (eq. 16).
    Row j (x): x_a - x_b - l_a sin(th_a) th_a' - l_b sin(th_b) th_b' ;
    row 7 + j (y): y_a - y_b - l_a cos(th_a) th_a' - l_b cos(th_b) th_b'.
    """
    n = ja.shape[0]
    Phi[:, :] = 0.0
    for j in range(n):
        a, b = ja[j], jb[j]
        Phi[j, a] = 1.0
        Phi[j, b] = -1.0
        Phi[n + j, N_SEG + a] = 1.0
        Phi[n + j, N_SEG + b] = -1.0
        Phi[j, 2 * N_SEG + a] = -la[j] * np.sin(theta[a])
        Phi[j, 2 * N_SEG + b] = -lb[j] * np.sin(theta[b])
        Phi[n + j, 2 * N_SEG + a] = -la[j] * np.cos(theta[a])
        Phi[n + j, 2 * N_SEG + b] = -lb[j] * np.cos(theta[b])


def phi_columns(ja: np.ndarray, jb: np.ndarray) -> np.ndarray:
    """The columns of each row of Phi (eq. 17) that :func:`constraint_jacobian` can make
    non-zero, ascending, (14, 4) int: row j (x) x_a, x_b, theta_a, theta_b of joint j's
    segments a, b; row 7 + j (y) y_a, y_b, theta_a, theta_b. Fixed by the body's tree,
    so built once per configuration (:meth:`Geometry.arrays`)."""
    n = len(ja)
    lo, hi = np.minimum(ja, jb), np.maximum(ja, jb)
    cols = np.empty((2 * n, 4), dtype=np.int64)
    cols[:n, 0], cols[:n, 1] = lo, hi
    cols[n:, 0], cols[n:, 1] = N_SEG + lo, N_SEG + hi
    cols[:, 2], cols[:, 3] = 2 * N_SEG + np.tile(lo, 2), 2 * N_SEG + np.tile(hi, 2)
    return cols


@kernel
def constraint_rhs(theta: np.ndarray, dtheta: np.ndarray, ja: np.ndarray, jb: np.ndarray,
                   la: np.ndarray, lb: np.ndarray, eta: np.ndarray) -> None:
    """eta(phi, phidot) of eq. 17 (the right-hand sides of eq. 14), (14,), into ``eta``."""
    n = ja.shape[0]
    for j in range(n):
        a, b = ja[j], jb[j]
        wa, wb = dtheta[a] * dtheta[a], dtheta[b] * dtheta[b]
        eta[j] = la[j] * np.cos(theta[a]) * wa + lb[j] * np.cos(theta[b]) * wb
        eta[n + j] = -la[j] * np.sin(theta[a]) * wa - lb[j] * np.sin(theta[b]) * wb


class ConstraintMatrices:
    """Phi and eta of eq. 17 (:func:`constraint_jacobian`, :func:`constraint_rhs`)."""

    def __init__(self, geom: Geometry):
        self.geom = geom
        self._k = geom.arrays()

    def phi(self, theta: np.ndarray) -> np.ndarray:
        """Phi(phi) of eq. 17, (14, 24)."""
        k = self._k
        Phi = np.empty((2 * N_JOINT, N_Q))
        constraint_jacobian(np.asarray(theta, float), k.ja, k.jb, k.la, k.lb, Phi)
        return Phi

    def eta(self, theta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
        """eta(phi, phidot) of eq. 17 (right-hand sides of eq. 14), (14,)."""
        k = self._k
        eta = np.empty(2 * N_JOINT)
        constraint_rhs(np.asarray(theta, float), np.asarray(dtheta, float), k.ja, k.jb,
                       k.la, k.lb, eta)
        return eta


# -- the foot and its contact points (reading foot_triangle) ----------------------------------

@inline_kernel
def foot_triangle(theta: float, fp: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Ankle, heel and toe relative to the foot's centre of mass at foot angle theta
    (reading foot_triangle), as (ankle_x, ankle_y, heel_x, heel_y, toe_x, toe_y); ``fp`` is
    :func:`foot_params`."""
    l_f1, l_f2, l_f3, alpha1, alpha2 = fp
    a1 = alpha1 - theta
    a2 = alpha2 + theta
    return (-l_f1 * np.cos(theta), l_f1 * np.sin(theta),
            -l_f2 * np.cos(a1), -l_f2 * np.sin(a1),
            -l_f3 * np.cos(a2), l_f3 * np.sin(a2))


def foot_offsets(theta_f: np.ndarray | float, body: BodyParams) -> dict[str, np.ndarray]:
    """Ankle, heel and toe relative to the foot's centre of mass (:func:`foot_triangle`).

    Returns a dict of arrays of shape ``theta_f.shape + (2,)``.
    """
    th = np.asarray(theta_f, dtype=float)
    fp = foot_params(body)
    pts = np.array([foot_triangle(t, fp) for t in th.ravel().tolist()]).reshape(th.shape + (3, 2))
    return {"ankle": pts[..., 0, :], "heel": pts[..., 1, :], "toe": pts[..., 2, :]}


@inline_kernel
def point_velocity(dcx: float, dcy: float, dtheta: float, rx: float, ry: float
                   ) -> tuple[float, float]:
    """Velocity of a point at offset r from a centre moving at dc, with the segment
    turning at dtheta clockwise: v = dc + dtheta (r_y, -r_x)."""
    return dcx + dtheta * ry, dcy - dtheta * rx


@inline_kernel
def clockwise_moment(rx: float, ry: float, Fx: float, Fy: float) -> float:
    """Clockwise moment of a force F applied at offset r: r_y F_x - r_x F_y (eq. 10)."""
    return ry * Fx - rx * Fy


#: Per foot (right, left): its segment and the indices in CONTACTS of its heel and toe.
_FOOT_POINTS = tuple((f, CONTACTS.index(f"heel_{side}"), CONTACTS.index(f"toe_{side}"))
                     for f, side in ((FOOT_R, "r"), (FOOT_L, "l")))


@kernel
def contact_points(q: np.ndarray, qd: np.ndarray, fp: np.ndarray, pos: np.ndarray,
                   vel: np.ndarray, r: np.ndarray) -> None:
    """Positions, velocities and offsets from their foot's centre of the heels and toes,
    each (4, 2), order :data:`CONTACTS`, written into ``pos``, ``vel``, ``r``."""
    for f in range(2):
        seg, heel, toe = _FOOT_POINTS[f]
        th = q[2 * N_SEG + seg]
        _, _, hx, hy, tx, ty = foot_triangle(th, fp)
        for k, rx, ry in ((heel, hx, hy), (toe, tx, ty)):
            r[k, 0], r[k, 1] = rx, ry
            pos[k, 0] = q[seg] + rx
            pos[k, 1] = q[N_SEG + seg] + ry
            vel[k, 0], vel[k, 1] = point_velocity(qd[seg], qd[N_SEG + seg], qd[2 * N_SEG + seg],
                                                  rx, ry)


def contact_kinematics(q: np.ndarray, qd: np.ndarray, body: BodyParams
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, velocities and offsets of heels and toes, each (4, 2), order
    :data:`CONTACTS` (:func:`contact_points`)."""
    pos, vel, r = np.empty((4, 2)), np.empty((4, 2)), np.empty((4, 2))
    contact_points(np.asarray(q, float), np.asarray(qd, float), foot_params(body), pos, vel, r)
    return pos, vel, r


# -- whole-body quantities -----------------------------------------------------

@inline_kernel
def cog(q: np.ndarray, mass: np.ndarray) -> tuple[float, float]:
    """COG (x_cg, y_cg), eq. 20: sum m_i (x_i, y_i) / sum m_i. Also gives its
    velocity (eq. 21) when passed qd."""
    total = 0.0
    mx = 0.0
    my = 0.0
    for i in range(N_SEG):
        total += mass[i]
        mx += mass[i] * q[i]
        my += mass[i] * q[N_SEG + i]
    return mx / total, my / total


def center_of_gravity(q: np.ndarray, geom: Geometry) -> np.ndarray:
    """COG (x_cg, y_cg), eq. 20 (:func:`cog`), as an array."""
    return np.array(cog(np.asarray(q, float), geom.mass))


def kinetic_energy(qd: np.ndarray, geom: Geometry) -> float:
    """sum of m v^2 / 2 + I thetadot^2 / 2 over the segments [J]."""
    return 0.5 * float(geom.m_diag @ (qd * qd))


def potential_energy(q: np.ndarray, geom: Geometry) -> float:
    """Gravitational potential sum of m g y [J]."""
    return float(geom.body.g * (geom.mass @ q[Y]))


# -- assembling a state from the pelvis and the angles (eq. 13) ------------------

def chain_links(geom: Geometry) -> tuple[tuple[int, int, tuple[tuple[int, float],
                                                                 tuple[int, float]]], ...]:
    """Eq. 13 walked out from the pelvis, one joint at a time: (segment, the segment it
    hangs from, ((s1, k1), (s2, k2))) with c_segment = c_from + k1 u(theta_s1) +
    k2 u(theta_s2). The trunk joint places the HAT above the pelvis (k = -l_p, -l_H2),
    each limb joint its lower segment below the upper one (k = +l_a, +l_b). Every
    segment's place follows from one already placed, in this order (:func:`assemble`,
    :func:`taga_mj.model.body.coords._length_matrix`)."""
    out = []
    for j, (a, _, b, _) in enumerate(JOINT_SEGMENTS):
        la, lb = float(geom.la[j]), float(geom.lb[j])
        if b == PELVIS:      # the trunk joint: the HAT above the pelvis
            out.append((a, b, ((b, -lb), (a, -la))))
        else:                # the limbs: b below a
            out.append((b, a, ((a, la), (b, lb))))
    return tuple(out)


def assemble(x2: float, y2: float, theta: np.ndarray, dx2: float = 0.0, dy2: float = 0.0,
             dtheta: np.ndarray | None = None, *, geom: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities of all segments from the pelvis and the 8 angles.

    The segments other than the pelvis are placed by the constraints of eq. 13 and
    their velocities by the constraints' derivative, so the result satisfies
    eq. 13 and Phi qd = 0 exactly (to rounding).

    Returns (q, qd), each (24,).
    """
    theta = np.asarray(theta, dtype=float)
    dtheta = np.zeros(N_SEG) if dtheta is None else np.asarray(dtheta, dtype=float)
    u = axis(theta)                                       # (8, 2)
    du = dtheta[:, None] * np.stack([-np.sin(theta), -np.cos(theta)], axis=-1)
    c = np.zeros((N_SEG, 2))
    dc = np.zeros((N_SEG, 2))
    c[PELVIS] = (x2, y2)
    dc[PELVIS] = (dx2, dy2)
    for t, src, ((s1, k1), (s2, k2)) in chain_links(geom):
        c[t] = c[src] + k1 * u[s1] + k2 * u[s2]
        dc[t] = dc[src] + k1 * du[s1] + k2 * du[s2]
    q = np.concatenate([c[:, 0], c[:, 1], theta])
    qd = np.concatenate([dc[:, 0], dc[:, 1], dtheta])
    return q, qd


def initial_state(cfg: Config, geom: Geometry | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The body state of list K: pelvis and angles as given, the rest from eq. 13."""
    ic = cfg.initial
    geom = geom or Geometry.from_params(cfg.body)
    return assemble(ic.x2, ic.y2, np.array(ic.theta), ic.dx2, ic.dy2, np.array(ic.dtheta),
                    geom=geom)
