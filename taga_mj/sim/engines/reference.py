"""The reference Newton-Euler engine: eq. 10-19 (:mod:`taga_mj.model.body.dynamics`)
integrated in the one loop (:func:`taga_mj.sim.loop.step_reference`).

State: the 24 inertial coordinates phi = (x, y, theta) of the 8 segments and their
rates (eq. 16), plus the controller's state, integrated together.

Integration: **classical fourth-order Runge-Kutta** at ``sim.dt`` (0.25 ms) over
body and controller state together. The paper used the Runge-Kutta-Gill variant,
which has the same order and stage times and differs only in its coefficients'
rounding-error behaviour (it was designed to save memory); at this step the two
agree to far below the model's other uncertainties. Ground latches (eq. 11) are
held during a step and updated after it, with the projection.
"""

from __future__ import annotations

import numpy as np

from ...config.params import Config
from ...model.body import segments as B
from ...model.body.coords import Coordinates
from ...model.body.dynamics import new_ref_work, project_velocities, solve_eq18
from ...model.body.ground import Terrain
from ...model.body.segments import N_Q
from . import common


class ReferenceEngine:
    """Eq. 10-19 integrated by classical RK4 with velocity projection, in the one loop
    (:func:`taga_mj.sim.loop.step_reference`).

    Args:
      cfg: the configuration (body, passive, ground, sim).
      gravity, ground, passive: switch the gravity, eq. 11 and eq. 12 terms
        (all on for the model; off for invariance tests).
      project: apply the velocity projection of eq. 19 after each step.
    """

    name = "reference"

    def __init__(self, cfg: Config, *, gravity: bool = True, ground: bool = True,
                 passive: bool = True, project: bool = True):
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

    def kernel_model(self, ctrl_kind: int, n_c: int, torque):
        return common.build(self, ctrl_kind, n_c, torque, scheme="reference")

    def after_run(self, st) -> None:
        pass

    def initial(self, controller, q: np.ndarray | None = None,
                qd: np.ndarray | None = None, t: float = 0.0):
        """The start state: list K's body (unless given), the controller's initial
        state, and latches for every point already below the ground."""
        return common.initial_state(self, controller, q, qd, t)

    def frame(self, q, qd, latch):
        """Contact kinematics, ground forces (eq. 11) and passive torques (eq. 12)."""
        return common.frame(self, q, qd, latch)

    def evaluate(self, t: float, q: np.ndarray, qd: np.ndarray, c: np.ndarray, latch,
                 controller) -> dict[str, np.ndarray]:
        """Everything at one instant, for analysis: ``qdd``, ``F`` (constraint
        forces, eq. 18), ``F_g``, ``T_p``, ``T_a``, ``dc``, ``pos``, ``vel``."""
        return common.evaluate(self, t, q, qd, c, latch, controller)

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
        return common.step(self, st, controller)
