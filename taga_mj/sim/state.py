"""What every engine shares: the run state, the controller protocol and the engine
protocol.

An engine turns forces into motion; everything else (ground, passive torques,
the neural controller) sees the body only through the engine-neutral state of
:mod:`taga_mj.model.body.segments` (24 inertial coordinates and their rates) and the
:class:`~taga_mj.model.frame.BodyFrame` of an instant.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..config.params import Config
from ..model.body.ground import ContactLatch
from ..model.frame import BodyFrame
from . import loop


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

    # Optional: ``torque_spec() -> HoldSpec`` (taga_mj.model.torques: joint torques as
    # data, or a dict of its fields d0, K, D, sign, balance, A, w, phi) lets the compiled loop
    # run the controller without calling Python.


@dataclass
class SimState:
    """The complete state of a run: time, body, controller and ground latches.

    ``changes``: the parameters the run has changed so far (a schedule's parameter
    changes, its u0 course), as rows (index in the packed parameters of
    :mod:`taga_mj.config.packing`, value) over those of its configuration; a run resumed
    from the state goes on with them.

    ``copy()`` gives an independent snapshot; restoring it and stepping on
    reproduces the original run bit for bit.
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    c: np.ndarray
    latch: ContactLatch = field(default_factory=ContactLatch)
    n_steps: int = 0
    changes: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def copy(self) -> "SimState":
        return SimState(self.t, self.q.copy(), self.qd.copy(), self.c.copy(),
                        self.latch.copy(), self.n_steps, self.changes.copy())

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Plain arrays for saving (``np.savez``)."""
        return {"t": np.array(self.t), "q": self.q, "qd": self.qd, "c": self.c,
                "engaged": self.latch.engaged, "x_rest": self.latch.x_rest,
                "n_steps": np.array(self.n_steps), "changes": self.changes}

    @classmethod
    def from_arrays(cls, a) -> "SimState":
        changes = np.array(a["changes"], dtype=float) if "changes" in a else np.zeros((0, 2))
        return cls(float(a["t"]), np.array(a["q"], dtype=float), np.array(a["qd"], dtype=float),
                   np.array(a["c"], dtype=float),
                   ContactLatch(np.array(a["engaged"], dtype=bool), np.array(a["x_rest"], dtype=float)),
                   int(a["n_steps"]), changes.reshape(-1, 2))


class Engine(Protocol):
    """What :func:`simulate` (and :class:`Runner`) use of an engine."""

    name: str
    dt: float
    cfg: Config

    def initial(self, controller: Controller, q=None, qd=None, t: float = 0.0) -> SimState: ...

    def kernel_model(self, ctrl_kind: int, n_c: int, torque) -> loop.Model: ...

    def after_run(self, st: SimState) -> None: ...

    def evaluate(self, t, q, qd, c, latch, controller) -> dict[str, np.ndarray]: ...
