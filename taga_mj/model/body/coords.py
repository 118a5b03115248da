"""The map between MuJoCo's coordinates and the paper's 24 inertial coordinates.

MuJoCo integrates the body of models/taga8.xml (built by :mod:`taga_mj.model.body.mjcf`) in
10 minimal coordinates (qpos, qvel); the paper's equations and the reference engine
use the 24 inertial coordinates q = (x_i, y_i, theta_i) of :mod:`taga_mj.model.body.segments`.
This module is the one place where the two meet: the kinematic tree, the body
frames, the map both ways (compiled kernels and a :class:`Coordinates` object),
its Jacobian, and the motor gears that follow from it.

The kinematic tree (a planar root as in dm_control's walker)::

    pelvis   slide rootx (x), slide rootz (z, the paper's y), hinge rooty (pitch)
    |-- hat       hinge trunk
    |-- thigh_r   hinge hip_r  -- shank_r  hinge knee_r  -- foot_r  hinge ankle_r
    `-- thigh_l   hinge hip_l  -- shank_l  hinge knee_l  -- foot_l  hinge ankle_l

All hinges turn about +y. Viewed from -y (x to the right, z up, the side camera)
a positive rotation about +y is clockwise, the sense of the paper's theta
(reading angles), so no sign flips appear anywhere below.

Body frames. The pelvis frame sits at the pelvis centre of mass; every other
segment's frame sits at its proximal joint (the hinge axis passes through the
frame origin) with the centre of mass given by ``<inertial pos>``. Each frame is
chosen so that it is aligned with the world when the segment's inertial angle
equals its *reference angle* theta0_i (:func:`reference_angles`): pi/2
(vertical) for HAT, pelvis, thighs and shanks, and :func:`flat_foot_angle` (sole
horizontal) for the feet. At qpos = 0 the body therefore stands upright with both
soles flat on the ground (the pelvis frame is placed :func:`standing_height`
above the world origin).

The coordinate map (:class:`Coordinates`). The segment axis u(theta) =
(cos theta, -sin theta) of reading angles is the image of u(theta0) under a clockwise
rotation by theta - theta0, i.e. under MuJoCo's R_y(theta - theta0). A body's
world pitch is the sum of the hinge angles on its path from the root (the axes
are parallel), hence::

    theta_i = theta0_i + sum_{k in path(i)} qpos_k        (theta = theta0 + A qpos_ang)
    x_2 = rootx,   y_2 = z0 + rootz                        (pelvis centre of mass)

where ``A[i, k] = 1`` if hinge k (rooty or one of the 7 joints) lies on the path
from the root to segment i. ``A`` is unit lower-triangular in tree order, so the
inverse is the difference of a child's and its parent's angle,
``qpos_k = (theta_child - theta0_child) - (theta_parent - theta0_parent)``. The
other segments' centres follow from eq. 13: ``c_i = c_2 + sum_k S[i, k] u(theta_k)``
with signed half-lengths ``S`` read off :data:`taga_mj.model.body.segments.JOINT_SEGMENTS`
(the same walk as :func:`taga_mj.model.body.segments.assemble`). Velocities and accelerations
are the derivatives of that map: ``qd = J(qpos) qvel`` and
``qdd = J qacc + Jdot qvel`` with the centripetal term
``Jdot qvel = (-S (cos theta thetadot^2), S (sin theta thetadot^2), 0)``.

Joint torques. A joint torque T_j (extensor positive) acts on the segments through
:data:`taga_mj.model.body.segments.JOINT_TORQUE_MAP` C (clockwise torques, eq. 10); by virtual
work its generalized force is ``A^T C T``. For this tree ``A^T C`` is a signed
identity on the 7 hinges (an internal torque only loads the hinge between its two
segments), so each joint gets a MuJoCo ``motor`` whose ``gear`` is that sign,
and ``ctrl`` is the joint torque in the paper's convention. :func:`joint_gears`
derives the signs from the map; nothing is typed in twice.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import segments as B
from ...jit import inline_kernel
from ...config.params import BodyParams

# -- names and tree -------------------------------------------------------------

#: The root joints (dm_control walker convention) and their MuJoCo types.
ROOT_X, ROOT_Z, ROOT_Y = "rootx", "rootz", "rooty"
ROOT_JOINTS: tuple[str, ...] = (ROOT_X, ROOT_Z, ROOT_Y)

#: The hinge that connects each segment to its parent (None for the root body).
SEGMENT_HINGE: dict[str, str] = {
    "pelvis": ROOT_Y, "hat": "trunk",
    "thigh_r": "hip_r", "shank_r": "knee_r", "foot_r": "ankle_r",
    "thigh_l": "hip_l", "shank_l": "knee_l", "foot_l": "ankle_l",
}
#: Parent of each segment in the MuJoCo tree (the pelvis is the root).
SEGMENT_PARENT: dict[str, str | None] = {
    "pelvis": None, "hat": "pelvis",
    "thigh_r": "pelvis", "shank_r": "thigh_r", "foot_r": "shank_r",
    "thigh_l": "pelvis", "shank_l": "thigh_l", "foot_l": "shank_l",
}
#: Bodies in the order they are written (depth first), which is MuJoCo's order.
TREE_ORDER: tuple[str, ...] = ("pelvis", "hat", "thigh_r", "shank_r", "foot_r",
                               "thigh_l", "shank_l", "foot_l")
#: Joints in qpos (= qvel) order, as MuJoCo compiles the tree above.
QPOS_JOINTS: tuple[str, ...] = (ROOT_X, ROOT_Z) + tuple(SEGMENT_HINGE[s] for s in TREE_ORDER)
#: The 8 angular coordinates (rooty and the 7 joints), in qpos order.
ANGLE_JOINTS: tuple[str, ...] = QPOS_JOINTS[2:]
NQ = len(QPOS_JOINTS)

IX = QPOS_JOINTS.index(ROOT_X)
IZ = QPOS_JOINTS.index(ROOT_Z)
IANG = np.array([QPOS_JOINTS.index(j) for j in ANGLE_JOINTS])
IANG_ = tuple(int(i) for i in IANG)      # the same, as a kernel constant
N_SEG_, PELVIS_ = B.N_SEG, B.PELVIS


# -- reference frames ------------------------------------------------------------

def flat_foot_angle(body: BodyParams) -> float:
    """The foot angle theta_f at which heel and toe are level (reading foot_neutral) [rad].

    Heel and toe heights relative to the foot centre are -l_f2 sin(alpha1 - th) and
    l_f3 sin(alpha2 + th); equating them gives
    tan th = (l_f2 sin alpha1 + l_f3 sin alpha2) / (l_f2 cos alpha1 - l_f3 cos alpha2).
    """
    num = body.l_f2 * math.sin(body.alpha1) + body.l_f3 * math.sin(body.alpha2)
    den = body.l_f2 * math.cos(body.alpha1) - body.l_f3 * math.cos(body.alpha2)
    return math.atan2(num, den)


def reference_angles(body: BodyParams) -> np.ndarray:
    """theta0_i (8,), the inertial angle at which segment i's body frame is aligned
    with the world: pi/2 (vertical) except the feet, which are flat."""
    th0 = np.full(B.N_SEG, math.pi / 2)
    th0[[B.FOOT_R, B.FOOT_L]] = flat_foot_angle(body)
    return th0


def foot_points(body: BodyParams) -> dict[str, np.ndarray]:
    """Foot centre, heel and toe relative to the ankle at the reference angle, (2,)
    each in the paper's (x, y) (reading foot_triangle)."""
    off = B.foot_offsets(flat_foot_angle(body), body)
    return {"com": -off["ankle"], "heel": off["heel"] - off["ankle"],
            "toe": off["toe"] - off["ankle"]}


def standing_height(body: BodyParams) -> float:
    """z0: the pelvis centre's height when all joints are at 0 and the soles rest on
    y = 0 [m]; y_2 = z0 + rootz."""
    return body.l_p + 2 * body.l_t + 2 * body.l_s - float(foot_points(body)["heel"][1])


def joint_gears() -> np.ndarray:
    """(7,) sign of each joint torque's generalized force on its own hinge, from
    A^T C (eq. 10 and the tree; see the module docstring). Raises if A^T C is not a
    signed identity on the hinges (which would mean the tree and the map disagree)."""
    A = angle_matrix()
    BC = A.T @ B.JOINT_TORQUE_MAP                          # (8 angle coords, 7 joints)
    gears = np.zeros(B.N_JOINT)
    for j, name in enumerate(B.JOINTS):
        col = BC[:, j]
        k = ANGLE_JOINTS.index(name)
        others = np.delete(col, k)
        if abs(abs(col[k]) - 1.0) > 0 or np.any(others != 0):
            raise ValueError(f"joint {name}: A^T C column {col} is not +-1 on its own hinge; "
                             "SEGMENT_PARENT / SEGMENT_HINGE disagree with body.JOINT_SEGMENTS")
        gears[j] = col[k]
    return gears


def angle_matrix() -> np.ndarray:
    """A (8 segments, 8 angle coordinates in :data:`ANGLE_JOINTS` order):
    d theta_i / d qpos_k = 1 if hinge k is on the path from the root to segment i."""
    A = np.zeros((B.N_SEG, len(ANGLE_JOINTS)))
    for i, seg in enumerate(B.SEGMENTS):
        s: str | None = seg
        while s is not None:
            A[i, ANGLE_JOINTS.index(SEGMENT_HINGE[s])] = 1.0
            s = SEGMENT_PARENT[s]
    return A


def _length_matrix(geom: B.Geometry) -> np.ndarray:
    """S (8, 8): c_i - c_pelvis = sum_k S[i, k] u(theta_k) (eq. 13, :func:`segments.chain_links`)."""
    S = np.zeros((B.N_SEG, B.N_SEG))
    for t, src, ((s1, k1), (s2, k2)) in B.chain_links(geom):
        S[t] = S[src]
        S[t, s1] += k1
        S[t, s2] += k2
    return S


class CoordArrays(NamedTuple):
    """:class:`Coordinates` as plain arrays for the kernels: theta0 (8,), A (8, 8), Ainv
    (8, 8), S (8, 8), z0."""

    theta0: np.ndarray
    A: np.ndarray
    Ainv: np.ndarray
    S: np.ndarray
    z0: float


@inline_kernel
def to_inertial(qpos: np.ndarray, qvel: np.ndarray, k: CoordArrays, q: np.ndarray,
                qd: np.ndarray) -> None:
    """(q, qd), each (24,), from MuJoCo's (qpos, qvel), into ``q``, ``qd``:
    theta = theta0 + A qpos_ang, c = c_pelvis + S u(theta) (module docstring)."""
    n = N_SEG_
    for i in range(n):
        th = k.theta0[i]
        thd = 0.0
        for j in range(n):
            th += k.A[i, j] * qpos[IANG_[j]]
            thd += k.A[i, j] * qvel[IANG_[j]]
        q[2 * n + i] = th
        qd[2 * n + i] = thd
        q[i] = qpos[IX]
        q[n + i] = k.z0 + qpos[IZ]
        qd[i] = qvel[IX]
        qd[n + i] = qvel[IZ]
    for j in range(n):              # u(theta_j) = (cos, -sin) and its rate, once per angle
        c, s = np.cos(q[2 * n + j]), np.sin(q[2 * n + j])
        thd = qd[2 * n + j]
        for i in range(n):
            sij = k.S[i, j]
            q[i] += sij * c
            q[n + i] -= sij * s
            qd[i] -= sij * (s * thd)
            qd[n + i] -= sij * (c * thd)


@inline_kernel
def from_inertial(q: np.ndarray, qd: np.ndarray, k: CoordArrays, qpos: np.ndarray,
                  qvel: np.ndarray) -> None:
    """(qpos, qvel), each (10,), from (q, qd), into ``qpos``, ``qvel``. Only the pelvis
    position and the angles are read; the other segments follow from eq. 13."""
    n = N_SEG_
    qpos[IX] = q[PELVIS_]
    qpos[IZ] = q[n + PELVIS_] - k.z0
    qvel[IX] = qd[PELVIS_]
    qvel[IZ] = qd[n + PELVIS_]
    for i in range(n):
        a = 0.0
        b = 0.0
        for j in range(n):
            a += k.Ainv[i, j] * (q[2 * n + j] - k.theta0[j])
            b += k.Ainv[i, j] * qd[2 * n + j]
        qpos[IANG_[i]] = a
        qvel[IANG_[i]] = b


class Coordinates:
    """MuJoCo's qpos, qvel (10,) and the paper's inertial coordinates q, qd (24,).

    See the module docstring for the derivation. All methods take and return
    plain arrays in :data:`QPOS_JOINTS` order and the layout of :mod:`taga_mj.model.body.segments`.
    """

    def __init__(self, body: BodyParams):
        self.geom = B.Geometry.from_params(body)
        self.theta0 = reference_angles(body)
        self.z0 = standing_height(body)
        self.A = angle_matrix()
        self.Ainv = np.rint(np.linalg.inv(self.A))    # integer entries (unit triangular)
        self.S = _length_matrix(self.geom)
        self.arrays = CoordArrays(self.theta0, self.A, self.Ainv, self.S, float(self.z0))

    def to_inertial(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd), each (24,), from MuJoCo's (qpos, qvel) (:func:`to_inertial`)."""
        q, qd = np.empty(B.N_Q), np.empty(B.N_Q)
        to_inertial(np.asarray(qpos, float), np.asarray(qvel, float), self.arrays, q, qd)
        return q, qd

    def from_inertial(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(qpos, qvel), each (10,), from (q, qd) (:func:`from_inertial`)."""
        qpos, qvel = np.empty(NQ), np.empty(NQ)
        from_inertial(np.asarray(q, float), np.asarray(qd, float), self.arrays, qpos, qvel)
        return qpos, qvel

    def jacobian(self, qpos: np.ndarray) -> np.ndarray:
        """J = d q / d qpos, (24, 10), so that qd = J qvel."""
        th = self.theta0 + self.A @ qpos[IANG]
        J = np.zeros((B.N_Q, NQ))
        J[B.X, IX] = 1.0
        J[B.Y, IZ] = 1.0
        J[B.X][:, IANG] = (-self.S * np.sin(th)) @ self.A
        J[B.Y][:, IANG] = (-self.S * np.cos(th)) @ self.A
        J[B.TH][:, IANG] = self.A
        return J

    def centripetal(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Jdot qvel, (24,): the inertial accelerations at qacc = 0."""
        th = self.theta0 + self.A @ qpos[IANG]
        w2 = (self.A @ qvel[IANG]) ** 2
        return np.concatenate([-self.S @ (np.cos(th) * w2), self.S @ (np.sin(th) * w2),
                               np.zeros(B.N_SEG)])

    def accelerations(self, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
        """The 24 inertial accelerations J qacc + Jdot qvel."""
        return self.jacobian(qpos) @ qacc + self.centripetal(qpos, qvel)

    def hinge_ranges(self, ranges: np.ndarray) -> np.ndarray:
        """Map (7, 2) ranges of d_j = theta_a - theta_b (eq. 12) to hinge-angle ranges.

        Joint j's hinge belongs to the lower-in-tree of its two segments, so
        qpos_j = s_j (d_j - (theta0_a - theta0_b)) with s_j = +1 if that segment
        is a (the HAT, for the trunk) and -1 if it is b.
        """
        out = np.empty_like(ranges)
        for j, (a, _, b, _) in enumerate(B.JOINT_SEGMENTS):
            child = B.SEGMENTS[a] if SEGMENT_HINGE[B.SEGMENTS[a]] == B.JOINTS[j] else B.SEGMENTS[b]
            sgn = 1.0 if child == B.SEGMENTS[a] else -1.0
            off = self.theta0[a] - self.theta0[b]
            lo, hi = sgn * (ranges[j, 0] - off), sgn * (ranges[j, 1] - off)
            out[j] = (min(lo, hi), max(lo, hi))
        return out
