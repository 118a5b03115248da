"""Clinical conventions: the paper's inertial angles, joint torques and ground forces
as the angles, moments, powers and ground reaction forces of clinical gait analysis,
the conversion written once.

Conventions (the conversion from the paper's inertial angles, written once)
--------------------------------------------------------------------------
The paper's theta_i is clockwise from the forward horizontal, pi/2 vertical, the
segment axis (cos, -sin) running proximal -> distal (:mod:`taga_mj.model.body.segments`).
Clinical angles, in degrees:

* **Segment angles** (Fig. 14A). Thigh and shank: inclination from the vertical,
  positive with the distal end forward, ``90 - theta``. Foot: pitch, positive toe
  up, ``theta_f0 - theta`` with theta_f0 = pi/2 - ``passive.ankle_neutral``
  (0.9948, the foot angle of eq. 28): 0 is the foot at the 0-degree ankle with a
  vertical shank; the printed alphas make the sole flat 0.57 deg toe-up of that
  (theta 0.9849, reading foot_neutral). HAT and pelvis: forward lean / anterior tilt,
  positive with the upper end forward, ``theta - 90``.
* **Joint angles.** Hip flexion = thigh inclination + pelvis tilt =
  ``theta_pelvis - theta_thigh`` (the thigh against the pelvis); knee flexion =
  ``theta_shank - theta_thigh``; ankle dorsiflexion = ``theta_shank - theta_foot -
  ankle_neutral`` (= foot pitch - shank inclination; 0 = shank vertical with the
  foot at 0.9948, eq. 12's 0.5760 = pi/2 - 0.9948); trunk flexion =
  ``theta_hat - theta_pelvis``. These are :func:`taga_mj.model.body.passive.joint_angles`'
  d_j with the signs and offset of clinical gait analysis. The human data's 0 is
  each subject's own neutral standing posture (Visual3D), and its hip angle
  includes the pelvis' anatomical tilt (about 15 deg in the lab frame); the
  model's pelvis rests near 0.55 pi (9 deg anterior tilt, eq. 30), which its hip
  angle likewise includes.
* **Joint moments** are the net internal joint torques T_a + T_p (eq. 10's only
  torques at a joint) per kg of body mass. The paper plots extensor positive
  (Fig. 13, :data:`taga_mj.model.body.segments.JOINTS`); clinical (and the human data) is hip
  flexor, knee extensor, ankle plantarflexor positive. :data:`CLINICAL_MOMENT_SIGN`
  converts: hip -1, knee +1, ankle +1 (plantarflexor = extensor); the trunk keeps
  extensor positive.
* **Joint powers** per kg, positive = generation: P_j = sum_i C_ij T_j
  dtheta_i/dt with C = :data:`taga_mj.model.body.segments.JOINT_TORQUE_MAP` (the rate of work of
  joint torque j on the two segments it joins).
* **Ground reaction forces** per foot (heel + toe) in body weights (total mass
  times g of the configuration); x = fore-aft, positive forward (propulsive),
  y = vertical.
"""

from __future__ import annotations

import math

import numpy as np

from ..config.params import Config
from ..model.body import segments as B
from ..model.body.passive import joint_angles
from .gait import FEET, SIDES, side_segment


#: Clinical sign of each joint's moment relative to the paper's extensor-positive
#: torque (see the module docstring).
CLINICAL_MOMENT_SIGN: dict[str, float] = {"trunk": 1.0, "hip": -1.0, "knee": 1.0, "ankle": 1.0}
MOMENT_POSITIVE: dict[str, str] = {"trunk": "extensor", "hip": "flexor", "knee": "extensor",
                                   "ankle": "plantarflexor"}

#: Each side's leg segments (:func:`taga_mj.analysis.gait.side_segment`).
_SIDE_SEG = {s: {part: side_segment(part, s) for part in ("thigh", "shank", "foot")}
             for s in SIDES}


def neutral_foot_angle(cfg: Config) -> float:
    """theta_f0 = pi/2 - ankle_neutral: the foot angle of a 0-degree ankle with a
    vertical shank (0.9948 for eq. 12's 0.5760)."""
    return math.pi / 2 - cfg.passive.ankle_neutral


def segment_angles(theta: np.ndarray, cfg: Config) -> dict[str, np.ndarray]:
    """Clinical segment angles [deg] from inertial angles theta (..., 8).

    Returns hat (forward lean), pelvis (anterior tilt), thigh_r/l, shank_r/l
    (inclination, distal end forward positive), foot_r/l (pitch, toe up positive).
    """
    th = np.asarray(theta, dtype=float)
    deg = np.degrees
    out = {"hat": deg(th[..., B.HAT] - math.pi / 2),
           "pelvis": deg(th[..., B.PELVIS] - math.pi / 2)}
    f0 = neutral_foot_angle(cfg)
    for s, seg in _SIDE_SEG.items():
        out[f"thigh_{s}"] = deg(math.pi / 2 - th[..., seg["thigh"]])
        out[f"shank_{s}"] = deg(math.pi / 2 - th[..., seg["shank"]])
        out[f"foot_{s}"] = deg(f0 - th[..., seg["foot"]])
    return out


def relative_angles(theta: np.ndarray) -> np.ndarray:
    """(..., 7) the joint angles d_j of eq. 12 (:func:`taga_mj.model.body.passive.joint_angles`)
    of inertial angles theta (..., 8), at every instant."""
    th = np.asarray(theta, dtype=float)
    flat = th.reshape(-1, B.N_SEG)
    d = np.array([joint_angles(x) for x in flat]).reshape(th.shape[:-1] + (B.N_JOINT,))
    return d


def clinical_joint_angles(theta: np.ndarray, cfg: Config) -> dict[str, np.ndarray]:
    """Clinical joint angles [deg] from inertial angles theta (..., 8): trunk (flexion),
    hip_r/l (flexion), knee_r/l (flexion), ankle_r/l (dorsiflexion): eq. 12's d_j
    (:func:`relative_angles`) with the signs and offset of the module docstring."""
    d = relative_angles(theta)
    deg = np.degrees
    a0 = cfg.passive.ankle_neutral
    j = B.JOINTS.index
    out = {"trunk": deg(d[..., j("trunk")])}
    for s in SIDES:
        out[f"hip_{s}"] = deg(d[..., j(f"hip_{s}")])
        out[f"knee_{s}"] = deg(-d[..., j(f"knee_{s}")])
        out[f"ankle_{s}"] = deg(d[..., j(f"ankle_{s}")] - a0)
    return out


def _joint_kind(name: str) -> str:
    return name.split("_")[0]


def clinical_moments(T: np.ndarray, mass: float) -> dict[str, np.ndarray]:
    """Joint moments [N m/kg] in clinical signs from extensor-positive joint torques
    T (..., 7) (order :data:`taga_mj.model.body.segments.JOINTS`): trunk extensor +, hip flexor +,
    knee extensor +, ankle plantarflexor +."""
    T = np.asarray(T, dtype=float)
    return {j: CLINICAL_MOMENT_SIGN[_joint_kind(j)] * T[..., k] / mass
            for k, j in enumerate(B.JOINTS)}


def joint_powers(T: np.ndarray, dtheta: np.ndarray, mass: float) -> dict[str, np.ndarray]:
    """Joint powers [W/kg], positive = generation: P_j = T_j sum_i C_ij dtheta_i
    (C = JOINT_TORQUE_MAP), from joint torques (..., 7) and segment rates (..., 8)."""
    rate = np.asarray(dtheta, dtype=float) @ B.JOINT_TORQUE_MAP      # (..., 7)
    P = np.asarray(T, dtype=float) * rate / mass
    return {j: P[..., k] for k, j in enumerate(B.JOINTS)}


def foot_grf(F_g: np.ndarray, weight: float) -> dict[str, np.ndarray]:
    """Ground reaction force of each foot (heel + toe) in body weights, from F_g
    (n, 4, 2): {"r": (n, 2), "l": (n, 2)}, columns fore-aft (+forward), vertical."""
    F = np.asarray(F_g, dtype=float)
    return {s: (F[:, FEET[s][0]] + F[:, FEET[s][1]]) / weight for s in SIDES}


def leg_length(cfg: Config) -> float:
    """The model's leg length [m]: hip joint to sole standing straight (thigh and
    shank vertical, foot at the neutral angle theta_f0): 2 l_t + 2 l_s + the
    ankle's height above the lower of heel and toe."""
    off = B.foot_offsets(neutral_foot_angle(cfg), cfg.body)
    ankle_h = off["ankle"][1] - min(off["heel"][1], off["toe"][1])
    b = cfg.body
    return 2 * b.l_t + 2 * b.l_s + float(ankle_h)
