"""The Poincare section, the right heel strike, and its coordinates z
(:mod:`taga_mj.analysis.floquet`, "The section" and "The coordinates z on it")."""

from __future__ import annotations

import numpy as np

from ...model.body import coords as C
from ...model.body import segments as B
from ...model.body.ground import ContactLatch
from ...model.neural.rhythm import NEURONS
from ...sim.state import SimState
from ..gait import FEET


#: The right heel and toe (the section's foot): their indices in CONTACTS
#: (:data:`taga_mj.analysis.gait.FEET`, each side's heel and toe).
HEEL_R, TOE_R = FEET["r"]
#: The body part of z: qpos without rootx, then qvel.
QPOS_KEPT: tuple[int, ...] = tuple(i for i in range(C.NQ) if i != C.IX)
N_BODY = len(QPOS_KEPT) + C.NQ


class SectionError(RuntimeError):
    """The orbit does not cross the section as expected (a fall, no heel strike, another
    latch pattern)."""


class Section:
    """The coordinates z of the right-heel-strike section (the package docstring).

    Args:
      engine: the engine the loop steps (:func:`taga_mj.sim.engines.factory.make_engine`): its
        ``cfg``, its coordinate map ``coords`` and its ``terrain``, which must be flat.
      engaged: (4,) bool, the latch pattern on the section (order CONTACTS); the right
        heel must be free in it.
      n_c: the controller's state size (28 for the neural controller).

    Attributes: ``cfg``, ``coords``, ``terrain`` (the engine's), ``n`` (the length of z),
    ``names`` (n,), ``latched`` (the indices in CONTACTS of the points whose rest points
    z holds), slices ``ctrl`` and ``rest``.
    """

    def __init__(self, engine, engaged, n_c: int = 2 * len(NEURONS)):
        cfg = engine.cfg
        if not engine.terrain.is_flat:
            raise ValueError(f"ground.terrain = {cfg.ground.terrain!r}: the section drops the "
                             "forward position, which needs a flat ground (translation "
                             "invariance); set ground.terrain=flat")
        self.cfg, self.terrain, self.coords = cfg, engine.terrain, engine.coords
        self.engaged = np.array(engaged, dtype=bool)
        if self.engaged[HEEL_R] or self.engaged[TOE_R]:
            raise ValueError(f"latch pattern {pattern(self.engaged)}: the right foot is "
                             "free on the section (the state just before the strike)")
        self.latched = np.flatnonzero(self.engaged)
        nb, nl = N_BODY, len(self.latched)
        self.ctrl = slice(nb, nb + n_c)
        self.rest = slice(nb + n_c, nb + n_c + nl)
        self.n = nb + n_c + nl
        cn = ([f"u:{n}" for n in NEURONS] + [f"v:{n}" for n in NEURONS]
              if n_c == 2 * len(NEURONS) else [f"c[{i}]" for i in range(n_c)])
        self.names: tuple[str, ...] = tuple(
            [f"qpos:{C.QPOS_JOINTS[i]}" for i in QPOS_KEPT]
            + [f"qvel:{j}" for j in C.QPOS_JOINTS] + cn
            + [f"x_rest-x_pelvis:{B.CONTACTS[k]}" for k in self.latched])

    @staticmethod
    def meaning() -> dict[str, str]:
        """What each group of z's coordinates is (for the output file)."""
        return {"qpos": "MuJoCo's minimal coordinates without rootx: rootz [m] (the pelvis "
                        "height above its standing height), rooty and the 7 hinges [rad]",
                "qvel": "MuJoCo's 10 velocities, rootx's (the forward speed) included "
                        "[m/s, rad/s]",
                "u, v": "the neurons' inner and adaptation states (eq. 8)",
                "x_rest-x_pelvis": "the rest point of each heel or toe latched on the "
                                   "section, relative to the pelvis x [m] (eq. 11)"}

    def coordinates(self, st: SimState) -> np.ndarray:
        """z (n,) of ``st`` whatever its latches (rest points of the section's points,
        latched or not)."""
        qpos, qvel = self.coords.from_inertial(st.q, st.qd)
        z = np.empty(self.n)
        z[:len(QPOS_KEPT)] = qpos[list(QPOS_KEPT)]
        z[len(QPOS_KEPT):N_BODY] = qvel
        z[self.ctrl] = st.c
        z[self.rest] = st.latch.x_rest[self.latched] - qpos[C.IX]
        return z

    def to_z(self, st: SimState) -> np.ndarray:
        """z (n,) of the state ``st`` on the section. Raises :class:`SectionError` if
        ``st``'s latch pattern is not the section's."""
        if not np.array_equal(st.latch.engaged, self.engaged):
            raise SectionError(f"latch pattern {pattern(st.latch.engaged)} differs from the "
                               f"section's {pattern(self.engaged)}")
        return self.coordinates(st)

    def from_z(self, z: np.ndarray, x_pelvis: float = 0.0, t: float = 0.0) -> SimState:
        """The state of z with the pelvis at ``x_pelvis`` at time ``t``: the section's
        latches at x_pelvis + their relative rest points, the free points' rest points
        at their own x (unused), step count 0."""
        z = np.asarray(z, dtype=float)
        if z.shape != (self.n,):
            raise ValueError(f"z has shape {z.shape}; this section has {self.n} coordinates")
        qpos, qvel = np.empty(C.NQ), z[len(QPOS_KEPT):N_BODY].copy()
        qpos[C.IX] = x_pelvis
        qpos[list(QPOS_KEPT)] = z[:len(QPOS_KEPT)]
        q, qd = self.coords.to_inertial(qpos, qvel)
        pos, _, _ = B.contact_kinematics(q, qd, self.cfg.body)
        x_rest = pos[:, 0].copy()
        x_rest[self.latched] = x_pelvis + z[self.rest]
        return SimState(t, q, qd, z[self.ctrl].copy(), ContactLatch(self.engaged.copy(), x_rest))

    def heel_height(self, st: SimState) -> float:
        """h: the right heel's height above the ground y_g at its x [m]."""
        return point_height(st, HEEL_R, self.cfg.body, self.terrain)


def pattern(engaged) -> str:
    return "{" + ", ".join(B.CONTACTS[k] for k in np.flatnonzero(engaged)) + "}"


def point_height(st: SimState, k: int, body, terrain) -> float:
    """Contact point k's height above the ground y_g at its x in state ``st`` [m]."""
    pos, _, _ = B.contact_kinematics(st.q, st.qd, body)
    return float(pos[k, 1] - terrain(pos[k, 0]))
