"""The neural rhythm generator (Fig. 4A, 5): 14 Matsuoka neurons (eq. 8), their
fixed weights w0 (list J(b)-(c)) and the state-dependent couplings Q (eq. 27).

Seven oscillators of two neurons each; within an oscillator the odd neuron drives
the flexors and the even neuron the extensors (eq. 29 and 15)::

    paper  name            drives (eq. 29)
    1      trunk_flex      rectus abdominis
    2      trunk_ext       erector spinae
    3      hip_flex_r      iliopsoas_r, rectus femoris_r
    4      hip_ext_r       gluteus maximus_r, hamstrings_r
    5      hip_flex_l      iliopsoas_l, rectus femoris_l
    6      hip_ext_l       gluteus maximus_l, hamstrings_l
    7      knee_flex_r     biceps femoris (short head)_r
    8      knee_ext_r      vastus_r
    9      knee_flex_l     biceps femoris (short head)_l
    10     knee_ext_l      vastus_l
    11     ankle_flex_r    tibialis anterior_r
    12     ankle_ext_r     soleus_r, gastrocnemius_r
    13     ankle_flex_l    tibialis anterior_l
    14     ankle_ext_l     soleus_l, gastrocnemius_l

The sides follow from eq. 15 (T_a2, the right hip, takes muscles 3, 4, 7, 8) and
from eq. 28 (S_3 reads the right thigh theta_3).

Eq. 8 with reading adaptation (tau'_i in the adaptation equation; J(b)'s second tau_i is
tau'_i, reading tau_limb_line)::

    tau_i  du_i/dt = -u_i - beta f(v_i) + sum_j w0_ij f(u_j) + u0 + Q_i + S_i
    tau'_i dv_i/dt = -v_i + f(u_i)

with w0_ij the weight *from neuron j to neuron i* (the paper's convention, eq. 4).
The engines integrate u and v together with the body at ``sim.dt`` = 0.25 ms.
Every function here is a kernel (:mod:`taga_mj.jit`); parameters come as the
``oscillator`` and ``connections`` spans of the packed vector
(:func:`taga_mj.config.packing.pack`), fixed weights and time constants are derived from
them once per configuration (and again after a parameter change) by
:func:`fixed_weights` and :func:`time_constants`.
"""

from __future__ import annotations

import numpy as np

from ..functions import f1
from ...jit import inline_kernel, kernel
from ...config.packing import CONN0, CONN1, OSC0, OSC1, OSC_AT as I, pack_group
from ...config.params import ConnectionParams, OscillatorParams

NEURONS: tuple[str, ...] = (
    "trunk_flex", "trunk_ext",
    "hip_flex_r", "hip_ext_r", "hip_flex_l", "hip_ext_l",
    "knee_flex_r", "knee_ext_r", "knee_flex_l", "knee_ext_l",
    "ankle_flex_r", "ankle_ext_r", "ankle_flex_l", "ankle_ext_l",
)
N_NEURON = len(NEURONS)
#: Neurons 1-2 are the trunk oscillator (their own tau, tau'), 3-14 the limbs.
N_TRUNK = 2

#: The seven oscillators as (flexor, extensor) neuron pairs, Fig. 4A.
OSCILLATORS: tuple[tuple[str, str], ...] = tuple(
    (NEURONS[2 * k], NEURONS[2 * k + 1]) for k in range(N_NEURON // 2))


#: Codes in P of OscillatorParams.adaptation (eq. 8's adaptation time constant,
#: reading adaptation) and .tau_limb_line (which printed "tau_i (i = 3, 14)" of J(b), reading tau_limb_line).
ADAPT_TAU_PRIME, ADAPT_UNIT, ADAPT_TAU = 0, 1, 2
TAU_LINE_FIRST, TAU_LINE_SECOND = 0, 1


@kernel
def _time_constants(op: np.ndarray, tau: np.ndarray, tau_prime: np.ndarray) -> None:
    """tau, tau' of the 14 neurons from the oscillator span ``op``, under its readings.

    Notes:
      J(b) prints "tau_i = 1/18 (i = 3, 14), ..., tau_i = 1/1.494 (i = 3, 14)": the
      second is tau'_i (reading tau_limb_line, ``tau_limb_line`` = first), or, as printed, the
      limbs' tau is the second line (second: tau_limb = tau_prime_limb).
      Eq. 8 prints "dv_i/dt = -v_i + f(u_i)" and eq. 4 "tau_i dv_i/dt = -v_i + f(u_i)";
      reading adaptation reads tau'_i dv_i/dt (``adaptation`` = tau_prime); as printed in eq. 8,
      tau' = 1 s (unit); as printed in eq. 4, tau' = tau (tau).
    """
    tau_trunk, tau_limb = op[I.tau_trunk], op[I.tau_limb]
    tau_prime_trunk, tau_prime_limb = op[I.tau_prime_trunk], op[I.tau_prime_limb]
    adaptation, tau_line = op[I.adaptation], op[I.tau_limb_line]
    if tau_line == TAU_LINE_SECOND:
        tau_limb = tau_prime_limb
    for i in range(tau.shape[0]):
        trunk = i < N_TRUNK
        tau[i] = tau_trunk if trunk else tau_limb
        if adaptation == ADAPT_UNIT:
            tau_prime[i] = 1.0
        elif adaptation == ADAPT_TAU:
            tau_prime[i] = tau[i]
        else:
            tau_prime[i] = tau_prime_trunk if trunk else tau_prime_limb


def time_constants(p: OscillatorParams) -> tuple[np.ndarray, np.ndarray]:
    """(tau, tau') of eq. 8 for the 14 neurons, each (14,) [s], list J(b):
    neurons 1-2 (trunk) and 3-14 (limbs), under the readings ``p.adaptation`` and
    ``p.tau_limb_line`` (:func:`_time_constants`)."""
    tau, tau_prime = np.empty(N_NEURON), np.empty(N_NEURON)
    _time_constants(pack_group(p), tau, tau_prime)
    return tau, tau_prime


# paper neuron numbers (1-based) of the fixed connections of J(b)-(c)
_HIPS = ((3, 5), (4, 6))
_KNEES = ((7, 9), (8, 10))
_ANKLES = ((11, 13), (12, 14))


@kernel
def _fixed_weights(op: np.ndarray, cp: np.ndarray, W: np.ndarray) -> None:
    w_flex_ext = op[I.w_flex_ext]
    w_hip_lr, w_knee_lr, w_ankle_lr, w_trunk_hip, _w1, _w2 = cp
    W[:, :] = 0.0
    for k in range(N_NEURON // 2):              # w0_{2i-1,2i} = w0_{2i,2i-1}
        W[2 * k, 2 * k + 1] = w_flex_ext
        W[2 * k + 1, 2 * k] = w_flex_ext
    for pairs, w in ((_HIPS, w_hip_lr), (_KNEES, w_knee_lr), (_ANKLES, w_ankle_lr)):
        for r, l in pairs:                      # right <-> left, flexor and extensor
            W[r - 1, l - 1] = w
            W[l - 1, r - 1] = w
    W[2 - 1, 4 - 1] = w_trunk_hip               # w0_24 = w0_26
    W[2 - 1, 6 - 1] = w_trunk_hip


def fixed_weights(p: OscillatorParams, c: ConnectionParams) -> np.ndarray:
    """The fixed weights w0 of eq. 8, (14, 14); row i receives from column j.

    Notes:
      J(b): w0_{2i-1,2i} = w0_{2i,2i-1} = w_flex_ext (i = 1..7), the mutual
      inhibition within each oscillator. J(c): w0_35 = w0_53 = w0_46 = w0_64
      (hips), w0_79 = w0_97 = w0_810 = w0_108 (knees), w0_1113 = w0_1311 =
      w0_1214 = w0_1412 (ankles) between the left and right oscillators of a
      joint, flexor to flexor and extensor to extensor; w0_24 = w0_26: from the
      right (4) and the left (6) hip extensor to the trunk extensor (2).
    """
    W = np.empty((N_NEURON, N_NEURON))
    _fixed_weights(pack_group(p), pack_group(c), W)
    W.setflags(write=False)
    return W


@kernel
def derive(P: np.ndarray, W: np.ndarray, tau: np.ndarray, tau_prime: np.ndarray) -> None:
    """w0, tau and tau' (eq. 8) from the packed parameters P, into W (14, 14), tau, tau'."""
    _fixed_weights(P[OSC0:OSC1], P[CONN0:CONN1], W)
    _time_constants(P[OSC0:OSC1], tau, tau_prime)


@inline_kernel
def couplings(s_g, fu: np.ndarray, w1: float, w2: float, Q: np.ndarray) -> None:
    """The state-dependent couplings Q_1..Q_14 of eq. 27 (the compact form is eq. 6),
    into ``Q`` (14,).

    Args:
      s_g: the six global states (eq. 25).
      fu: f(u_1)..f(u_14), the neurons' outputs.
      w1, w2: the coupling strengths of list J(c).
    Notes:
      Eq. 27 as printed; it is exactly left-right symmetric.
    """
    g1, g2, g3, g4, g5, g6 = s_g[0], s_g[1], s_g[2], s_g[3], s_g[4], s_g[5]
    f1, f2, f3, f4, f5, f6, f7, f8, f9, f10, f11, f12, f13, f14 = fu
    Q1 = g2 * w1 * f4 + g5 * w1 * f6
    Q2 = g3 * w1 * f3 + g6 * w1 * f5
    Q3 = ((g4 + g5 - g6) * w1 * f7 + (-g1 - g2 + g3) * w1 * f8
          + (-g1 - g2 + g5) * w1 * f11 + (g3 + g4 - g6) * w1 * f12)
    Q5 = ((g1 + g2 - g3) * w1 * f9 + (-g4 - g5 + g6) * w1 * f10
          + (-g4 - g5 + g2) * w1 * f13 + (g6 + g1 - g3) * w1 * f14)
    Q7 = ((-g3 + g4 + g5) * w2 * f3 + (-g1 - g2 + g6) * w2 * f4
          + (-g1 - g2 + g5) * w1 * f11 + (-g3 + g4 + g6) * w1 * f12)
    Q9 = ((-g6 + g1 + g2) * w2 * f5 + (-g4 - g5 + g3) * w2 * f6
          + (-g4 - g5 + g2) * w1 * f13 + (-g6 + g1 + g3) * w1 * f14)
    Q11 = ((-g3 - g4 + g5) * w2 * f3 + (g1 + g2 - g6) * w2 * f4
           + (-g4 + g5 - g6) * w1 * f7 + (g1 + g2 - g3) * w1 * f8)
    Q13 = ((-g6 - g1 + g2) * w2 * f5 + (g4 + g5 - g3) * w2 * f6
           + (-g1 + g2 - g3) * w1 * f9 + (g4 + g5 - g6) * w1 * f10)
    Q[0], Q[1], Q[2], Q[3], Q[4], Q[5], Q[6] = Q1, Q2, Q3, -Q3, Q5, -Q5, Q7
    Q[7], Q[8], Q[9], Q[10], Q[11], Q[12], Q[13] = -Q7, Q9, -Q9, Q11, -Q11, Q13, -Q13


@inline_kernel
def neuron_rates(u: np.ndarray, v: np.ndarray, inputs: np.ndarray, W: np.ndarray,
                 tau: np.ndarray, tau_prime: np.ndarray, beta: float, u0: float,
                 du: np.ndarray, dv: np.ndarray) -> None:
    """Eq. 8 (and eq. 4 for a lone oscillator): du/dt, dv/dt into ``du``, ``dv`` (n,).

    Args:
      u, v: inner and adaptation states, (n,).
      inputs: Q_i + S_i, (n,) (zero for a lone oscillator).
      W: fixed weights, (n, n), ``W[i, j]`` from neuron j to neuron i.
      tau, tau_prime: time constants, (n,) [s].
    Notes:
      tau_i du_i/dt = -u_i - beta f(v_i) + sum_j W_ij f(u_j) + u0 + inputs_i;
      tau'_i dv_i/dt = -v_i + f(u_i) (reading adaptation). Any n: the controller uses 14.
    """
    n = u.shape[0]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += W[i, j] * f1(u[j])
        du[i] = (-u[i] - beta * f1(v[i]) + s + u0 + inputs[i]) / tau[i]
        dv[i] = (f1(u[i]) - v[i]) / tau_prime[i]


def neuron_rates_of(u, v, inputs, W, tau, tau_prime, beta, u0) -> tuple[np.ndarray, np.ndarray]:
    """:func:`neuron_rates` returning new arrays (du, dv)."""
    u = np.asarray(u, float)
    du, dv = np.empty_like(u), np.empty_like(u)
    neuron_rates(u, np.asarray(v, float), np.asarray(inputs, float), np.asarray(W, float),
                 np.asarray(tau, float), np.asarray(tau_prime, float), float(beta), float(u0),
                 du, dv)
    return du, dv


def couplings_of(s_g, fu, w1: float, w2: float) -> np.ndarray:
    """:func:`couplings` returning a new (14,) array."""
    Q = np.empty(N_NEURON)
    couplings(np.asarray(s_g, float), np.asarray(fu, float), float(w1), float(w2), Q)
    return Q
