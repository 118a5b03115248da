"""Sensory processing (Fig. 5): the global angle, the global states and the
sensory inputs to the neurons (eq. 5, 20-26, 28).

Everything here is a function of one instant of the body (its 24 inertial
coordinates, the heel and toe positions, the ground forces and latches); the same
kernels (:mod:`taga_mj.jit`) serve both engines, compiled in the closed loop of
:mod:`taga_mj.sim.loop` and wrapped for Python by :class:`Sensory`. Angles follow
:mod:`taga_mj.model.body.segments` (reading angles): inertial, clockwise from the forward
horizontal, pi/2 vertical.

The pipeline, in the order :func:`sensory_block` runs it:

* COG and its velocity, eq. 20-21 (:func:`taga_mj.model.body.segments.center_of_gravity`).
* COP, eq. 22 (:func:`taga_mj.model.body.ground.center_of_pressure`), with the place of
  pressure x_r of each heel and toe chosen by ``cfg.sensory.cop_x`` (reading cop_x):
  its ``current`` x or its ``latched`` rest x.
* The global angle phi of the line from the COG to the COP, eq. 5, and its rate,
  eq. 23: the derivative of eq. 5 with the COP held fixed (reading phidot). phi < pi/2
  while the COG is behind the COP.
* Contact signals, eq. 24, with the ramp 1(x) of eq. 11 applied to sums of
  vertical forces and to the difference of the heels' x (reading ramp):
  ``s_r = 1(x_f1 - x_f2)`` compares the current x of the right heel (F_g1) and the
  left heel (F_g2).
* The six global states s_g1..s_g6 (eq. 25, Fig. 3) and the halves of the gait
  cycle s_rst, s_lst (eq. 26).
* The sensory inputs S_1..S_14, eq. 28.

Flight (no vertical ground force, the COP undefined): phi is held at pi/2 and
its rate at 0. Every use of phi in eq. 25 and 28 is multiplied by a global state
or by s_rst, s_lst, all of which contain s_ron or s_lon and so vanish in flight;
and at phi = pi/2, phidot = 0 each phi term (phi - pi/2, f(pi/2 - phi),
1(+-(phi - pi/2)), phidot) is itself zero. The hold therefore changes no
input: it only keeps the undefined angle out of the arithmetic (0 * nan = nan).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..body.segments import CONTACT_FOOT, N_SEG, TH, Geometry, cog, point_velocity
from ..frame import BodyFrame
from ..functions import RAMP_WIDTH, f1, ramp1
from ..body.ground import HEEL_L, HEEL_R, center_of_pressure, heel_pad, terrain_height
from ...jit import inline_kernel
from ...config.packing import (EXT0, EXT_AT, GROUND0, GROUND1, GROUND_AT, SENS0, SENS1,
                               SENS_AT as I, pack)
from ...config.params import Config

#: Names of the contact signals of eq. 24, in the order of :class:`ContactSignals`.
CONTACT_SIGNALS: tuple[str, ...] = ("s_ron", "s_roff", "s_lon", "s_loff", "s_r", "s_l")
#: Names of the global states of eq. 25 (Fig. 3).
GLOBAL_STATES: tuple[str, ...] = ("s_g1", "s_g2", "s_g3", "s_g4", "s_g5", "s_g6")
#: The quantities of :class:`GlobalAngle`, in the order of the ``angle`` work array.
ANGLE_FIELDS: tuple[str, ...] = ("phi", "phidot", "x_cg", "y_cg", "xd_cg", "yd_cg", "x_cp", "y_cp")
#: The position of each of them in the ``angle`` work array (and the record's ``angle``).
A_PHI, A_PHIDOT, A_X_CG, A_Y_CG, A_XD_CG, A_YD_CG, A_X_CP, A_Y_CP = range(len(ANGLE_FIELDS))
#: The position of each contact signal in the ``contact`` work array.
CS_RON, CS_ROFF, CS_LON, CS_LOFF, CS_R, CS_L = range(len(CONTACT_SIGNALS))
#: The ``s_g`` work array: the six global states of eq. 25, then the stance halves
#: s_rst, s_lst of eq. 26.
SG_FIELDS: tuple[str, ...] = GLOBAL_STATES + ("s_rst", "s_lst")
SG_RST, SG_LST = SG_FIELDS.index("s_rst"), SG_FIELDS.index("s_lst")

#: phi and phidot held in flight (see the module notes).
PHI_FLIGHT = math.pi / 2
PHIDOT_FLIGHT = 0.0

_HALF_PI = math.pi / 2
#: Reference angle of the HAT in S_1 (eq. 28): 0.55 pi, leaning 9 degrees forward.
HAT_REFERENCE = 0.55 * math.pi
#: sensory.cop_x codes in P (the order of SensoryParams.cop_x's choices).
COP_CURRENT, COP_LATCHED = 0, 1
#: Codes in P of the other readings of SensoryParams (each the order of its choices;
#: the first is taga-mj's): phidot (eq. 23), contact_ramp, ahead_ramp, phase_ramp
#: (1(x) in eq. 24-25), ahead_points (x_f1, x_f2 of eq. 24).
COP_FIXED, COP_MOVING = 0, 1
RAMP, STEP = 0, 1
AHEAD_HEELS, AHEAD_FEET = 0, 1


# -- eq. 20-23: the global angle -------------------------------------------------------

class GlobalAngle(NamedTuple):
    """COG, COP and the global angle at one instant.

    ``x_cp``, ``y_cp`` are nan in flight, where ``phi``, ``phidot`` hold
    :data:`PHI_FLIGHT`, :data:`PHIDOT_FLIGHT`.
    """

    phi: float
    phidot: float
    x_cg: float
    y_cg: float
    xd_cg: float
    yd_cg: float
    x_cp: float
    y_cp: float


@inline_kernel
def pressure_points(pos: np.ndarray, x_rest: np.ndarray, cop_x: float,
                    x_r: np.ndarray) -> None:
    """x_r of eq. 22 for each heel and toe, (4,), order CONTACTS (reading cop_x), into
    ``x_r``: ``cop_x`` = COP_CURRENT takes the point's current x, COP_LATCHED its
    latched rest x_ft (eq. 11; a free point's stale rest x is weighted by its zero
    force)."""
    for k in range(4):
        x_r[k] = x_rest[k] if cop_x == COP_LATCHED else pos[k, 0]


@inline_kernel
def global_angle_of(x_cg: float, y_cg: float, xd_cg: float, yd_cg: float,
                    x_cp: float, y_cp: float) -> tuple[float, float]:
    """The global angle phi (eq. 5) and its rate phidot (eq. 23).

    Notes:
      eq. 5: phi = acos[(x_cp - x_cg) / {(x_cp - x_cg)^2 + (y_cg - y_cp)^2}^(1/2)].
      eq. 23: phidot = {(y_cg - y_cp) xd_cg + (x_cp - x_cg) yd_cg}
      / {(x_cp - x_cg)^2 + (y_cp - y_cg)^2}, the derivative of eq. 5 with the COP
      held fixed (reading phidot). In flight (x_cp nan) returns (PHI_FLIGHT, PHIDOT_FLIGHT).
    """
    if x_cp != x_cp:  # nan: no vertical ground force
        return PHI_FLIGHT, PHIDOT_FLIGHT
    dx = x_cp - x_cg
    dy = y_cg - y_cp
    r2 = dx * dx + dy * dy
    c = dx / math.sqrt(r2)
    phi = math.acos(min(1.0, max(-1.0, c)))
    phidot = (dy * xd_cg + dx * yd_cg) / r2
    return phi, phidot


@inline_kernel
def cop_velocity(q: np.ndarray, qd: np.ndarray, pos: np.ndarray, F_g: np.ndarray,
                 x_rest: np.ndarray, x_r: np.ndarray, x_cp: float, cop_x: float,
                 g: np.ndarray, pad: float) -> tuple[float, float]:
    """(xd_cp, yd_cp), the rate of the COP of eq. 22, for the reading
    sensory.phidot = cop_moving (nan in flight); ``pad``: extensions.heel_pad_depth (ext. 4,
    not in the paper; 0: eq. 11).

    Notes:
      d/dt [sum F_k x_r,k / sum F_k] = sum {Fdot_k (x_r,k - x_cp) + F_k xdot_r,k} / sum F_k,
      with xdot_r,k the point's x velocity (cop_x current) or 0 (latched), and Fdot_k the
      rate of eq. 11's vertical force as printed through the penetration p (pdot =
      -ydot_k): k_g pdot 1(p) + (k_g p + b_g f(-ydot_k)) 1'(p) pdot. The damper's own
      rate b_g 1(p) d f(-ydot)/dt needs the accelerations, which the sensory block does
      not see: it is left out. yd_cp = y_g'(x_cp) xd_cp. With the heel pad (ext. 4) a heel's
      1(p) is h(p) 1(p) (:func:`taga_mj.model.body.ground.heel_pad`), and 1'(p) its
      derivative h'(p) 1(p) + h(p) 1'(p).
    """
    k_g, b_g = g[GROUND_AT.k_g], g[GROUND_AT.b_g]
    total = 0.0
    num = 0.0
    for k in range(4):
        F = F_g[k, 1]
        if F <= 0.0:
            continue
        seg = CONTACT_FOOT[k]
        rx = pos[k, 0] - q[seg]
        ry = pos[k, 1] - q[N_SEG + seg]
        vx, vy = point_velocity(qd[seg], qd[N_SEG + seg], qd[2 * N_SEG + seg], rx, ry)
        p = terrain_height(x_rest[k], g) - pos[k, 1]
        pdot = -vy
        ramp = ramp1(p)
        dramp = 1.0 / RAMP_WIDTH if 0.0 < p < RAMP_WIDTH else 0.0
        if pad > 0.0 and (k == HEEL_R or k == HEEL_L):      # ext. 4, the heel pad
            h, dh = heel_pad(p, pad)
            ramp, dramp = h * ramp, dh * ramp + h * dramp
        Fdot = k_g * pdot * ramp + (k_g * p + b_g * f1(-vy)) * dramp * pdot
        total += F
        num += Fdot * (x_r[k] - x_cp)
        if cop_x == COP_CURRENT:
            num += F * vx
    if total <= 0.0:
        return math.nan, math.nan
    xd_cp = num / total
    h = 1e-4
    slope = (terrain_height(x_cp + h, g) - terrain_height(x_cp - h, g)) / (2.0 * h)
    return xd_cp, slope * xd_cp


@inline_kernel
def moving_cop_correction(x_cg: float, y_cg: float, x_cp: float, y_cp: float,
                          xd_cp: float, yd_cp: float) -> float:
    """What the COP's motion adds to eq. 23's phidot (the full derivative of eq. 5):
    -{(x_cp - x_cg) yd_cp + (y_cg - y_cp) xd_cp} / r^2; 0 in flight."""
    if x_cp != x_cp:
        return 0.0
    dx = x_cp - x_cg
    dy = y_cg - y_cp
    return -(dx * yd_cp + dy * xd_cp) / (dx * dx + dy * dy)


# -- eq. 24-26: contact signals and global states --------------------------------------

@inline_kernel
def indicator(x: float, kind: float) -> float:
    """1(x) of eq. 24-25 under its reading: eq. 11's ramp (RAMP, reading ramp) or the
    unit step (STEP: 1 for x > 0, else 0)."""
    if kind == STEP:
        return 1.0 if x > 0.0 else 0.0
    return ramp1(x)

class ContactSignals(NamedTuple):
    """The foot contact signals of eq. 24, each in [0, 1]."""

    s_ron: float
    s_roff: float
    s_lon: float
    s_loff: float
    s_r: float
    s_l: float


@inline_kernel
def contact_signals(F_g: np.ndarray, pos: np.ndarray) -> ContactSignals:
    """Eq. 24 from the ground forces and heel/toe positions, each (4, 2), order CONTACTS.

    Notes:
      s_ron = 1(F_gy1 + F_gy3), s_roff = 1 - s_ron, s_lon = 1(F_gy2 + F_gy4),
      s_loff = 1 - s_lon, s_r = 1(x_f1 - x_f2), s_l = 1(x_f2 - x_f1) (reading ramp:
      the ramp of eq. 11 applied to force sums and to the heels' x difference).
    """
    return contact_signals_read(F_g, pos[0, 0] - pos[1, 0], RAMP, RAMP)


@inline_kernel
def contact_signals_read(F_g: np.ndarray, dx: float, contact_ramp: float,
                         ahead_ramp: float) -> ContactSignals:
    """Eq. 24 under its readings: ``dx`` = x_f1 - x_f2 (the heels, or the feet:
    sensory.ahead_points), ``contact_ramp`` and ``ahead_ramp`` the 1(x) of the force
    sums and of dx (:func:`indicator`: RAMP as reading ramp, or STEP).

    Notes:
      "s_ron = 1(F_gy1 + F_gy3), ..., s_r = 1(x_f1 - x_f2), s_l = 1(x_f2 - x_f1)" (eq. 24).
    """
    s_ron = indicator(F_g[0, 1] + F_g[2, 1], contact_ramp)
    s_lon = indicator(F_g[1, 1] + F_g[3, 1], contact_ramp)
    return ContactSignals(s_ron, 1.0 - s_ron, s_lon, 1.0 - s_lon, indicator(dx, ahead_ramp),
                          indicator(-dx, ahead_ramp))


@inline_kernel
def ahead_difference(q: np.ndarray, pos: np.ndarray, sp: np.ndarray) -> float:
    """x_f1 - x_f2 of eq. 24 (s_r, s_l) under ``sensory.ahead_points`` (``sp``: the
    packed sensory span): the heels (eq. 11's numbering) or the feet's centres x_7 - x_8."""
    if sp[I.ahead_points] == AHEAD_FEET:
        return q[CONTACT_FOOT[0]] - q[CONTACT_FOOT[1]]
    return pos[0, 0] - pos[1, 0]


@inline_kernel
def global_states(c: ContactSignals, phi: float) -> tuple[float, float, float, float, float, float]:
    """The six global states s_g1..s_g6 of eq. 25 (Fig. 3).

    Notes:
      s_g1 = s_ron s_lon s_r, s_g2 = s_ron s_loff 1(pi/2 - phi),
      s_g3 = s_ron s_loff 1(phi - pi/2), s_g4 = s_lon s_ron s_l,
      s_g5 = s_lon s_roff 1(pi/2 - phi), s_g6 = s_lon s_roff 1(phi - pi/2).
    """
    return global_states_read(c, phi, RAMP)


@inline_kernel
def global_states_read(c: ContactSignals, phi: float,
                       phase_ramp: float) -> tuple[float, float, float, float, float, float]:
    """Eq. 25 with the 1(x) of 1(pi/2 - phi), 1(phi - pi/2) read as ``phase_ramp``
    (:func:`indicator`: eq. 11's ramp, reading ramp, or the unit step)."""
    early = indicator(_HALF_PI - phi, phase_ramp)
    late = indicator(phi - _HALF_PI, phase_ramp)
    r_single = c.s_ron * c.s_loff
    l_single = c.s_lon * c.s_roff
    return (c.s_ron * c.s_lon * c.s_r, r_single * early, r_single * late,
            c.s_lon * c.s_ron * c.s_l, l_single * early, l_single * late)


@inline_kernel
def stance_halves(s_g) -> tuple[float, float]:
    """(s_rst, s_lst) of eq. 26: s_rst = s_g1 + s_g2 + s_g3, s_lst = s_g4 + s_g5 + s_g6."""
    return s_g[0] + s_g[1] + s_g[2], s_g[3] + s_g[4] + s_g[5]


# -- eq. 28: sensory inputs --------------------------------------------------------------

@inline_kernel
def sensory_inputs(theta: np.ndarray, dtheta: np.ndarray, phi: float, phidot: float,
                   c: ContactSignals, s_g, s_rst: float, s_lst: float, sp: np.ndarray,
                   S: np.ndarray) -> None:
    """The sensory inputs S_1..S_14 of eq. 28, order :data:`taga_mj.model.neural.rhythm.NEURONS`,
    into ``S`` (14,).

    Args:
      theta, dtheta: the 8 inertial angles and rates (paper theta_1..theta_8).
      sp: the packed sensory parameters (q1..q8, theta_f0, then the readings).
    Notes:
      Eq. 28 as printed, with the foot's neutral angle ``theta_f0`` (0.9948,
      reading foot_triangle); it is exactly left-right symmetric.
    """
    th1, th2, th3, th4, th5, th6, th7, th8 = theta
    dth1 = dtheta[0]
    g1, g2, g3, g4, g5, g6 = s_g
    q1, q2, q3, q4 = sp[I.q1], sp[I.q2], sp[I.q3], sp[I.q4]
    q5, q6, q7, q8 = sp[I.q5], sp[I.q6], sp[I.q7], sp[I.q8]
    theta_f0 = sp[I.theta_f0]
    dphi = phi - _HALF_PI
    fphi = f1(_HALF_PI - phi)
    S1 = -q1 * (th1 - HAT_REFERENCE) - q2 * dth1
    S3 = q3 * (th3 - _HALF_PI) + s_lst * q4 * (th5 - _HALF_PI) + (s_rst - s_lst) * q5 * dphi
    S5 = q3 * (th4 - _HALF_PI) + s_rst * q4 * (th6 - _HALF_PI) + (s_lst - s_rst) * q5 * dphi
    S7 = q4 * (th5 - _HALF_PI) + (-s_rst + s_lst) * q5 * fphi
    S9 = q4 * (th6 - _HALF_PI) + (-s_lst + s_rst) * q5 * fphi
    S11 = (c.s_roff * q6 * (th7 - theta_f0) - s_rst * q4 * (th5 - _HALF_PI)
           - (s_rst + g5 + g6) * q5 * dphi - g4 * q5 * fphi
           - (g1 * q7 + g3 * q8) * phidot)
    S13 = (c.s_loff * q6 * (th8 - theta_f0) - s_lst * q4 * (th6 - _HALF_PI)
           - (s_lst + g2 + g3) * q5 * dphi - g1 * q5 * fphi
           - (g4 * q7 + g6 * q8) * phidot)
    S[0], S[1], S[2], S[3], S[4], S[5], S[6] = S1, -S1, S3, -S3, S5, -S5, S7
    S[7], S[8], S[9], S[10], S[11], S[12], S[13] = -S7, S9, -S9, S11, -S11, S13, -S13


# -- the whole block -------------------------------------------------------------------

@inline_kernel
def sensory_block(q: np.ndarray, qd: np.ndarray, feet: tuple, mass: np.ndarray,
                  P: np.ndarray, out: tuple) -> None:
    """The sensory block of Fig. 5 at one instant, into the work arrays.

    Args:
      q, qd: (24,) the body; feet: (pos, F_g, x_rest), the heel/toe positions and ground
        forces (4, 2) and the latched rest points (4,); mass: (8,); P: the packed
        parameters.
      out: (angle, contact, s_g, S, x_r), written: angle (8,) :data:`ANGLE_FIELDS` (eq.
        5, 20-23); contact (6,) :data:`CONTACT_SIGNALS` (eq. 24); s_g (8,)
        :data:`SG_FIELDS`, the six global states (eq. 25) then s_rst, s_lst (eq. 26); S
        (14,) eq. 28; x_r (4,) the places of pressure of eq. 22.
    """
    pos, F_g, x_rest = feet
    angle, contact, s_g, S, x_r = out
    sp = P[SENS0:SENS1]
    g = P[GROUND0:GROUND1]
    x_cg, y_cg = cog(q, mass)
    xd_cg, yd_cg = cog(qd, mass)
    pressure_points(pos, x_rest, sp[I.cop_x], x_r)
    x_cp, y_cp = center_of_pressure(F_g, x_r, g)
    phi, phidot = global_angle_of(x_cg, y_cg, xd_cg, yd_cg, x_cp, y_cp)
    if sp[I.phidot] == COP_MOVING:
        xd_cp, yd_cp = cop_velocity(q, qd, pos, F_g, x_rest, x_r, x_cp, sp[I.cop_x], g,
                                    P[EXT0 + EXT_AT.heel_pad_depth])
        phidot += moving_cop_correction(x_cg, y_cg, x_cp, y_cp, xd_cp, yd_cp)
    angle[A_PHI], angle[A_PHIDOT], angle[A_X_CG], angle[A_Y_CG] = phi, phidot, x_cg, y_cg
    angle[A_XD_CG], angle[A_YD_CG], angle[A_X_CP], angle[A_Y_CP] = xd_cg, yd_cg, x_cp, y_cp
    dx = ahead_difference(q, pos, sp)
    c = contact_signals_read(F_g, dx, sp[I.contact_ramp], sp[I.ahead_ramp])
    for k in range(6):
        contact[k] = c[k]
    gs = global_states_read(c, phi, sp[I.phase_ramp])
    for k in range(6):
        s_g[k] = gs[k]
    s_rst, s_lst = stance_halves(gs)
    s_g[SG_RST], s_g[SG_LST] = s_rst, s_lst
    sensory_inputs(q[2 * N_SEG:], qd[2 * N_SEG:], phi, phidot, c, gs, s_rst, s_lst, sp, S)


class SensoryState(NamedTuple):
    """Everything the sensory block computes at one instant (see :class:`Sensory`);
    ``theta``, ``dtheta`` are the 8 inertial angles and rates it read."""

    theta: list[float]
    dtheta: list[float]
    angle: GlobalAngle
    contact: ContactSignals
    s_g: tuple[float, ...]
    s_rst: float
    s_lst: float
    S: list[float]


class Sensory:
    """The sensory block of Fig. 5 (:func:`sensory_block`) for Python callers, from a
    :class:`BodyFrame`. Built once per configuration."""

    def __init__(self, cfg: Config):
        self.geom = Geometry.from_params(cfg.body)
        self.P = pack(cfg)

    def __call__(self, frame: BodyFrame) -> SensoryState:
        angle, contact, s_g, S, x_r = (np.empty(8), np.empty(6), np.empty(8), np.empty(14),
                                       np.empty(4))
        feet = (np.asarray(frame.pos, float), np.asarray(frame.F_g, float),
                np.asarray(frame.latch.x_rest, float))
        sensory_block(np.asarray(frame.q, float), np.asarray(frame.qd, float), feet,
                      self.geom.mass, self.P, (angle, contact, s_g, S, x_r))
        return SensoryState(frame.q[TH].tolist(), frame.qd[TH].tolist(),
                            GlobalAngle(*angle.tolist()), ContactSignals(*contact.tolist()),
                            tuple(s_g[:SG_RST].tolist()), float(s_g[SG_RST]), float(s_g[SG_LST]),
                            S.tolist())

    def global_angle(self, frame: BodyFrame) -> GlobalAngle:
        """COG (eq. 20), its velocity (eq. 21), COP (eq. 22), phi (eq. 5), phidot (eq. 23)."""
        return self(frame).angle
