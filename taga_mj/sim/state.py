"""What every engine shares: the run state, the body frame handed to controllers,
and the controller protocol.

An engine turns forces into motion; everything else (ground, passive torques,
the neural controller) sees the body only through the engine-neutral state of
:mod:`taga_mj.body` (24 inertial coordinates and their rates).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np

from ..model.body.segments import N_JOINT
from ..model.body.ground import ContactLatch


class BodyFrame(NamedTuple):
    """The body as the controller and the analysis see it at one instant.

    Attributes:
      q, qd: (24,) inertial coordinates and rates.
      pos, vel: (4, 2) heel and toe positions and velocities (order CONTACTS).
      F_g: (4, 2) ground reaction forces of eq. 11 [N].
      latch: the ground's latched rest points.
      T_p: (7,) passive joint torques of eq. 12 [N m].
    """

    q: np.ndarray
    qd: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    F_g: np.ndarray
    latch: ContactLatch
    T_p: np.ndarray


class Controller(Protocol):
    """Produces the active joint torques T_a and the rate of its own state.

    ``n_state`` may be 0. The engine integrates the controller state together
    with the body (reference engine, MuJoCo ``coupled``) or with the controller's
    own step (MuJoCo ``native``).
    """

    n_state: int

    def initial_state(self) -> np.ndarray: ...

    def __call__(self, t: float, frame: BodyFrame, c: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Return (T_a (7,), dc/dt (n_state,))."""
        ...

    # Optional: ``torque_spec() -> dict`` (keys d0, K, D, sign, balance, A, w, phi:
    # joint torques as data, see taga_mj.loop.hold_torques) lets the compiled loop
    # run the controller without calling Python.


@dataclass
class SimState:
    """The complete state of a run: time, body, controller and ground latches.

    ``copy()`` gives an independent snapshot; restoring it and stepping on
    reproduces the original run bit for bit.
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    c: np.ndarray
    latch: ContactLatch = field(default_factory=ContactLatch)
    n_steps: int = 0

    def copy(self) -> "SimState":
        return SimState(self.t, self.q.copy(), self.qd.copy(), self.c.copy(),
                        self.latch.copy(), self.n_steps)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Plain arrays for saving (``np.savez``)."""
        return {"t": np.array(self.t), "q": self.q, "qd": self.qd, "c": self.c,
                "engaged": self.latch.engaged, "x_rest": self.latch.x_rest,
                "n_steps": np.array(self.n_steps)}

    @classmethod
    def from_arrays(cls, a) -> "SimState":
        return cls(float(a["t"]), np.array(a["q"], dtype=float), np.array(a["qd"], dtype=float),
                   np.array(a["c"], dtype=float),
                   ContactLatch(np.array(a["engaged"], dtype=bool), np.array(a["x_rest"], dtype=float)),
                   int(a["n_steps"]))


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
    """Joint torques as data for the compiled loop (taga_mj.loop.hold_torques):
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
