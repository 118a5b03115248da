"""Where the model's right-hand side is not smooth: the switching functions that
``sim.switching = "located"`` finds inside a step (:func:`taga_mj.sim.loop.step_located`).

Every nonlinearity of the model is one of the paper's two functions, f(x) = max(0, x)
and the ramp 1(x) (0 below 0, 100 x up to 0.01, 1 above), or a discrete event (the
latches of eq. 11, a scheduled push). A classical Runge-Kutta step is fourth order only
where the right-hand side is smooth over the whole step: a kink (f, 1) inside a step
makes that step's error second order, a jump first order. With ``held`` switching (the
loop as it was) the model's switches are sampled at step boundaries:

* eq. 11 latches: a point's touchdown (its rest point x_ft latched) and lift-off are
  noticed after the step in which they happen, so the point's force starts a step late,
  at a finite penetration (a jump of the damping term);
* eq. 24: s_ron = 1(F_gy1 + F_gy3) reaches full strength at 0.01 N, within about a
  microsecond of a touchdown: in effect a jump of every gated torque and input,
  placed by the step grid;

and every kink below falls wherever the grid puts it. ``located`` finds the first
crossing inside each step (inverse quadratic interpolation on the switching function,
safeguarded by regula falsi and bisection, on the scheme's own step from the step's
start, to :data:`TOL_T`), steps to just past it, applies the switch (a latch: its rest
point at the crossing), and goes on with the rest of the step; the step grid itself is
kept. The switching functions, each
with the breakpoints where its f or 1 changes form (``ZERO``: {0}; ``RAMP``: {0, 0.01};
``SYMMETRIC``: {-0.01, 0, 0.01}), in the order of the vector :func:`switch_values`
writes:

======================  ==========================================  ========  ===========
index                   function                                    kind      equation
======================  ==========================================  ========  ===========
LATCH + k (4)           free: y_g(x_f) - y_f; latched: y_g(x_ft) -  ZERO      11 (latch)
                        y_f (touchdown / lift-off of heel, toe k)
RAMP + k (4)            latched: y_g(x_ft) - y_f - 0.01             ZERO      11, 1(pen)
DAMP + k (4)            latched: -ydot_f                            ZERO      11, f(-ydot)
CONTACT + 0, 1          F_gy1 + F_gy3, F_gy2 + F_gy4                RAMP      24 s_ron, s_lon
SIDE                    x_f1 - x_f2 (heels, or feet: ahead_points)  SYMMETRIC 24 s_r, s_l
PHI                     pi/2 - phi                                  SYMMETRIC 25, 28 f(pi/2-phi)
NEURON_U + i (14)       u_i                                         ZERO      8, 27, 29 f(u)
NEURON_V + i (14)       v_i                                         ZERO      8 f(v)
KNEE + 0..3             theta5 - theta3, its rate; theta6 - theta4,  ZERO      30 T_mi12, 14
                        its rate
LIMIT + 2 j, + 2 j + 1  the arguments of eq. 12's two f's of joint  ZERO      12
                        j (7 joints)
======================  ==========================================  ========  ===========

A free point's RAMP and DAMP functions (no force), and the controller's functions for a
controller other than the neural one, are held at -1 (never cross). The other f's of
eq. 30 come in antagonist pairs whose difference is linear (T_a1 = T_m2 - T_m1 holds
p_i1 (f(x) - f(-x)) = p_i1 x, and so on for the hips' and ankles' terms), so the joint
torques T_a of eq. 15 have no kink there; they are not listed. The same holds for the
posture term and the impedance extensions (ext. 1-3, not in the paper), antagonist pairs
under the gates of eq. 24 and 26; the heel pad (ext. 4) is smooth for a penetration
p > 0 and has its one kink at p = 0, the LATCH function. Scheduled pulses and
periodic inputs (their onsets and ends) and the knots of a u0 time course are time
events: the step is split at them exactly (:func:`taga_mj.sim.loop.next_time_event`).
Parameter changes (experiment ``[[change]]`` rows) take effect at the first step
boundary at or after their time, in both modes.

Not located: a function that crosses a breakpoint and crosses back within one step (the
step's ends agree), and the sign of the constraint solve's pivots (smooth). The fall
check and the records stay at step boundaries.
"""

from __future__ import annotations

import math

import numpy as np

from ..config.packing import GROUND0, GROUND1, PASSIVE0, PASSIVE1, SENS0, SENS1
from ..model.body.segments import N_SEG, SHANK_L, SHANK_R, THIGH_L, THIGH_R
from ..model.functions import RAMP_WIDTH
from ..model.body.ground import terrain_height
from ..jit import inline_kernel, kernel
from ..model.body.passive import N_LIMIT_ARGS, limit_arguments
from ..model.neural.sensory import ahead_difference

N_POINT = 4
N_NEURON = 14

LATCH = 0
RAMP = LATCH + N_POINT
DAMP = RAMP + N_POINT
CONTACT = DAMP + N_POINT
SIDE = CONTACT + 2
PHI = SIDE + 1
NEURON_U = PHI + 1
NEURON_V = NEURON_U + N_NEURON
KNEE = NEURON_V + N_NEURON
LIMIT = KNEE + 4
N_SWITCH = LIMIT + N_LIMIT_ARGS

#: Breakpoint sets (a function's region is the number of its breakpoints below it).
ZERO, RAMPED, SYMMETRIC = 0, 1, 2
_KIND = np.zeros(N_SWITCH, dtype=np.int64)
_KIND[CONTACT:CONTACT + 2] = RAMPED
_KIND[SIDE] = SYMMETRIC
_KIND[PHI] = SYMMETRIC
KINDS = _KIND
#: A function that cannot cross (a free point's force terms, an absent controller).
INACTIVE = -1.0
#: The location's tolerance: the crossing is bracketed to this width [s], and the step
#: lands at the bracket's far end.
TOL_T = 1e-10


@inline_kernel
def region(g: float, kind: int) -> int:
    """How many of the function's breakpoints lie below g (nan: -1, never a change)."""
    if g != g:
        return -1
    if kind == ZERO:
        return 1 if g > 0.0 else 0
    if kind == RAMPED:
        return (1 if g > 0.0 else 0) + (1 if g > RAMP_WIDTH else 0)
    return ((1 if g > -RAMP_WIDTH else 0) + (1 if g > 0.0 else 0)
            + (1 if g > RAMP_WIDTH else 0))


@inline_kernel
def crossed_breakpoint(a: float, b: float, kind: int) -> float:
    """The first breakpoint crossed going from a to b (regions differ)."""
    if kind == ZERO:
        return 0.0
    if kind == RAMPED:
        if b > a:
            return 0.0 if a <= 0.0 else RAMP_WIDTH
        return RAMP_WIDTH if a > RAMP_WIDTH else 0.0
    if b > a:
        if a <= -RAMP_WIDTH:
            return -RAMP_WIDTH
        return 0.0 if a <= 0.0 else RAMP_WIDTH
    if a > RAMP_WIDTH:
        return RAMP_WIDTH
    return 0.0 if a > 0.0 else -RAMP_WIDTH


@kernel
def switch_values(q: np.ndarray, qd: np.ndarray, c: np.ndarray, latch: tuple,
                  kin: tuple, phi: float, active: tuple, P: np.ndarray, out: np.ndarray) -> None:
    """The switching functions (N_SWITCH,) of the module's table at one state, into
    ``out``, from the evaluation there: ``latch`` the ground's latches (engaged, x_rest;
    eq. 11), ``kin`` the heel/toe positions and velocities and the ground forces (pos,
    vel, F_g (4, 2) each), the global angle ``phi`` (nan in flight) and the controller
    state ``c`` (u, v) when the controller is the neural one; ``active``: (ground,
    neural, passive), whether eq. 11, the neural controller and eq. 12 are in the model
    (the functions of those left out are INACTIVE); P: the packed parameters."""
    engaged, x_rest = latch
    pos, vel, F_g = kin
    ground, neural, passive = active
    gp, pp, sp = P[GROUND0:GROUND1], P[PASSIVE0:PASSIVE1], P[SENS0:SENS1]
    for k in range(N_POINT):
        if not ground:
            out[LATCH + k] = INACTIVE
            out[RAMP + k] = INACTIVE
            out[DAMP + k] = INACTIVE
        elif engaged[k]:
            pen = terrain_height(x_rest[k], gp) - pos[k, 1]
            out[LATCH + k] = pen
            out[RAMP + k] = pen - RAMP_WIDTH
            out[DAMP + k] = -vel[k, 1]
        else:
            out[LATCH + k] = terrain_height(pos[k, 0], gp) - pos[k, 1]
            out[RAMP + k] = INACTIVE
            out[DAMP + k] = INACTIVE
    out[CONTACT] = F_g[0, 1] + F_g[2, 1]
    out[CONTACT + 1] = F_g[1, 1] + F_g[3, 1]
    out[SIDE] = ahead_difference(q, pos, sp)
    th = q[2 * N_SEG:]
    dth = qd[2 * N_SEG:]
    if neural:
        out[PHI] = math.pi / 2 - phi
        for i in range(N_NEURON):
            out[NEURON_U + i] = c[i]
            out[NEURON_V + i] = c[N_NEURON + i]
        out[KNEE] = th[SHANK_R] - th[THIGH_R]
        out[KNEE + 1] = dth[SHANK_R] - dth[THIGH_R]
        out[KNEE + 2] = th[SHANK_L] - th[THIGH_L]
        out[KNEE + 3] = dth[SHANK_L] - dth[THIGH_L]
    else:
        for i in range(PHI, LIMIT):
            out[i] = INACTIVE
    if passive:
        limit_arguments(th, pp, out[LIMIT:])
    else:
        for i in range(LIMIT, N_SWITCH):
            out[i] = INACTIVE


@kernel
def earliest_change(a: np.ndarray, b: np.ndarray) -> tuple[int, float]:
    """(index, fraction) of the function whose region differs between the values ``a``
    and ``b`` with the earliest crossing by linear interpolation (fraction in [0, 1]
    of the way from a to b); (-1, 1.0) when no region differs. Out of line: the
    crossing search calls it at many places, and an inlined copy is compiled at each."""
    best = -1
    frac = 1.0
    for i in range(a.shape[0]):
        kind = KINDS[i]
        ra = region(a[i], kind)
        rb = region(b[i], kind)
        if ra < 0 or rb < 0 or ra == rb:
            continue
        bp = crossed_breakpoint(a[i], b[i], kind)
        den = b[i] - a[i]
        f = (bp - a[i]) / den if den != 0.0 else 0.5
        if f < 0.0:
            f = 0.0
        elif f > 1.0:
            f = 1.0
        if best < 0 or f < frac:
            best = i
            frac = f
    return best, frac

