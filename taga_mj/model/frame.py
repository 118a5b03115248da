"""What the neural system sees of the body: the body frame of one instant (Fig. 5's
arrows from the musculo-skeletal system to the neural system).

An engine turns forces into motion; the controllers (:mod:`taga_mj.model.neural`) and
the analyses see the body only through this engine-neutral frame: the 24 inertial
coordinates of :mod:`taga_mj.model.body.segments` and their rates, the heel and toe
kinematics, the ground forces (eq. 11) and the passive torques (eq. 12).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .body.ground import ContactLatch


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
