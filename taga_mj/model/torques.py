"""Prescribed joint torques: controllers that are not the neural system (the passive
body, seeded random torques), as data the compiled loop runs (:func:`torque_spec`,
:func:`taga_mj.sim.loop.hold_torques`).
"""

from __future__ import annotations

import numpy as np

from .body.segments import N_JOINT


_EMPTY = np.zeros(0)


class ZeroTorques:
    """No active torques (the passive model)."""

    n_state = 0

    def initial_state(self) -> np.ndarray:
        return _EMPTY.copy()

    def __call__(self, t, frame, c):
        return np.zeros(N_JOINT), _EMPTY

    def torque_spec(self) -> dict:
        return torque_spec()


def torque_spec(d0=None, K=0.0, D=0.0, sign=None, balance: float = 0.0, A=None, w=None,
                phi=None) -> dict:
    """Joint torques as data for the compiled loop (taga_mj.sim.loop.hold_torques):
    T = -sign (K (d - d0) + D w_j) + balance (shank rates at the ankles)
    + sum_k A sin(w t + phi). Omitted parts are zero."""
    z7 = np.zeros(N_JOINT)
    bc = lambda x: np.broadcast_to(np.asarray(x, float), (N_JOINT,)).copy()
    zero_modes = np.zeros((N_JOINT, 0))
    return {"d0": z7 if d0 is None else bc(d0), "K": bc(K), "D": bc(D),
            "sign": z7 if sign is None else bc(sign), "balance": float(balance),
            "A": zero_modes if A is None else np.asarray(A, float),
            "w": zero_modes if w is None else np.asarray(w, float),
            "phi": zero_modes if phi is None else np.asarray(phi, float)}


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

    def torque_spec(self) -> dict:
        return torque_spec(A=self.A, w=self.w, phi=self.phi)
