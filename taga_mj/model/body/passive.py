"""Passive joint torques, eq. 12 (with reading knee_flex_limit), written once for every engine.

Each joint j has the relative angle ``d_j = theta_a - theta_b`` of its upper and
lower segment (see :mod:`taga_mj.model.body.segments`) and its rate ``w_j``. In these terms
eq. 12 reads (positive torque is extensor)::

    trunk  T_p1 = b1 w + b3 f(d - 7pi/18) w + k1 f(d - 7pi/18) + b3 f(-d - pi/9) w - k1 f(-d - pi/9)
    hips   T_p2,3 = b2 w + b3 f(d - pi/2) w + k2 f(d - pi/2) + b3 f(-d - pi/9) w - k2 f(-d - pi/9)
    knees  T_p4,5 = -b2 w - b4 f(d) w - k1 f(d) - b3 f(-d - 5pi/6) w + k1 f(-d - 5pi/6)
    ankles T_p6,7 = b2 w + b3 f(d - a0 - 2pi/9) w + k1 f(d - a0 - 2pi/9)
                         + b3 f(a0 - d - 5pi/18) w - k1 f(a0 - d - 5pi/18)

with a0 = ``ankle_neutral`` = 0.5760. reading knee_flex_limit: the printed T_p4 ends in
``- k1 f(theta5 - theta3 - 5pi/6)``; beyond the knee-flexion limit the torque must
be extensor, so it is ``+ k1`` as in T_p5.

Each joint's two breakpoints are written once, in :data:`BREAKPOINTS`: about a reference
r (0, or a0 at the ankles) the upper limit is u past it and the lower l below it, so that
the arguments of eq. 12's two f's are ``(d - r) - u`` and ``(r - d) - l``
(:func:`limit_argument_pair`, read by the torques, by the switching functions and by the
free range of :func:`joint_ranges`).
"""

from __future__ import annotations

import math

import numpy as np

from .segments import JOINT_SEGMENTS, JOINTS, N_JOINT, TH
from ..functions import f1
from ...jit import inline_kernel, kernel
from ...config.packing import PASSIVE_AT as I, pack_group
from ...config.params import PassiveParams

#: Code in P of PassiveParams.knee_flex_limit = "printed" (T_p4's last sign as printed).
KNEE_LIMIT_PLUS, KNEE_LIMIT_PRINTED = 0, 1

_JA = tuple(int(j[0]) for j in JOINT_SEGMENTS)
_JB = tuple(int(j[2]) for j in JOINT_SEGMENTS)


@inline_kernel
def joint_angle(theta: np.ndarray, j: int) -> float:
    """d_j = theta_a - theta_b of joint j (eq. 12; a, b its upper and lower segment,
    :data:`taga_mj.model.body.segments.JOINT_SEGMENTS`); with rates in place of angles,
    its rate w_j."""
    return theta[_JA[j]] - theta[_JB[j]]


def joint_angles(theta: np.ndarray) -> np.ndarray:
    """Relative joint angles d_j = theta_a - theta_b, (7,) [rad] (eq. 12, :func:`joint_angle`).

    d is trunk flexion (trunk), hip flexion (hips), minus knee flexion (knees,
    d <= 0 in the free range) and ankle dorsiflexion plus ``ankle_neutral``
    (ankles). An extensor (positive) torque therefore decreases d at the trunk,
    hips and ankles and increases it at the knees.
    """
    theta = np.ascontiguousarray(theta, dtype=float)
    return np.array([joint_angle(theta, j) for j in range(N_JOINT)])


#: Eq. 12's breakpoints of each joint (trunk, hips, knees, ankles), as the distances
#: (u, l) of the upper and lower limit from the joint's reference (0; the ankles:
#: a0 = ``ankle_neutral``): trunk 7pi/18, pi/9; hips pi/2, pi/9; knees 0, 5pi/6;
#: ankles 2pi/9, 5pi/18.
BREAKPOINTS = ((7 * math.pi / 18, math.pi / 9),
               (math.pi / 2, math.pi / 9), (math.pi / 2, math.pi / 9),
               (0.0, 5 * math.pi / 6), (0.0, 5 * math.pi / 6),
               (2 * math.pi / 9, 5 * math.pi / 18), (2 * math.pi / 9, 5 * math.pi / 18))
_UPPER = tuple(u for u, _ in BREAKPOINTS)
_LOWER = tuple(low for _, low in BREAKPOINTS)
#: The joints whose reference is the ankle's neutral angle a0 (the last two of JOINTS).
_ANKLES = tuple(j for j, name in enumerate(JOINTS) if name.startswith("ankle"))


@inline_kernel
def limit_argument_pair(d: float, j: int, a0: float) -> tuple[float, float]:
    """The arguments of eq. 12's two f's of joint j at d (:data:`BREAKPOINTS`): the upper
    limit's ``(d - r) - u`` and the lower's ``(r - d) - l``, r = a0 at the ankles, else 0
    (so trunk d - 7pi/18 and -d - pi/9, ..., ankles d - a0 - 2pi/9 and a0 - d - 5pi/18)."""
    r = a0 if j >= _ANKLES[0] else 0.0              # the ankles are the last joints
    return (d - r) - _UPPER[j], (r - d) - _LOWER[j]


def joint_ranges(p: PassiveParams) -> np.ndarray:
    """(7, 2) lower and upper bounds of d_j inside which eq. 12's elastic limits are
    inactive (:data:`BREAKPOINTS`): trunk [-pi/9, 7pi/18], hips [-pi/9, pi/2], knees
    [-5pi/6, 0], ankles [a0 - 5pi/18, a0 + 2pi/9]."""
    ref = [p.ankle_neutral if j in _ANKLES else 0.0 for j in range(N_JOINT)]
    return np.array([(r - low, r + u) for r, (u, low) in zip(ref, BREAKPOINTS)])


@kernel
def passive_torques(theta: np.ndarray, dtheta: np.ndarray, pp: np.ndarray,
                    T: np.ndarray) -> None:
    """Eq. 12: passive joint torques T_p1..T_p7 [N m], extensor positive, into ``T``.

    Args:
      theta, dtheta: (8,) inertial angles and rates.
      pp: the packed passive parameters (k1, k2, b1, b2, b3, b4, ankle_neutral,
        knee_flex_limit),
        :func:`taga_mj.config.packing.pack_group` of :class:`PassiveParams`.
      T: (7,) out.
    """
    k1, k2, b1, b2 = pp[I.k1], pp[I.k2], pp[I.b1], pp[I.b2]
    b3, b4, a0 = pp[I.b3], pp[I.b4], pp[I.ankle_neutral]
    knee_printed = pp[I.knee_flex_limit] == KNEE_LIMIT_PRINTED
    for j in range(N_JOINT):
        d = joint_angle(theta, j)
        w = joint_angle(dtheta, j)
        x_up, x_lo = limit_argument_pair(d, j, a0)
        if j == 0:      # T_p1, trunk
            up, lo = f1(x_up), f1(x_lo)
            T[j] = b1 * w + b3 * up * w + k1 * up + b3 * lo * w - k1 * lo
        elif j <= 2:    # T_p2, T_p3, hips
            up, lo = f1(x_up), f1(x_lo)
            T[j] = b2 * w + b3 * up * w + k2 * up + b3 * lo * w - k2 * lo
        elif j <= 4:    # T_p4, T_p5, knees (reading knee_flex_limit: + k1 beyond the flexion limit)
            hyper, flex = f1(x_up), f1(x_lo)
            # eq. 12 prints T_p4's last term "- k1 f(theta5 - theta3 - 5pi/6)" and T_p5's
            # "+ k1 f(theta6 - theta4 - 5pi/6)"; passive.knee_flex_limit = printed keeps T_p4's
            sign = -1.0 if (j == 3 and knee_printed) else 1.0
            T[j] = -b2 * w - b4 * hyper * w - k1 * hyper - b3 * flex * w + sign * k1 * flex
        else:           # T_p6, T_p7, ankles
            dors, plant = f1(x_up), f1(x_lo)
            T[j] = b2 * w + b3 * dors * w + k1 * dors + b3 * plant * w - k1 * plant


#: Number of f(.) arguments of eq. 12 (two per joint), :func:`limit_arguments`.
N_LIMIT_ARGS = 2 * N_JOINT


@inline_kernel
def limit_arguments(theta: np.ndarray, pp: np.ndarray, out: np.ndarray) -> None:
    """The arguments of eq. 12's f's, (14,) into ``out``: for joint j, out[2 j] is the
    one of the upper limit (trunk d - 7pi/18, hips d - pi/2, knees d, ankles
    d - a0 - 2pi/9) and out[2 j + 1] the lower (trunk and hips -d - pi/9, knees
    -d - 5pi/6, ankles a0 - d - 5pi/18): where :func:`passive_torques` has its kinks
    (:mod:`taga_mj.sim.switching`)."""
    a0 = pp[I.ankle_neutral]
    for j in range(N_JOINT):
        out[2 * j], out[2 * j + 1] = limit_argument_pair(joint_angle(theta, j), j, a0)


def passive_torques_q(q: np.ndarray, qd: np.ndarray, p: PassiveParams) -> np.ndarray:
    """:func:`passive_torques` from the 24-coordinate state and the dataclass."""
    T = np.empty(N_JOINT)
    passive_torques(np.ascontiguousarray(q[TH]), np.ascontiguousarray(qd[TH]), pack_group(p), T)
    return T
