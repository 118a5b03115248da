"""The neural controller of Fig. 5: sensory processing -> rhythm generator -> motor
commands, behind the :class:`taga_mj.sim.state.Controller` protocol that both
engines (reference and MuJoCo) call.

State (28,): the neurons' inner states u_1..u_14, then their adaptation states
v_1..v_14 (order :data:`taga_mj.model.neural.rhythm.NEURONS`). One call evaluates, for the
body at one instant,

1. the sensory block (:mod:`taga_mj.model.neural.sensory`): COG, COP, phi, phidot (eq. 5,
   20-23), contact signals and global states (eq. 24-26), inputs S (eq. 28);
2. the rhythm generator (:mod:`taga_mj.model.neural.rhythm`): couplings Q (eq. 27) and the
   rates of eq. 8;
3. the motor commands (:mod:`taga_mj.model.neural.motor`): T_mr (eq. 29), T_mi (eq. 30),
   T_m (eq. 9) and T_a = C T_m (eq. 15),

and returns (T_a, dc/dt). The composition is the kernel
:func:`neural_controller` (with :func:`neural_rates` alone for the inner RK4
stages of the MuJoCo native scheme), which the compiled loop of
:mod:`taga_mj.sim.loop` calls; :class:`NeuralController` wraps the same kernels
behind the :class:`~taga_mj.sim.state.Controller` protocol for Python callers, and
:meth:`NeuralController.record` returns every intermediate.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import motor
from . import rhythm as neural
from ..body.segments import N_JOINT, N_SEG, Geometry
from ..frame import BodyFrame
from ..functions import f1
from ...jit import inline_kernel, kernel
from ...config.packing import (CONN0, CONN_AT, EXT0, EXT1, IMP0, IMP1, MUSCLE0, MUSCLE1, OSC0,
                               OSC_AT, POST0, POST1, RHY0, RHY1, pack)
from ...config.params import Config
from . import sensory
from .sensory import ContactSignals, sensory_block

N_NEURON = neural.N_NEURON
N_STATE = 2 * N_NEURON
#: Index of u0 in P (a u0 time course writes it), and of beta, w1, w2.
BETA = OSC0 + OSC_AT.beta
U0 = OSC0 + OSC_AT.u0
W1, W2 = CONN0 + CONN_AT.w1, CONN0 + CONN_AT.w2


class ControllerRecord(NamedTuple):
    """Every intermediate of one controller evaluation (arrays; see the modules for
    the equations). Fields and shapes:

    u, v, du, dv (14,) order NEURONS; Q, S (14,); phi, phidot (); s_g (6,) order
    GLOBAL_STATES; s_rst, s_lst (); contact (6,) order CONTACT_SIGNALS;
    T_mr, T_mi, T_m (20,) order MUSCLES; T_a (7,) order JOINTS; cop (2,) (nan in
    flight); cog (2,), cog_vel (2,).
    """

    u: np.ndarray
    v: np.ndarray
    du: np.ndarray
    dv: np.ndarray
    Q: np.ndarray
    S: np.ndarray
    phi: np.ndarray
    phidot: np.ndarray
    s_g: np.ndarray
    s_rst: np.ndarray
    s_lst: np.ndarray
    contact: np.ndarray
    T_mr: np.ndarray
    T_mi: np.ndarray
    T_m: np.ndarray
    T_a: np.ndarray
    cop: np.ndarray
    cog: np.ndarray
    cog_vel: np.ndarray


class Work(NamedTuple):
    """The controller's arrays, allocated once (:func:`new_work`) and written in place.

    Derived from P (:func:`derive`): W (14, 14) w0, tau, tau_prime (14,), C (7, 20).
    Intermediates of the last evaluation: angle (8,) sensory.ANGLE_FIELDS; contact (6,);
    s_g (8,) the six global states then s_rst, s_lst; S, fu, Q, inputs (14,) (inputs =
    Q + S + any added input); T_mr, T_mi, T_m (20,); T_a (7,); x_r (4,) the places of pressure (eq. 22).
    """

    W: np.ndarray
    tau: np.ndarray
    tau_prime: np.ndarray
    C: np.ndarray
    angle: np.ndarray
    contact: np.ndarray
    s_g: np.ndarray
    S: np.ndarray
    fu: np.ndarray
    Q: np.ndarray
    inputs: np.ndarray
    T_mr: np.ndarray
    T_mi: np.ndarray
    T_m: np.ndarray
    T_a: np.ndarray
    x_r: np.ndarray


def new_work(P: np.ndarray) -> Work:
    """A :class:`Work` for the packed parameters P, with its derived arrays filled."""
    n = N_NEURON
    w = Work(np.empty((n, n)), np.empty(n), np.empty(n), np.empty((N_JOINT, motor.N_MUSCLE)),
             np.zeros(8), np.zeros(6), np.zeros(8), np.zeros(n), np.zeros(n), np.zeros(n),
             np.zeros(n), np.zeros(motor.N_MUSCLE), np.zeros(motor.N_MUSCLE),
             np.zeros(motor.N_MUSCLE), np.zeros(N_JOINT), np.zeros(4))
    derive(P, w)
    return w


@inline_kernel
def derive(P: np.ndarray, w: Work) -> None:
    """The arrays fixed by the parameters: w0, tau, tau' (eq. 8) and C (eq. 15)."""
    neural.derive(P, w.W, w.tau, w.tau_prime)
    motor.fill_joint_matrix(P[MUSCLE0:MUSCLE1], w.C)


@inline_kernel
def neural_rates(c: np.ndarray, P: np.ndarray, w: Work, added: np.ndarray,
                 dc: np.ndarray) -> None:
    """dc/dt (28,) of eq. 8 for the neural state c, with the couplings Q (eq. 27) and
    the sensory inputs S (eq. 28) of the sensory state already in ``w``; ``added``
    (14,) is any input added to the neurons (a perturbation), zero otherwise.
    Fills w.fu, w.Q, w.inputs."""
    n = N_NEURON
    for j in range(n):
        w.fu[j] = f1(c[j])                    # the outputs f(u_j)
    neural.couplings(w.s_g, w.fu, P[W1], P[W2], w.Q)
    for i in range(n):
        w.inputs[i] = w.Q[i] + w.S[i] + added[i]     # Q_i + S_i of eq. 8
    neural.neuron_rates(c[:n], c[n:], w.inputs, w.W, w.tau, w.tau_prime, P[BETA], P[U0],
                        dc[:n], dc[n:])


@inline_kernel
def motor_commands(q: np.ndarray, qd: np.ndarray, P: np.ndarray, w: Work) -> None:
    """T_mr (eq. 29), T_mi (eq. 30, with the posture term and the extensions ext. 1-3 added,
    both not in the paper and 0 unless configured), T_m (eq. 9) and T_a = C T_m (eq. 15)
    into ``w``, from w.fu and the sensory state in ``w``."""
    k = w.contact
    c = ContactSignals(k[sensory.CS_RON], k[sensory.CS_ROFF], k[sensory.CS_LON],
                       k[sensory.CS_LOFF], k[sensory.CS_R], k[sensory.CS_L])
    s_rst, s_lst = w.s_g[sensory.SG_RST], w.s_g[sensory.SG_LST]
    th, dth = q[2 * N_SEG:], qd[2 * N_SEG:]
    motor.rhythmic_torques(w.fu, c, s_rst, s_lst, P[RHY0:RHY1], w.T_mr)
    motor.impedance_torques(th, dth, c, s_rst, s_lst, P[IMP0:IMP1], w.T_mi)
    motor.posture_torques(th, dth, c, P[POST0:POST1], w.T_mi)        # not in the paper
    motor.extension_torques(th, dth, c, s_rst, s_lst, P[EXT0:EXT1], w.T_mi)  # not in the paper
    motor.muscle_torques(w.T_mr, w.T_mi, w.T_m)
    motor.joint_torques(w.C, w.T_m, w.T_a)


@kernel
def neural_controller(q: np.ndarray, qd: np.ndarray, feet: tuple, c: np.ndarray,
                      mass: np.ndarray, P: np.ndarray, w: Work, added: np.ndarray,
                      dc: np.ndarray) -> None:
    """The whole neural system of Fig. 5 at one instant: the sensory block (eq. 5,
    20-26, 28), the rhythm generator (eq. 8, 27) and the motor commands (eq. 9, 15,
    29, 30), from the body (q, qd), the feet (``feet``: heel/toe positions and ground
    forces (4, 2), the rest points latched (4,)) and the neurons' state c. Writes dc/dt
    (28,) into ``dc``, T_a and every intermediate into ``w``.

    Not inlined into the loop: its arguments are arrays and the controller's Work, not
    the loop's Model, so one compiled copy serves every scheme and every evaluation of
    the loop, where an inlined one would be compiled again at each."""
    sensory_block(q, qd, feet, mass, P, (w.angle, w.contact, w.s_g, w.S, w.x_r))
    neural_rates(c, P, w, added, dc)
    motor_commands(q, qd, P, w)


class NeuralController:
    """Taga's neural system (eq. 5, 8, 9, 15, 20-30) for one configuration, behind the
    :class:`~taga_mj.sim.state.Controller` protocol (:func:`neural_controller`).

    :func:`taga_mj.sim.simulate.simulate` recognises it and runs the compiled loop; a
    call from Python evaluates the same kernels.
    """

    n_state = N_STATE

    def __init__(self, cfg: Config):
        self.cfg = cfg
        self.P = pack(cfg)
        self.mass = Geometry.from_params(cfg.body).mass
        self.work = new_work(self.P)
        self.W0, self.C = self.work.W, self.work.C
        self.tau, self.tau_prime = self.work.tau, self.work.tau_prime
        self._zero = np.zeros(N_NEURON)

    def initial_state(self) -> np.ndarray:
        """(28,): u_1..u_14 and v_i = v of list K(b)."""
        ic = self.cfg.initial
        return np.array(ic.u + (ic.v,) * neural.N_NEURON, dtype=float)

    def _evaluate(self, frame: BodyFrame, c: np.ndarray) -> np.ndarray:
        dc = np.empty(N_STATE)
        feet = (np.asarray(frame.pos, float), np.asarray(frame.F_g, float),
                np.asarray(frame.latch.x_rest, float))
        neural_controller(np.asarray(frame.q, float), np.asarray(frame.qd, float), feet,
                          np.asarray(c, float), self.mass, self.P, self.work, self._zero, dc)
        return dc

    def __call__(self, t: float, frame: BodyFrame, c: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """(T_a (7,), dc/dt (28,)) for the body ``frame`` and neural state ``c``."""
        dc = self._evaluate(frame, c)
        return self.work.T_a.copy(), dc

    def record(self, t: float, frame: BodyFrame, c: np.ndarray) -> ControllerRecord:
        """Every intermediate of the evaluation at (t, frame, c), as arrays."""
        dc = self._evaluate(frame, c)
        return record_of(np.asarray(c, float), dc, self.work)


def record_fields(c, dc, Q, S, angle, contact, s_g, T_mr, T_mi, T_m, T_a) -> ControllerRecord:
    """The :class:`ControllerRecord` of arrays laid out as in :class:`Work` (``angle`` as
    sensory.ANGLE_FIELDS, ``s_g`` with s_rst, s_lst last), for one evaluation or stacked
    over records (leading axes kept); copies."""
    n = N_NEURON
    a = np.asarray(angle)
    g = np.asarray(s_g)
    cp = lambda x: np.array(x, dtype=float, copy=True)  # noqa: E731
    return ControllerRecord(
        u=cp(c[..., :n]), v=cp(c[..., n:]), du=cp(dc[..., :n]), dv=cp(dc[..., n:]), Q=cp(Q),
        S=cp(S), phi=cp(a[..., 0]), phidot=cp(a[..., 1]), s_g=cp(g[..., :6]),
        s_rst=cp(g[..., 6]), s_lst=cp(g[..., 7]), contact=cp(contact), T_mr=cp(T_mr),
        T_mi=cp(T_mi), T_m=cp(T_m), T_a=cp(T_a), cop=cp(a[..., 6:8]), cog=cp(a[..., 2:4]),
        cog_vel=cp(a[..., 4:6]))


def record_of(c: np.ndarray, dc: np.ndarray, w: Work) -> ControllerRecord:
    """The :class:`ControllerRecord` of an evaluation held in ``w`` (copies)."""
    return record_fields(c, dc, w.Q, w.S, w.angle, w.contact, w.s_g, w.T_mr, w.T_mi, w.T_m,
                         w.T_a)
