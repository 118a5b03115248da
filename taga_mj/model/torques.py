"""Prescribed joint torques: controllers that are not the neural system (the passive
body, seeded random torques, a PD posture hold), as data the compiled loop runs
(:func:`torque_spec`, :func:`hold_torques`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import kernel
from .body import segments as B
from .body.passive import joint_angle
from .body.segments import N_JOINT

#: s_j: the sign with which a positive (extensor) torque of joint j moves eq. 12's joint
#: angle d_j = theta_a - theta_b, read off eq. 15's map of joint torques onto the
#: segments (:data:`~taga_mj.model.body.segments.JOINT_TORQUE_MAP`): -1 at the trunk,
#: hips and ankles (an extensor decreases d), +1 at the knees.
EXTENSOR_SIGN = np.sign(B.JOINT_TORQUE_MAP[[j[0] for j in B.JOINT_SEGMENTS], range(N_JOINT)]
                        - B.JOINT_TORQUE_MAP[[j[2] for j in B.JOINT_SEGMENTS], range(N_JOINT)])


_EMPTY = np.zeros(0)


class ZeroTorques:
    """No active torques (the passive model)."""

    n_state = 0

    def initial_state(self) -> np.ndarray:
        return _EMPTY.copy()

    def __call__(self, t, frame, c):
        return np.zeros(N_JOINT), _EMPTY

    def torque_spec(self) -> HoldSpec:
        return torque_spec()


class HoldSpec(NamedTuple):
    """Joint torques as data (:func:`hold_torques`, built by :func:`torque_spec`):
    T_j = -sign_j (K_j (d_j - d0_j) + D_j w_j) + balance (the shank's rate at each ankle)
    + sum_k A_jk sin(w_jk t + phi_jk)."""

    d0: np.ndarray          # (7,) the posture held, eq. 12's joint angles
    K: np.ndarray           # (7,) stiffness [N m/rad]
    D: np.ndarray           # (7,) damping [N m s/rad]
    sign: np.ndarray        # (7,) the extensor's sign of each joint
    balance: float          # ankle-strategy damping on the shank rates [N m s/rad]
    A: np.ndarray           # (7, m) amplitudes [N m], frequencies [rad/s], phases [rad]
    w: np.ndarray
    phi: np.ndarray


@kernel
def hold_torques(t: float, th: np.ndarray, dth: np.ndarray, spec: HoldSpec,
                 T: np.ndarray) -> None:
    """Prescribed joint torques (7,) into T, from the 8 angles ``th`` and rates ``dth``:
    T_j = -sign_j (K_j (d_j - d0_j) + D_j w_j) + sum_k A_jk sin(w_jk t + phi_jk), with d_j,
    w_j eq. 12's joint angles and rates, plus ``balance`` times the shank's absolute
    rate at each ankle (a plantarflexor torque as the body leans forward: damps its
    rocking on the feet, the "ankle strategy"). The compiled loop's TORQUE controller
    (:func:`taga_mj.sim.loop.evaluate`) and :class:`PostureHold` both call it."""
    A, w, phi = spec.A, spec.w, spec.phi
    for j in range(N_JOINT):
        d = joint_angle(th, j)
        wj = joint_angle(dth, j)
        s = 0.0
        for k in range(A.shape[1]):
            s += A[j, k] * math.sin(w[j, k] * t + phi[j, k])
        T[j] = -spec.sign[j] * (spec.K[j] * (d - spec.d0[j]) + spec.D[j] * wj) + s
    if spec.balance != 0.0:
        T[5] += spec.balance * dth[B.SHANK_R]
        T[6] += spec.balance * dth[B.SHANK_L]


def torque_spec(d0=None, K=0.0, D=0.0, sign=None, balance: float = 0.0, A=None, w=None,
                phi=None) -> HoldSpec:
    """Joint torques as data for the compiled loop (:func:`hold_torques`):
    T = -sign (K (d - d0) + D w_j) + balance (shank rates at the ankles)
    + sum_k A sin(w t + phi). Omitted parts are zero."""
    z7 = np.zeros(N_JOINT)
    bc = lambda x: np.broadcast_to(np.asarray(x, float), (N_JOINT,)).copy()  # noqa: E731
    modes = lambda x: (np.zeros((N_JOINT, 0)) if x is None  # noqa: E731
                       else np.ascontiguousarray(np.asarray(x, float)))
    return HoldSpec(d0=z7 if d0 is None else bc(d0), K=bc(K), D=bc(D),
                    sign=z7 if sign is None else bc(sign), balance=float(balance),
                    A=modes(A), w=modes(w), phi=modes(phi))


class RandomTorques:
    """Smooth seeded random joint torques, T_j(t) = sum_k A_jk sin(2 pi f_jk t + phi_jk).

    A deterministic function of time (so every RK4 stage and every engine sees the
    same input) drawn from ``rng``: ``n_modes`` modes per joint, amplitudes
    uniform in [0, amplitude / n_modes] N m, frequencies uniform in
    [0.2, max_freq] Hz.
    """

    n_state = 0

    def __init__(self, rng: np.random.Generator, amplitude: float = 20.0, n_modes: int = 3,
                 max_freq: float = 3.0):
        self.A = rng.uniform(0.0, amplitude / n_modes, (N_JOINT, n_modes))
        self.w = 2 * np.pi * rng.uniform(0.2, max_freq, (N_JOINT, n_modes))
        self.phi = rng.uniform(0.0, 2 * np.pi, (N_JOINT, n_modes))

    def initial_state(self) -> np.ndarray:
        return _EMPTY.copy()

    def torques(self, t: float) -> np.ndarray:
        return (self.A * np.sin(self.w * t + self.phi)).sum(axis=1)

    def __call__(self, t, frame, c):
        return self.torques(t), _EMPTY

    def torque_spec(self) -> HoldSpec:
        return torque_spec(A=self.A, w=self.w, phi=self.phi)


class PostureHold:
    """A joint PD holding the joint angles ``d0`` (eq. 12's d_j): T = -s (K (d - d0) + D w)
    with s = :data:`EXTENSOR_SIGN`, ``balance`` damping the body's rocking on its feet, and
    ``extra`` seeded random torques added (:func:`hold_torques`). K, D: one value or one
    per joint [N m/rad, N m s/rad]. The posture hold of the reference engine's
    invariants (:mod:`taga_mj.analysis.checks`) and of the engines' cross-validation
    (:mod:`taga_mj.analysis.crossval`)."""

    n_state = 0

    def __init__(self, d0: np.ndarray, K=20000.0, D=50.0, balance: float = 0.0,
                 extra: RandomTorques | None = None):
        if extra is not None and not isinstance(extra, RandomTorques):
            raise TypeError("PostureHold.extra: a RandomTorques (or None)")
        self.d0 = np.asarray(d0, dtype=float)
        self.K, self.D, self.balance, self.extra = K, D, float(balance), extra

    def initial_state(self) -> np.ndarray:
        return _EMPTY.copy()

    def torque_spec(self) -> HoldSpec:
        e = self.extra
        return torque_spec(self.d0, self.K, self.D, EXTENSOR_SIGN, self.balance,
                           *((e.A, e.w, e.phi) if e is not None else ()))

    def __call__(self, t, frame, c):
        T = np.zeros(N_JOINT)
        hold_torques(float(t), np.ascontiguousarray(frame.q[B.TH]),
                     np.ascontiguousarray(frame.qd[B.TH]), self.torque_spec(), T)
        return T, _EMPTY
