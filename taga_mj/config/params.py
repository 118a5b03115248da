"""The paper's parameters (Appendix, lists J(a)-(f) and K), their validation and
overrides.

Every number of Taga (1995), Appendix J and K, lives here once, in a frozen
dataclass whose fields are named after the paper's symbols. The readings of the
printed text (``docs/readings.md``) are applied and each correction cites its reading by
name ("reading adaptation"). Derived quantities (the positions and velocities of the segments
other than the pelvis, list K) are computed in :mod:`taga_mj.model.body.segments`, never typed in.

Configurations:

* ``paper_config()`` returns the published values exactly.
* :func:`apply_overrides` changes values by key (``group.name``), validating every
  key: an unknown key, a wrong type, a non-finite or physically impossible value is
  refused with a :class:`~taga_mj.errors.ConfigError` naming the key and the allowed
  range. Named configurations and TOML files are read by :mod:`taga_mj.config.load`;
  the packed parameter vector of the compiled loop is :mod:`taga_mj.config.packing`.

Units are SI throughout (kg, m, s, rad, N, N m).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..errors import ConfigError


# -- field constraints -------------------------------------------------------
# Each field carries its allowed range in its metadata; no field has a default
# (STYLE: no silent physical defaults).

def _positive(doc: str) -> Any:
    return field(metadata={"kind": "real", "min": 0.0, "min_open": True, "doc": doc})


def _nonneg(doc: str) -> Any:
    return field(metadata={"kind": "real", "min": 0.0, "min_open": False, "doc": doc})


def _real(doc: str) -> Any:
    return field(metadata={"kind": "real", "doc": doc})


def _bounded(lo: float, hi: float, doc: str) -> Any:
    return field(metadata={"kind": "real", "min": lo, "min_open": False, "max": hi, "doc": doc})


def _choice(choices: tuple[str, ...], doc: str) -> Any:
    return field(metadata={"kind": "choice", "choices": choices, "doc": doc})


# -- J(a): body, passive joints, muscles, ground ------------------------------

@dataclass(frozen=True)
class BodyParams:
    """Segment parameters, list J(a) (eq. 10, 13).

    Lengths ``l_*`` are centre-of-mass-to-joint half-lengths (reading thigh_inertia): thigh and
    shank are ``2 l_t = 2 l_s = 0.4`` m long. ``l_H1`` is the HAT's upper half, for
    drawing only. The foot is a triangle (reading foot_triangle): centre to ankle ``l_f1``,
    to heel ``l_f2``, to toe ``l_f3``, with angles ``alpha1``, ``alpha2``.
    """

    m_H: float = _positive("HAT mass [kg]")
    l_H1: float = _positive("HAT centre to top [m] (drawing only)")
    l_H2: float = _positive("HAT centre to trunk joint [m]")
    I_H: float = _positive("HAT moment of inertia [kg m^2]")
    m_p: float = _positive("pelvis mass [kg]")
    l_p: float = _positive("pelvis centre to trunk joint and to hips [m]")
    I_p: float = _positive("pelvis moment of inertia [kg m^2]")
    m_t: float = _positive("thigh mass [kg]")
    l_t: float = _positive("thigh half-length [m]")
    I_t: float = _positive("thigh moment of inertia [kg m^2] (printed 'l_t', reading thigh_inertia)")
    m_s: float = _positive("shank mass [kg]")
    l_s: float = _positive("shank half-length [m]")
    I_s: float = _positive("shank moment of inertia [kg m^2]")
    m_f: float = _positive("foot mass [kg]")
    l_f1: float = _positive("foot centre to ankle [m]")
    l_f2: float = _positive("foot centre to heel [m]")
    l_f3: float = _positive("foot centre to toe [m]")
    alpha1: float = _bounded(0.0, math.pi, "foot angle alpha_1 [rad] (heel)")
    alpha2: float = _bounded(0.0, math.pi, "foot angle alpha_2 [rad] (toe)")
    I_f: float = _positive("foot moment of inertia [kg m^2]")
    g: float = _nonneg("gravitational acceleration [m/s^2]")


@dataclass(frozen=True)
class PassiveParams:
    """Passive joint structures, eq. 12 (list J(a)).

    ``ankle_neutral`` is the 0.5760 printed in eq. 12 (= pi/2 - 0.9948, reading foot_neutral;
    the alternative reading is 0.5859 = pi/2 - 0.9849).
    """

    k1: float = _nonneg("elastic limit coefficient k_1 [N m/rad]")
    k2: float = _nonneg("elastic limit coefficient k_2 (hips) [N m/rad]")
    b1: float = _nonneg("trunk viscosity b_1 [N m s/rad]")
    b2: float = _nonneg("hip/knee/ankle viscosity b_2 [N m s/rad]")
    b3: float = _nonneg("limit viscosity b_3 [N m s/rad^2]")
    b4: float = _nonneg("knee hyperextension viscosity b_4 [N m s/rad^2]")
    ankle_neutral: float = _bounded(-math.pi, math.pi, "neutral ankle angle theta_s - theta_f [rad]")
    knee_flex_limit: str = _choice(("plus", "printed"),
                                   "sign of T_p4's last term, eq. 12 (reading knee_flex_limit): '+ k1 f(theta5 - "
                                   "theta3 - 5pi/6)' as in T_p5 (plus), or '- k1 ...' as printed")


@dataclass(frozen=True)
class MuscleParams:
    """Double-joint muscle ratios of eq. 15 (printed e_1..e_3 in J(a), reading epsilons)."""

    eps1: float = _nonneg("rectus femoris knee/hip ratio epsilon_1")
    eps2: float = _nonneg("hamstrings knee/hip ratio epsilon_2")
    eps3: float = _nonneg("gastrocnemius knee/ankle ratio epsilon_3")
    second_Ta5: str = _choice(("T_a6", "printed"),
                              "eq. 15's second 'T_a5 = T_m16 - T_m15 + T_m19' (reading second_Ta5): T_a6 "
                              "(the right ankle), or as printed: a repeated T_a5, the first kept, "
                              "and no T_a6 (the right ankle without active torque)")


@dataclass(frozen=True)
class GroundParams:
    """Ground contact, eq. 11 (list J(a)), and the terrain profile y_g(x).

    ``terrain`` selects y_g(x) (see :mod:`taga_mj.model.body.ground`): ``flat`` (y = height),
    ``slope`` (y = height + tan(slope) (x - x0) beyond x0), ``step`` (y = height
    below x0, height + amplitude beyond), ``sine`` (height + amplitude
    sin(2 pi (x - x0) / wavelength) beyond x0) or ``bumps`` (random bumps beyond x0:
    heights drawn in [0, amplitude] every wavelength, from ``seed``, joined linearly).
    """

    k_g: float = _positive("ground stiffness [N/m]")
    b_g: float = _nonneg("ground viscosity [N s/m]")
    terrain: str = _choice(("flat", "slope", "step", "sine", "bumps"), "terrain profile y_g(x)")
    height: float = _real("terrain base height [m]")
    slope: float = _bounded(-0.5, 0.5, "terrain slope angle [rad] (kind 'slope')")
    amplitude: float = _real("terrain step height, sine amplitude or largest bump [m]")
    wavelength: float = _positive("terrain sine wavelength or bump spacing [m]")
    x0: float = _real("x where the profile departs from flat [m]")
    damping: str = _choice(("one-sided", "two-sided"),
                           "vertical damper of eq. 11: one-sided b_g f(-ydot) as printed, or "
                           "two-sided -b_g ydot with the normal force clamped at 0 (MuJoCo's "
                           "soft contact; contact diagnosis)")
    spring_ramp: str = _choice(("linear", "square"),
                               "vertical spring of eq. 11: k_g 1(p) p as printed, or "
                               "k_g 1(p)^2 p (MuJoCo's impedance ramp; contact diagnosis)")
    tangential: str = _choice(("latched", "viscous"),
                              "horizontal force of eq. 11: the spring to the latched point as "
                              "printed, or a viscous damper -b_t xdot (contact diagnosis)")
    b_t: float = _nonneg("viscosity of the 'viscous' tangential model [N s/m]")
    seed: float = _bounded(0.0, 1e6, "seed of the random bumps (kind 'bumps')")
    latch: str = _choice(("point", "foot"),
                         "when eq. 11's rest points are reset ('reset each time the heels and/or "
                         "the toes touch the ground'): point, each heel or toe at its own "
                         "touchdown, released as soon as it rises above its rest point; or "
                         "foot, a point keeps its rest point until both heel and toe of its "
                         "foot are off the ground")


@dataclass(frozen=True)
class MujocoContactParams:
    """The MJCF's own soft contact and joint limits (the ``mujoco`` contact mode; not
    the paper's: see models/README.md). Compiled into scene.xml and taga8.xml by
    :mod:`taga_mj.model.body.mjcf`; the paper-exact mode disables both mechanisms.

    The contact's solref is derived from eq. 11's k_g and b_g (scaled by MuJoCo's
    inverse weight so that the normal force approaches k_g s^2 r + b_g s v), the
    limits' solreflimit from eq. 12's k1, k2, b3, b4; these values say how far the
    MuJoCo model departs from that derivation. As published (the ``paper`` and
    ``default`` configurations): factor 1, the ramp of eq. 11, Coulomb friction 1.
    """

    friction: float = _bounded(1e-3, 1e3, "Coulomb friction coefficient of the heel and toe "
                               "contacts (eq. 11 has no friction limit)")
    damping_scale: float = _bounded(0.0, 10.0, "factor on b_g in the contact's solref damping "
                                    "(MuJoCo's damper acts in both directions, eq. 11's only "
                                    "in compression)")
    ramp_width: float = _bounded(1e-4, 0.05, "penetration over which the contact's impedance "
                                 "ramps to full strength (solimp width) [m]; eq. 11's ramp is "
                                 "0.01")
    friction_rate: float = _bounded(1e-3, 1.0, "fraction of a stuck contact's tangential "
                                    "velocity removed per time step (solreffriction)")
    friction_damping: float = _bounded(0.0, 1e6, "rate at which a stuck contact's tangential "
                                       "velocity is damped [1/s] (solreffriction), a "
                                       "property of the contact whatever the step; 0: "
                                       "friction_rate / sim.dt, a rate per step")
    limit_width: float = _bounded(1e-3, 0.5, "angle over which a joint limit's damping ramps "
                                  "up (solimplimit width) [rad], standing in for eq. 12's "
                                  "b3 f(excess) w")
    radius: float = _bounded(1e-4, 0.05, "radius of the heel and toe contact spheres [m] (the "
                             "collision floor lies this much below y_g, so a sphere touches "
                             "it when its centre, the heel or toe point, reaches y_g)")


# -- J(b)-(f): neural system -------------------------------------------------

@dataclass(frozen=True)
class OscillatorParams:
    """Neural oscillator parameters, list J(b) (eq. 8).

    Neurons 1-2 are the trunk oscillator, 3-14 the limbs. The second printed
    ``tau_i = 1/1.494`` is tau'_i, the adaptation time constant (reading tau_limb_line), and
    eq. 8 reads tau'_i dv_i/dt = -v_i + f(u_i) (reading adaptation); ``tau_limb_line`` and
    ``adaptation`` select the readings as printed (see
    :func:`taga_mj.model.neural.rhythm.time_constants`).
    """

    tau_trunk: float = _positive("tau_1 = tau_2 [s]")
    tau_limb: float = _positive("tau_i, i = 3..14 [s]")
    tau_prime_trunk: float = _positive("tau'_1 = tau'_2 [s]")
    tau_prime_limb: float = _positive("tau'_i, i = 3..14 [s]")
    w_flex_ext: float = _real("w0_{2i-1,2i} = w0_{2i,2i-1}, mutual inhibition within an oscillator")
    beta: float = _nonneg("adaptation coefficient beta")
    u0: float = _real("tonic input u_0")
    adaptation: str = _choice(("tau_prime", "unit", "tau"),
                              "time constant of eq. 8's adaptation equation (reading adaptation): tau'_i "
                              "dv_i/dt (tau_prime), 'dv_i/dt = -v_i + f(u_i)' as eq. 8 prints it "
                              "(unit: 1 s), or 'tau_i dv_i/dt' as eq. 4 prints it (tau)")
    tau_limb_line: str = _choice(("first", "second"),
                                 "which printed 'tau_i (i = 3, 14)' of J(b) is the limbs' tau "
                                 "(reading tau_limb_line): the first, 1/18 (the second being tau'_i), or the "
                                 "second, 1/1.494, as printed (tau_limb = tau_prime_limb)")


@dataclass(frozen=True)
class ConnectionParams:
    """Strength of the neural connections, list J(c) (eq. 8 and 27)."""

    w_hip_lr: float = _real("w0_35 = w0_53 = w0_46 = w0_64 (left-right hips)")
    w_knee_lr: float = _real("w0_79 = w0_97 = w0_810 = w0_108 (left-right knees)")
    w_ankle_lr: float = _real("w0_1113 = w0_1311 = w0_1214 = w0_1412 (left-right ankles)")
    w_trunk_hip: float = _real("w0_24 = w0_26 (hip extensors to trunk extensor)")
    w1: float = _real("state-dependent coupling strength w_1 (eq. 27)")
    w2: float = _real("state-dependent coupling strength w_2 (eq. 27)")


def _p(i: int) -> Any:
    return _real(f"rhythmic force coefficient p_{i} (eq. 29)")


@dataclass(frozen=True)
class RhythmicParams:
    """Coefficients of the rhythmic force controller, list J(d) (eq. 29) [N m]."""

    p1: float = _p(1)
    p2: float = _p(2)
    p3: float = _p(3)
    p4: float = _p(4)
    p5: float = _p(5)
    p6: float = _p(6)
    p7: float = _p(7)
    p8: float = _p(8)
    p9: float = _p(9)
    p10: float = _p(10)
    p11: float = _p(11)
    p12: float = _p(12)
    p13: float = _p(13)
    p14: float = _p(14)
    p15: float = _p(15)
    p16: float = _p(16)
    p17: float = _p(17)
    p18: float = _p(18)
    right_contact: str = _choice(("s_ron", "printed"),
                                 "contact signal of eq. 29's right-limb terms T_mr3, T_mr4, T_mr7, "
                                 "T_mr8, T_mr12, T_mr15, T_mr16 (reading right_contact): s_ron, or s_lon as "
                                 "printed")


def _q(i: int) -> Any:
    return _real(f"sensory input strength q_{i} (eq. 28)")


@dataclass(frozen=True)
class SensoryParams:
    """Strength of the sensory inputs, list J(e) (eq. 28), and the readings that
    eq. 22-25 and 28 leave open (each choice's first value is taga-mj's; all are run
    by :mod:`taga_mj.studies.readings`).

    ``theta_f0`` is the neutral foot angle 0.9948 printed in eq. 28 (reading foot_neutral;
    alternative 0.9849). ``cop_x`` chooses x_r of eq. 22 (reading cop_x): the contact
    point's ``current`` x or its ``latched`` rest x. ``phidot``: eq. 23 with the COP
    held fixed (as printed) or moving. ``contact_ramp``, ``ahead_ramp``,
    ``phase_ramp``: the 1(x) of eq. 24's force sums, of its x_f1 - x_f2 and of eq. 25's
    phi terms as eq. 11's ramp (reading ramp) or the unit step. ``ahead_points``: the
    heels or the feet's centres as x_f1, x_f2 in eq. 24.
    """

    q1: float = _q(1)
    q2: float = _q(2)
    q3: float = _q(3)
    q4: float = _q(4)
    q5: float = _q(5)
    q6: float = _q(6)
    q7: float = _q(7)
    q8: float = _q(8)
    theta_f0: float = _bounded(0.0, math.pi, "neutral foot angle in eq. 28 [rad]")
    cop_x: str = _choice(("current", "latched"), "x_r of eq. 22")
    phidot: str = _choice(("cop_fixed", "cop_moving"),
                          "eq. 23's phidot (reading phidot): the derivative of eq. 5 with the COP held "
                          "fixed, as printed, or the full derivative with the COP's motion")
    contact_ramp: str = _choice(("ramp", "step"),
                                "1(x) of eq. 24's s_ron, s_lon (reading ramp): eq. 11's ramp, full "
                                "at a force sum of 0.01 N, or the unit step 1(x > 0)")
    ahead_ramp: str = _choice(("ramp", "step"),
                              "1(x) of eq. 24's s_r, s_l (reading ramp): eq. 11's ramp, full at "
                              "0.01 m, or the unit step")
    ahead_points: str = _choice(("heels", "feet"),
                                "x_f1, x_f2 of eq. 24's s_r = 1(x_f1 - x_f2): the heels (eq. 11's "
                                "x_f1, x_f2), or the feet's centres x_7, x_8")
    phase_ramp: str = _choice(("ramp", "step"),
                              "1(x) of eq. 25's 1(pi/2 - phi), 1(phi - pi/2) (reading ramp): eq. "
                              "11's ramp, full at 0.01 rad, or the unit step")


def _pi(i: int) -> Any:
    return _real(f"impedance parameter p_i{i} (eq. 30)")


@dataclass(frozen=True)
class ImpedanceParams:
    """Impedance parameters, list J(f) (eq. 30): stiffness [N m/rad], viscosity [N m s/rad]."""

    pi1: float = _pi(1)
    pi2: float = _pi(2)
    pi3: float = _pi(3)
    pi4: float = _pi(4)
    pi5: float = _pi(5)
    pi6: float = _pi(6)
    pi7: float = _pi(7)


@dataclass(frozen=True)
class PostureParams:
    """A posture term for quiet standing, **not in Taga (1995)**: stiffness and
    viscosity of the knees and ankles of each limb while its foot is on the ground. The
    paper (section 3.2.3): "In case there is no output from the neural rhythm generator
    and both limbs touch the ground, the model could maintain a standing posture by
    increasing the stiffness and viscosity at all of the joints". Eq. 30 alone cannot:
    its knee and ankle terms act in the limb's half of the cycle (s_rst, s_lst), which
    is zero in quiet double stance, and the ankles have viscosity only, so the upright
    body buckles at the knees (``taga-mj experiment standing``). Every gain 0 (all
    shipped configurations) is the paper's model, bit for bit; a change of a gain at a
    given time (an experiment's ``[[change]]``, a descending command) turns it off or on
    during a run (:func:`taga_mj.model.neural.motor.posture_torques`)."""

    k_knee: float = _nonneg("knee stiffness [N m/rad] while the foot is on the ground "
                            "(0: off, the paper)")
    b_knee: float = _nonneg("knee viscosity [N m s/rad] while the foot is on the ground")
    knee_angle: float = _bounded(-math.pi, 0.0, "knee set angle theta_thigh - theta_shank "
                                                "[rad] (0: straight)")
    k_ankle: float = _nonneg("ankle stiffness [N m/rad] while the foot is on the ground "
                             "(0: off, the paper)")
    b_ankle: float = _nonneg("ankle viscosity [N m s/rad] while the foot is on the ground")
    ankle_angle: float = _bounded(0.0, math.pi, "ankle set angle theta_shank - theta_foot "
                                                "[rad]")


@dataclass(frozen=True)
class ExtensionParams:
    """Extensions of the model, **not in Taga (1995)**: the smallest terms that
    eq. 30 and eq. 11 lack for a human gait, each written once in the module of the block
    it extends, with its own equation (ext. 1-4):

    * ext. 1, swing ankle impedance: a stiffness and viscosity of the ankle of each limb
      while its foot is off the ground (s_roff, s_loff of eq. 24) about a dorsiflexor set
      angle (eq. 30 gives the ankles viscosity only, and only in stance);
    * ext. 2, swing hip impedance: the same at the hip of the swinging limb (eq. 30's hip
      terms act only while that foot is on the ground);
    * ext. 3, a stance knee set point: a stiffness and viscosity of the knee in that limb's
      half of the cycle (s_rst, s_lst of eq. 26, eq. 30's own knee gate) about a flexed set
      angle, so that the knee can flex in loading response instead of resting on its
      eq. 12 limit; a term of its own beside eq. 30's p_i5, p_i6;
    * ext. 4, a heel pad: the heels' vertical ground stiffness and damping of eq. 11 ramped
      in over a penetration depth (:func:`taga_mj.model.body.ground.heel_pad`), in place of
      eq. 11's collision at full k_g and b_g.

    Ext. 1-3 act on the muscles of eq. 30 as the ``posture`` term does
    (:func:`taga_mj.model.neural.motor.extension_torques`). Every gain 0 and ``heel_pad_depth`` 0 (all shipped configurations) is the paper's model
    bit for bit (tests/test_extensions.py); the set angles act only through their gains.
    The group is packed, so an experiment's ``[[change]]`` can switch a term on or off at a
    given time. Angles are eq. 12's joint angles d (:mod:`taga_mj.model.body.passive`):
    hip theta_pelvis - theta_thigh (hip flexion), knee theta_thigh - theta_shank (0
    straight, flexion negative), ankle theta_shank - theta_foot (``passive.ankle_neutral``
    is 0 deg clinical dorsiflexion)."""

    k_swing_ankle: float = _nonneg("ext. 1: swing ankle stiffness [N m/rad] while the foot "
                                   "is off the ground (0: off, the paper)")
    b_swing_ankle: float = _nonneg("ext. 1: swing ankle viscosity [N m s/rad] while the foot "
                                   "is off the ground (0: off, the paper)")
    swing_ankle_angle: float = _bounded(0.0, math.pi, "ext. 1: swing ankle set angle "
                                        "theta_shank - theta_foot [rad] (ankle_neutral + "
                                        "dorsiflexion)")
    k_swing_hip: float = _nonneg("ext. 2: swing hip stiffness [N m/rad] while the foot is off "
                                 "the ground (0: off, the paper)")
    b_swing_hip: float = _nonneg("ext. 2: swing hip viscosity [N m s/rad] while the foot is "
                                 "off the ground (0: off, the paper)")
    swing_hip_angle: float = _bounded(-math.pi / 2, math.pi / 2, "ext. 2: swing hip set angle "
                                      "theta_pelvis - theta_thigh [rad] (hip flexion)")
    k_stance_knee: float = _nonneg("ext. 3: stance knee stiffness [N m/rad] in the limb's half "
                                   "of the cycle, s_rst, s_lst (0: off, the paper)")
    b_stance_knee: float = _nonneg("ext. 3: stance knee viscosity [N m s/rad] in the limb's "
                                   "half of the cycle, s_rst, s_lst (0: off, the paper)")
    stance_knee_angle: float = _bounded(-math.pi, 0.0, "ext. 3: stance knee set angle "
                                        "theta_thigh - theta_shank [rad] (0: straight, "
                                        "flexion negative)")
    heel_pad_depth: float = _bounded(0.0, 0.05, "ext. 4: heel pad depth [m], the penetration "
                                     "over which the heels' vertical k_g, b_g of eq. 11 ramp "
                                     "in as 1 - exp(-p/depth) (0: eq. 11, the paper)")


# -- K: initial conditions ----------------------------------------------------

def _ic(doc: str) -> Any:
    return _real(doc)


@dataclass(frozen=True)
class InitialConditions:
    """Initial conditions, list K.

    Only the pelvis position and velocity and the eight inertial angles and
    rates are given; the other segments' positions and velocities follow from
    the kinematic constraints (eq. 13) and are computed by
    :func:`taga_mj.model.body.segments.initial_state`. Neurons start at ``u_i`` with all
    ``v_i = v``.
    """

    x2: float = _ic("pelvis x [m]")
    y2: float = _ic("pelvis y [m]")
    dx2: float = _ic("pelvis x velocity [m/s]")
    dy2: float = _ic("pelvis y velocity [m/s]")
    theta1: float = _ic("HAT angle [rad]")
    theta2: float = _ic("pelvis angle [rad]")
    theta3: float = _ic("right thigh angle [rad]")
    theta4: float = _ic("left thigh angle [rad]")
    theta5: float = _ic("right shank angle [rad]")
    theta6: float = _ic("left shank angle [rad]")
    theta7: float = _ic("right foot angle [rad]")
    theta8: float = _ic("left foot angle [rad]")
    dtheta1: float = _ic("HAT angular rate [rad/s]")
    dtheta2: float = _ic("pelvis angular rate [rad/s]")
    dtheta3: float = _ic("right thigh angular rate [rad/s]")
    dtheta4: float = _ic("left thigh angular rate [rad/s]")
    dtheta5: float = _ic("right shank angular rate [rad/s]")
    dtheta6: float = _ic("left shank angular rate [rad/s]")
    dtheta7: float = _ic("right foot angular rate [rad/s]")
    dtheta8: float = _ic("left foot angular rate [rad/s]")
    u1: float = _ic("neuron 1 inner state")
    u2: float = _ic("neuron 2 inner state")
    u3: float = _ic("neuron 3 inner state")
    u4: float = _ic("neuron 4 inner state")
    u5: float = _ic("neuron 5 inner state")
    u6: float = _ic("neuron 6 inner state")
    u7: float = _ic("neuron 7 inner state")
    u8: float = _ic("neuron 8 inner state")
    u9: float = _ic("neuron 9 inner state")
    u10: float = _ic("neuron 10 inner state")
    u11: float = _ic("neuron 11 inner state")
    u12: float = _ic("neuron 12 inner state")
    u13: float = _ic("neuron 13 inner state")
    u14: float = _ic("neuron 14 inner state")
    v: float = _ic("adaptation state v_i of every neuron")

    @property
    def theta(self) -> tuple[float, ...]:
        """The eight inertial angles theta_1..theta_8 [rad]."""
        return tuple(getattr(self, f"theta{i}") for i in range(1, 9))

    @property
    def dtheta(self) -> tuple[float, ...]:
        """The eight angular rates [rad/s]."""
        return tuple(getattr(self, f"dtheta{i}") for i in range(1, 9))

    @property
    def u(self) -> tuple[float, ...]:
        """The 14 neurons' inner states u_1..u_14."""
        return tuple(getattr(self, f"u{i}") for i in range(1, 15))


# -- numerics ------------------------------------------------------------------

#: sim.switching: how the loop treats the places where the right-hand side is not smooth
#: (:mod:`taga_mj.sim.switching`); sim.rk: the explicit 4-stage method of the paper's schemes.
SWITCHING: tuple[str, ...] = ("held", "located")
RK_METHODS: tuple[str, ...] = ("classic", "gill")
#: sim.step: the paper's fixed step, or an error-controlled one (:mod:`taga_mj.sim.adaptive`).
STEPS: tuple[str, ...] = ("fixed", "adaptive")


@dataclass(frozen=True)
class SimParams:
    """Numerical settings (section 4.6).

    "We used the fourth-order Runge-Kutta-Gill method for this integration. The time
    step for the integration was 0.25 ms." ``rk`` chooses the coupled and reference
    schemes' method (:data:`taga_mj.sim.loop.GILL_A`): classical RK4 (taga-mj's first
    choice) or Gill's; both are fourth order with the same stage times and differ in
    their coefficients. ``switching`` (:mod:`taga_mj.sim.switching`): ``held`` samples the
    model's switches (latches, contact signals, global states, the kinks of f and 1)
    at step boundaries; ``located`` finds each crossing inside a step and splits the
    step there.

    ``step``: ``fixed`` is the paper's, every step ``dt`` long; ``adaptive`` is an
    error-controlled step (:mod:`taga_mj.sim.adaptive`: the Bogacki-Shampine 3(2) pair over
    body and controller, every switch located, the step's estimated error within
    ``atol + rtol |y|`` in each component, at most ``h_max`` long); ``dt`` is then its
    first step and the grid of records and chunks. ``rk`` is the fixed step's method.
    """

    dt: float = _bounded(1e-6, 0.01, "integration time step [s]")
    record_dt: float = _bounded(1e-6, 1.0, "recording interval [s] (a multiple of dt)")
    switching: str = _choice(SWITCHING, "discontinuities inside a step: 'held' (sampled at "
                             "step boundaries) or 'located' (found and the step split there)")
    rk: str = _choice(RK_METHODS, "the 4-stage Runge-Kutta method of the coupled and reference "
                      "schemes: 'classic' RK4 or 'gill' (Runge-Kutta-Gill, section 4.6)")
    step: str = _choice(STEPS, "the step: 'fixed' (dt, the paper's) or 'adaptive' (error-"
                        "controlled: rtol, atol, h_max)")
    rtol: float = _bounded(1e-12, 0.1, "adaptive step: relative error tolerance per step")
    atol: float = _bounded(1e-14, 0.1, "adaptive step: absolute error tolerance per step "
                           "(the units of each state: m, rad, m/s, rad/s, the neurons')")
    h_max: float = _bounded(1e-6, 0.01, "adaptive step: the longest step [s]")


@dataclass(frozen=True)
class Config:
    """A complete configuration: every parameter group of the model."""

    body: BodyParams
    passive: PassiveParams
    muscle: MuscleParams
    ground: GroundParams
    oscillator: OscillatorParams
    connections: ConnectionParams
    rhythmic: RhythmicParams
    sensory: SensoryParams
    impedance: ImpedanceParams
    posture: PostureParams
    extensions: ExtensionParams
    initial: InitialConditions
    sim: SimParams
    mujoco_contact: MujocoContactParams
    name: str = "paper"

    def with_sim(self, **changes: Any) -> "Config":
        """This configuration with the simulation settings ``changes`` (``dt=...``,
        ``switching=...``: fields of :class:`SimParams`), unvalidated as
        ``dataclasses.replace`` is."""
        return dataclasses.replace(self, sim=dataclasses.replace(self.sim, **changes))

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict (JSON/TOML-friendly) of every value."""
        out: dict[str, Any] = {"name": self.name}
        for g in GROUPS:
            out[g] = dataclasses.asdict(getattr(self, g))
        return out


GROUPS: tuple[str, ...] = (
    "body", "passive", "muscle", "ground", "oscillator", "connections",
    "rhythmic", "sensory", "impedance", "posture", "extensions", "initial", "sim",
    "mujoco_contact",
)


def paper_config() -> Config:
    """The published values of Taga (1995), Appendix J and K, with the readings of docs/readings.md applied."""
    return Config(
        body=BodyParams(
            m_H=38.0, l_H1=0.4, l_H2=0.3, I_H=1.1399,
            m_p=10.0, l_p=0.1, I_p=0.05,
            m_t=7.0, l_t=0.2,
            I_t=0.0933,  # printed "l_t = 0.0933": reading thigh_inertia
            m_s=3.0, l_s=0.2, I_s=0.0399,
            m_f=1.0, l_f1=0.08, l_f2=0.12, l_f3=0.10,
            alpha1=1.22, alpha2=2.44, I_f=0.0032,
            g=9.8,
        ),
        passive=PassiveParams(
            k1=1000.0, k2=500.0, b1=10.0, b2=1.0, b3=100.0, b4=1000.0,
            ankle_neutral=0.5760,  # eq. 12 as printed; reading foot_neutral
            knee_flex_limit="plus",  # reading knee_flex_limit
        ),
        muscle=MuscleParams(eps1=1.0, eps2=0.5, eps3=1.0,  # printed e_1..e_3: reading epsilons
                            second_Ta5="T_a6"),  # reading second_Ta5
        ground=GroundParams(
            k_g=30000.0, b_g=1000.0,
            terrain="flat", height=0.0, slope=0.0, amplitude=0.0, wavelength=1.0, x0=0.0,
            # eq. 11 as printed; the variants exist for the MuJoCo-contact diagnosis
            # (models/README.md). b_t is used by tangential = "viscous" only.
            damping="one-sided", spring_ramp="linear", tangential="latched", b_t=2000.0,
            seed=0.0,
            latch="point",  # reading latch
        ),
        oscillator=OscillatorParams(
            tau_trunk=1 / 32, tau_limb=1 / 18,
            tau_prime_trunk=1 / 2.656,
            tau_prime_limb=1 / 1.494,  # printed as a second "tau_i": reading tau_limb_line
            w_flex_ext=-2.0, beta=2.5, u0=6.0,
            adaptation="tau_prime",  # reading adaptation
            tau_limb_line="first",   # reading tau_limb_line
        ),
        connections=ConnectionParams(
            w_hip_lr=-1.0, w_knee_lr=-1.0, w_ankle_lr=-0.2, w_trunk_hip=1.0, w1=0.1, w2=0.2,
        ),
        rhythmic=RhythmicParams(
            p1=5.0, p2=10.0, p3=4.0, p4=2.0, p5=15.0, p6=4.0, p7=3.0, p8=2.0, p9=15.0,
            p10=8.0, p11=2.0, p12=3.0, p13=2.0, p14=8.0, p15=1.5, p16=12.0, p17=1.0, p18=7.0,
            right_contact="s_ron",  # reading right_contact
        ),
        sensory=SensoryParams(
            q1=6.0, q2=0.9, q3=1.5, q4=1.5, q5=3.0, q6=3.0, q7=0.1, q8=0.2,
            theta_f0=0.9948,  # eq. 28 as printed; reading foot_neutral
            cop_x="current",  # reading cop_x
            phidot="cop_fixed",  # reading phidot
            # reading ramp: eq. 11's ramp in eq. 24 and 25; the heels in s_r, s_l
            contact_ramp="ramp", ahead_ramp="ramp", ahead_points="heels", phase_ramp="ramp",
        ),
        impedance=ImpedanceParams(
            pi1=500.0, pi2=10.0, pi3=800.0, pi4=20.0, pi5=150.0, pi6=10.0, pi7=10.0,
        ),
        # not in the paper: off; the ankle's set angle is the shank vertical
        # over a flat foot (pi/2 - 0.9849, reading foot_neutral)
        posture=PostureParams(k_knee=0.0, b_knee=0.0, knee_angle=0.0, k_ankle=0.0,
                              b_ankle=0.0, ankle_angle=0.5859),
        # not in the paper: every term off; the set angles act through their
        # gains only: the ankle at 0 deg dorsiflexion (eq. 12's 0.5760), the hip at 0,
        # the knee straight
        extensions=ExtensionParams(k_swing_ankle=0.0, b_swing_ankle=0.0,
                                   swing_ankle_angle=0.5760, k_swing_hip=0.0, b_swing_hip=0.0,
                                   swing_hip_angle=0.0, k_stance_knee=0.0, b_stance_knee=0.0,
                                   stance_knee_angle=0.0, heel_pad_depth=0.0),
        initial=InitialConditions(
            x2=1.000, y2=0.984, dx2=0.7, dy2=0.0,
            theta1=1.714, theta2=1.588, theta3=0.653, theta4=1.618,
            theta5=1.418, theta6=1.623, theta7=0.543, theta8=0.984,
            dtheta1=0.0, dtheta2=0.0, dtheta3=-1.0, dtheta4=1.0, dtheta5=-5.0,
            dtheta6=2.0, dtheta7=-8.0, dtheta8=0.0,
            u1=1.0, u2=-1.0, u3=-1.0, u4=1.0, u5=1.0, u6=1.0, u7=1.0, u8=-1.0,
            u9=-1.0, u10=1.0, u11=1.0, u12=-1.0, u13=1.0, u14=-1.0,
            v=1.0,
        ),
        # located switching: every switch of sim/switching found inside its step, so that
        # outcomes converge with the step (docs, "numerics"); "held" holds each switch
        # over the step (first order in the step at a switch)
        sim=SimParams(dt=0.00025, record_dt=0.005, switching="located", rk="classic",
                      step="fixed", rtol=1e-5, atol=1e-7, h_max=0.002),
        # The MJCF's own contact as derived from eq. 11 and eq. 12 (no departure); the
        # 'mujoco' configuration holds the values with which it walks.
        mujoco_contact=MujocoContactParams(friction=1.0, damping_scale=1.0, ramp_width=0.01,
                                           friction_rate=0.5, friction_damping=0.0,
                                           limit_width=0.05,
                                           radius=0.005),
        name="paper",
    )


# -- validation and overrides --------------------------------------------------

def check_value(key: str, f: dataclasses.Field, value: Any) -> Any:
    meta = f.metadata
    if meta["kind"] == "choice":
        if not isinstance(value, str) or value not in meta["choices"]:
            raise ConfigError(
                f"{key}: {value!r} is not allowed; choose one of {', '.join(meta['choices'])}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{key}: expected a number ({meta['doc']}), got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{key}: {value} is not finite ({meta['doc']})")
    lo, hi = meta.get("min"), meta.get("max")
    if lo is not None:
        bad = value <= lo if meta.get("min_open") else value < lo
        if bad:
            op = ">" if meta.get("min_open") else ">="
            rng = f"{op} {lo:g}" + (f" and <= {hi:g}" if hi is not None else "")
            raise ConfigError(f"{key}: {value:g} is out of range; must be {rng} ({meta['doc']})")
    if hi is not None and value > hi:
        raise ConfigError(f"{key}: {value:g} is out of range; must be between {lo:g} and {hi:g} ({meta['doc']})")
    return value


def validate(cfg: Config) -> Config:
    """Check every value of ``cfg`` against its allowed range; return it unchanged.

    Also checks the relations between values: the recording interval must be a
    whole multiple of the time step.
    """
    for g in GROUPS:
        obj = getattr(cfg, g)
        for f in dataclasses.fields(obj):
            check_value(f"{g}.{f.name}", f, getattr(obj, f.name))
    ratio = cfg.sim.record_dt / cfg.sim.dt
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise ConfigError(
            f"sim.record_dt: {cfg.sim.record_dt:g} is not a whole multiple of sim.dt = {cfg.sim.dt:g}")
    return cfg


def apply_overrides(cfg: Config, overrides: Mapping[str, Any], source: str = "override") -> Config:
    """Return ``cfg`` with ``overrides`` applied.

    ``overrides`` is a nested mapping ``{group: {name: value}}`` (as read from TOML)
    or a flat one ``{"group.name": value}``. Unknown groups or names are refused.
    """
    flat: dict[str, Any] = {}
    for k, v in overrides.items():
        if isinstance(v, Mapping):
            for kk, vv in v.items():
                flat[f"{k}.{kk}"] = vv
        else:
            flat[k] = v
    changes: dict[str, dict[str, Any]] = {}
    name = cfg.name
    for key, value in flat.items():
        if key == "name":
            if not isinstance(value, str):
                raise ConfigError(f"{source}: name must be a string")
            name = value
            continue
        if key == "base":
            continue
        parts = key.split(".")
        if len(parts) != 2:
            raise ConfigError(f"{source}: key {key!r} must have the form group.name "
                              f"(groups: {', '.join(GROUPS)})")
        group, pname = parts
        if group not in GROUPS:
            raise ConfigError(f"{source}: unknown group {group!r} in {key!r}; groups are {', '.join(GROUPS)}")
        fields = {f.name: f for f in dataclasses.fields(getattr(cfg, group))}
        if pname not in fields:
            raise ConfigError(f"{source}: unknown parameter {key!r}; {group} has "
                              f"{', '.join(fields)}")
        changes.setdefault(group, {})[pname] = check_value(key, fields[pname], value)
    new = {g: dataclasses.replace(getattr(cfg, g), **c) for g, c in changes.items()}
    return validate(dataclasses.replace(cfg, name=name, **new))
