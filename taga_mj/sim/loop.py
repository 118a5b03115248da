"""The one closed loop: every engine, every controller, whole runs in compiled code.

A run is a call of :func:`run_steps`, a kernel (:mod:`taga_mj.jit`) that advances
the body, the controller and the ground latches step after step, checks for a fall
after every step, notes every touchdown and lift-off (at the step's end with
``sim.switching = "held"``; at the crossing itself with ``"located"``, where
:func:`step_located` splits the step at every switch of :mod:`taga_mj.sim.switching`), and
writes a record every ``record_dt`` into preallocated arrays; it returns to Python
only when the run (or a chunk of it, for progress output) is done, at a fall, or
when the event buffer is full. :func:`taga_mj.sim.simulate.simulate` drives it.

The three schemes (``Model.num.scheme``):

* ``NATIVE``: MuJoCo's ``mj_step`` (RK4 or implicitfast, as set on the model).
  Ground (eq. 11), passive (eq. 12) and active torques are computed once at the
  start of the step and held over it; the controller's state is advanced by
  classical RK4 with the body held (its sensory state fixed, eq. 8 re-evaluated
  at each stage).
* ``COUPLED``: the paper's scheme in MuJoCo's minimal coordinates, one classical
  RK4 over (qpos, qvel) and the controller state, every stage evaluating eq. 11,
  eq. 12 and the controller and calling ``mj_forward`` for the accelerations.
* ``REFERENCE``: the paper's Appendix (eq. 16-19, :mod:`taga_mj.model.body.dynamics`), the
  same RK4 over (q, qd, c) with the velocity projection of eq. 19 after each step.

RK4 is written once, :func:`rk4_combine`, for all of them; Gill's tableau and the
Bogacki-Shampine pair of the error-controlled step (:mod:`taga_mj.sim.adaptive`, the same
loop on a step of its own length) beside it. The scheme is also the type
of ``Model.scheme_tag``, so numba compiles :func:`run_steps` once per scheme, when a run
first uses it, with only that scheme's step inside (:func:`scheme_step`).

Controllers (``Model.ctrl_kind``): ``NEURAL`` (:func:`taga_mj.model.neural.controller.
neural_controller`), ``TORQUE`` (joint torques as data: a PD hold of a posture
plus a sum of sines, which covers the passive body, the seeded random torques and
the posture holds of the checks) and ``PYTHON`` (any object with the
:class:`~taga_mj.sim.state.Controller` protocol, called from the compiled loop
through numba's object mode at every stage: the interpreted path for users' own
controllers).

Perturbations are data (:class:`taga_mj.sim.schedule.Schedule`), not callbacks.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import objmode
from numba.extending import overload

from ..config.packing import EXT0, EXT1, GROUND0, GROUND1, PASSIVE0, PASSIVE1
from ..jit import MJ_STAGE_VEL, call_kernel, inline_kernel, kernel, mj_forward, mj_forward_skip, mj_step
from ..model.body import segments as B
from ..model.body.coords import CoordArrays, from_inertial, to_inertial
from ..model.body.dynamics import RefWork, accelerations, new_ref_work, project_velocities
from ..model.body.ground import ContactLatch, ground_forces, update_latches
from ..model.body.passive import passive_torques
from ..model.body.segments import N_JOINT, N_Q, N_SEG, BodyArrays, contact_points
from ..model.frame import BodyFrame
from ..model.neural.controller import U0, Work, derive, neural_controller, neural_rates
from ..model.neural.sensory import A_PHI
from ..model.torques import HoldSpec, hold_torques
from .crossing import (HI as BR_HI, MAX_ITER, bracket_before, bracket_drop_hi, bracket_past,
                       bracket_restart, bracket_start, bracket_trial, new_bracket)
from ..layout import Layout
from .switching import (KINDS, N_SWITCH, crossed_breakpoint, earliest_change,
                        switch_values)

NATIVE, COUPLED, REFERENCE = 0, 1, 2
SCHEMES = {"native": NATIVE, "coupled": COUPLED, "reference": REFERENCE}
SCHEME_NAMES = {v: k for k, v in SCHEMES.items()}
#: The 4-stage method of the coupled and reference schemes (sim.rk; native's controller
#: stages are classical RK4 always).
CLASSIC, GILL, BS3 = 0, 1, 2
RK = {"classic": CLASSIC, "gill": GILL}
#: Located switching: at most this many crossings are located in one step (the rest of
#: a step that has more is taken as one, held; Scratch.stats counts both).
MAX_LOCATED = 64
NEURAL, TORQUE, PYTHON = 0, 1, 2


# Compile-time tags: the scheme travels in Model both as an int (for Python) and as the
# *type* of an empty tuple, so that numba compiles a separate loop for each scheme a run
# uses, when it is first used, holding only that scheme's code (:func:`scheme_step`).
class NativeScheme(NamedTuple):
    """Tag of the NATIVE scheme."""


class CoupledScheme(NamedTuple):
    """Tag of the COUPLED scheme."""


class ReferenceScheme(NamedTuple):
    """Tag of the REFERENCE scheme."""


#: The tag of each scheme, by its int.
SCHEME_TAGS = {NATIVE: NativeScheme(), COUPLED: CoupledScheme(), REFERENCE: ReferenceScheme()}

#: Fall criteria: pelvis below 0.6 m, trunk tilted over 45 deg.
PELVIS_MIN_HEIGHT = 0.6
TRUNK_TILT_MAX = math.radians(45.0)

#: Return codes of :func:`run_steps`.
RUNNING, FELL_PELVIS, FELL_TRUNK, DIVERGED, EVENTS_FULL = 0, 1, 2, 3, 4

#: The record row (one per record): time, the state, the body's forces and, for the
#: neural controller, its intermediates as its Work holds them (``angle`` as
#: sensory.ANGLE_FIELDS, ``s_g`` with s_rst, s_lst last). The loop's column constants
#: below are generated from it; :func:`write_record` writes a row by them and
#: :mod:`taga_mj.sim.simulate` reads it back by name.
RECORD = Layout((("t", ()), ("q", (N_Q,)), ("qd", (N_Q,)), ("F_g", (4, 2)),
                 ("T_p", (N_JOINT,)), ("T_a", (N_JOINT,)), ("Q", (14,)), ("S", (14,)),
                 ("angle", (8,)), ("contact", (6,)), ("s_g", (8,)), ("T_mr", (20,)),
                 ("T_mi", (20,)), ("T_m", (20,))))
(R_T, R_Q, R_QD, R_FG, R_TP, R_TA, R_Q27, R_S, R_ANGLE, R_CONTACT, R_SG, R_TMR, R_TMI,
 R_TM) = (RECORD.start[name] for name in RECORD.names)
N_COLS = RECORD.width

#: The event row (one per latch change): t, the point (index in body.CONTACTS), 1
#: touchdown / 0 lift-off, then the state just after the change: the latches (engaged,
#: x_rest), q, qd (inertial, N_Q each) and c (the rest of the row, from EV_C). With
#: sim.switching = located that state is where the loop landed on the crossing (within
#: switching.TOL_T of it); held, the end of the step. taga_mj.analysis.floquet's loop map
#: reads it.
EVENT = Layout((("t", ()), ("point", ()), ("on", ()), ("engaged", (4,)), ("x_rest", (4,)),
                ("q", (N_Q,)), ("qd", (N_Q,))))
EV_T, EV_POINT, EV_ON, EV_ENGAGED, EV_REST, EV_Q, EV_QD = (EVENT.start[name]
                                                          for name in EVENT.names)
EV_C = EVENT.width

#: The run's counters, an int array kept across calls of the loop (:func:`new_counters`):
#: steps taken on the run's grid of ``m.num.dt``, records written, events written in this call,
#: parameter changes applied (rows of Schedule.changes).
COUNTERS = ("steps", "records", "events", "changes")
C_STEPS, C_RECORDS, C_EVENTS, C_CHANGES = range(len(COUNTERS))
#: The run's clock, a float array: the time reached, the origin of the grid of ``m.num.dt``
#: and the steps on that grid before the counters' first (so that step i ends at
#: origin + (i + 1 + offset) dt).
CLOCK = ("t", "origin", "offset")
K_T, K_ORIGIN, K_OFFSET = range(len(CLOCK))


def new_counters() -> np.ndarray:
    """Zeroed counters (:data:`COUNTERS`)."""
    return np.zeros(len(COUNTERS), dtype=np.int64)


def new_clock(t: float, origin: float, offset: float) -> np.ndarray:
    """A clock (:data:`CLOCK`) at time t on the grid from ``origin``."""
    return np.array([t, origin, offset])


_HALF_PI = math.pi / 2
#: Columns of MuJoCo's xfrc_applied (force x, y, z, torque x, y, z, world frame): the
#: paper's x force, its y force (MuJoCo's z), and its clockwise torque (about +y, coords.py).
XFRC_FX, XFRC_FZ, XFRC_TY = 0, 2, 4


class Numerics(NamedTuple):
    """How a run steps: the scheme and the settings of ``cfg.sim`` the loop reads."""

    scheme: int                 # NATIVE, COUPLED or REFERENCE (its type: Model.scheme_tag)
    dt: float                   # the step [s] (the grid of records and of held switching)
    located: bool               # sim.switching == "located" (taga_mj.sim.switching)
    rk: int                     # CLASSIC, GILL, or BS3 (adaptive; coupled and reference)
    adaptive: bool              # sim.step == "adaptive" (taga_mj.sim.adaptive)
    rtol: float                 # adaptive: the error tolerances and the longest step [s]
    atol: float
    h_max: float
    project: bool               # reference: the velocity projection of eq. 19


class MjViews(NamedTuple):
    """MuJoCo's model and data as the loop reads and writes them (:data:`NO_MUJOCO` for
    the reference engine, which has none)."""

    contact: bool               # MuJoCo's own contact instead of eq. 11 (native only)
    joints: bool                # MuJoCo's own joint limits and damping instead of eq. 12
    m_ptr: int                  # MjModel._address
    d_ptr: int                  # MjData._address
    qpos: np.ndarray            # views of MjData
    qvel: np.ndarray
    qacc: np.ndarray
    ctrl: np.ndarray
    xfrc: np.ndarray
    sensordata: np.ndarray      # MuJoCo's own contact and limits are read here
    timestep: np.ndarray        # (1,) view of MjModel.opt.timestep
    seg_body: np.ndarray        # (8,) MuJoCo body id of each segment
    grf_adr: np.ndarray         # (4,) sensordata address of each grf_<point> sensor
    limit_adr: np.ndarray       # (7,) sensordata address of each limit_<joint> sensor
    hinge_dof: np.ndarray       # (7,) dof (= qpos address, mjcf.compile_model) of each hinge
    gear: np.ndarray            # (7,) motor gear (sign of the hinge in A^T C)
    hinge_damping: np.ndarray   # (7,) MuJoCo's damping of each hinge (eq. 12's b1, b2)
    hinge_mid: np.ndarray       # (7,) middle of each hinge's range (which limit is near)


def _no_mujoco() -> MjViews:
    f = np.zeros(0)
    i = np.zeros(0, dtype=np.int64)
    return MjViews(contact=False, joints=False, m_ptr=0, d_ptr=0, qpos=f, qvel=f, qacc=f,
                   ctrl=f, xfrc=np.zeros((0, 6)), sensordata=f, timestep=f, seg_body=i,
                   grf_adr=i, limit_adr=i, hinge_dof=i, gear=f, hinge_damping=f, hinge_mid=f)


#: The views of an engine without MuJoCo (the reference engine): empty, of the types the
#: compiled loop is typed with, never read (the reference scheme's step is compiled alone).
NO_MUJOCO = _no_mujoco()


class Model(NamedTuple):
    """Everything fixed for a run (see :func:`taga_mj.sim.simulate.simulate`): the body,
    which forces act, the controller's kind, how the run steps, MuJoCo's views and the
    joint torques of a TORQUE controller."""

    scheme_tag: NamedTuple      # SCHEME_TAGS[num.scheme]: the scheme as a type
    num: Numerics
    body: BodyArrays
    coords: CoordArrays
    use_ground: bool
    use_passive: bool
    use_gravity: bool
    ctrl_kind: int
    n_c: int                    # controller state size
    mj: MjViews
    hold: HoldSpec              # TORQUE: the joint torques (taga_mj.model.torques)


class LoopState(NamedTuple):
    """The state the loop advances, in place: the 24 inertial coordinates and their rates
    (:mod:`taga_mj.model.body.coords`), the controller state c (the neurons' u, v of eq.
    8 for the neural controller), the ground latches of eq. 11 (``engaged`` (4,)
    bool, ``x_rest`` (4,) the rest point latched at each heel's and toe's touchdown) and
    the packed parameters P (:mod:`taga_mj.config.packing`), which a run's schedule
    changes (its u0 course, its parameter changes). A stage of a step evaluates another
    (q, qd, c) with the same latches and parameters."""

    q: np.ndarray
    qd: np.ndarray
    c: np.ndarray
    engaged: np.ndarray
    x_rest: np.ndarray
    P: np.ndarray


class Schedule(NamedTuple):
    """Perturbations as arrays (built by :mod:`taga_mj.sim.schedule`).

    pulses: (n, 6) rows (segment, t_on, t_off, F_x [N], F_y [N], M [N m, clockwise]) at
      the segment's centre of mass, active for t_on <= t < t_off.
    u0: (n, 2) rows (t, u0): a piecewise-linear time course of the tonic input (held
      before the first and after the last row); empty: P's u0.
    periodic: (n, 6) rows (neuron, amplitude, frequency [Hz], phase [rad], t_on, t_off):
      amplitude sin(2 pi f t + phase) added to that neuron's input.
    changes: (n, 3) rows (t, index in P, value), sorted by t, applied at the first step
      starting at or after t.
    """

    pulses: np.ndarray
    u0: np.ndarray
    periodic: np.ndarray
    changes: np.ndarray


#: Columns of Schedule.pulses, .periodic, .u0 and .changes rows.
PULSE_SEGMENT, PULSE_ON, PULSE_OFF, PULSE_FX, PULSE_FY, PULSE_M = range(6)
PERIODIC_NEURON, PERIODIC_AMPLITUDE, PERIODIC_FREQUENCY, PERIODIC_PHASE = range(4)
PERIODIC_ON, PERIODIC_OFF = 4, 5
U0_T, U0_VALUE = 0, 1
CHANGE_T, CHANGE_INDEX, CHANGE_VALUE = 0, 1, 2


class Scratch(NamedTuple):
    """Work arrays of the loop, allocated once per run (:func:`new_scratch`); n_x is 10
    (qpos, qvel) for MuJoCo and 24 (q, qd) for the reference engine."""

    pos: np.ndarray     # (4, 2) heel/toe positions, velocities, offsets
    vel: np.ndarray
    r: np.ndarray
    F_g: np.ndarray     # (4, 2)
    T_p: np.ndarray     # (7,)
    T_a: np.ndarray     # (7,)
    T_tmp: np.ndarray   # (7,) scratch
    added: np.ndarray   # (14,) perturbation input to the neurons
    kx: np.ndarray      # (4, n_x) RK4 stage rates of the positions
    kv: np.ndarray      # (4, n_x) of the velocities
    kc: np.ndarray      # (4, n_c) of the controller state
    x0: np.ndarray      # (n_x,) coupled: qpos, qvel at the start of the step
    v0: np.ndarray
    x: np.ndarray       # (n_x,) stage positions, velocities, controller state
    v: np.ndarray
    c: np.ndarray
    q: np.ndarray       # (24,) stage inertial state
    qd: np.ndarray
    Q_ext: np.ndarray   # (24,) scheduled pulses as generalised forces (reference)
    ref: RefWork        # reference-engine workspace
    prev: np.ndarray    # (4,) bool latches before the step
    kin_ok: np.ndarray  # (1,) bool: pos, vel, r hold the kinematics of the current state
    sw: np.ndarray      # (4, N_SWITCH) located switching: values at start, trial, lo, hi
    q_s: np.ndarray     # (24,) located switching: the (sub)step's start state
    qd_s: np.ndarray
    c_s: np.ndarray     # (n_c,)
    q_h: np.ndarray     # (24,) located switching: the state at the bracket's far end
    qd_h: np.ndarray
    c_h: np.ndarray     # (n_c,)
    eval_ok: np.ndarray  # (1,) bool: s, w hold the evaluation at the current state (located)
    stats: np.ndarray   # (3 + N_SWITCH,) int: crossings located, trial sub-steps, steps over
    #                     MAX_LOCATED, then the crossings located of each function
    ad: np.ndarray      # (2,) adaptive: the next step's length [s] (0: not chosen yet), and
    #                     the last accepted step's error estimate
    k0_ok: np.ndarray   # (1,) bool adaptive: kx[0], kv[0] hold stage 1's rates at this state
    mid: np.ndarray     # (1,) bool adaptive: inside a record interval (a return before its end)
    ad_stats: np.ndarray  # (3,) int adaptive: steps accepted, rejected, taken at H_MIN
    br: np.ndarray      # located switching: the crossing search's bracket (sim.crossing)
    br_j: np.ndarray    # (1,) int: the function whose crossing it located last
    mj_at: np.ndarray   # (1,) bool: MjData holds the stage's qpos, qvel (step_coupled)


def new_scratch(n_x: int, n_c: int) -> Scratch:
    """A zeroed :class:`Scratch` for n_x positions (and velocities) and n_c controller
    states."""
    z = np.zeros
    fields = dict(pos=(4, 2), vel=(4, 2), r=(4, 2), F_g=(4, 2), T_p=N_JOINT, T_a=N_JOINT,
                  T_tmp=N_JOINT, added=14, kx=(4, n_x), kv=(4, n_x), kc=(4, n_c), x0=n_x,
                  v0=n_x, x=n_x, v=n_x, c=n_c, q=N_Q, qd=N_Q, Q_ext=N_Q,
                  sw=(4, N_SWITCH), q_s=N_Q, qd_s=N_Q, c_s=n_c, q_h=N_Q, qd_h=N_Q, c_h=n_c)
    return Scratch(**{k: z(v) for k, v in fields.items()}, ref=new_ref_work(),
                   prev=z(4, dtype=np.bool_), kin_ok=z(1, dtype=np.bool_),
                   eval_ok=z(1, dtype=np.bool_),
                   stats=z(3 + N_SWITCH, dtype=np.int64), ad=z(2),
                   k0_ok=z(1, dtype=np.bool_),
                   mid=z(1, dtype=np.bool_), ad_stats=z(3, dtype=np.int64),
                   br=new_bracket(), br_j=z(1, dtype=np.int64),
                   mj_at=z(1, dtype=np.bool_))


class LoopIO(NamedTuple):
    """What a call of the loop writes besides the state, and how: the run's clock and
    counters (:data:`CLOCK`, :data:`COUNTERS`, kept across calls), its records (a row
    every ``every`` steps: :data:`RECORD` in ``rec``, the controller state and its rate in
    ``rec_c``, ``rec_dc``; zero rows: none), the latch changes of this call (``events``,
    :data:`EVENT` rows), whether to check for a fall after every step (``check_fall``) and
    to record the state at one (``record_fall``)."""

    clock: np.ndarray
    count: np.ndarray
    rec: np.ndarray
    rec_c: np.ndarray
    rec_dc: np.ndarray
    events: np.ndarray
    every: int
    check_fall: bool
    record_fall: bool


# -- the schedule ------------------------------------------------------------------------

@inline_kernel
def schedule_inputs(t: float, sched: Schedule, P: np.ndarray, added: np.ndarray) -> None:
    """At time t: the tonic input u0 of a u0 time course (into P; without a course P's
    u0 stands, whatever parameter changes made it) and the added neural inputs (into
    ``added``)."""
    n = sched.u0.shape[0]
    if n > 0:
        tab = sched.u0
        T, V = U0_T, U0_VALUE
        if t <= tab[0, T]:
            P[U0] = tab[0, V]
        elif t >= tab[n - 1, T]:
            P[U0] = tab[n - 1, V]
        else:
            k = 0
            while tab[k + 1, T] < t:
                k += 1
            a = (t - tab[k, T]) / (tab[k + 1, T] - tab[k, T])
            P[U0] = tab[k, V] + a * (tab[k + 1, V] - tab[k, V])
    if sched.periodic.shape[0] == 0:
        return                          # added stays zero
    added[:] = 0.0
    for k in range(sched.periodic.shape[0]):
        row = sched.periodic[k]
        if row[PERIODIC_ON] <= t < row[PERIODIC_OFF]:
            added[int(row[PERIODIC_NEURON])] += row[PERIODIC_AMPLITUDE] * math.sin(
                2.0 * math.pi * row[PERIODIC_FREQUENCY] * t + row[PERIODIC_PHASE])


@inline_kernel
def apply_changes(t: float, count: np.ndarray, sched: Schedule, P: np.ndarray, w: Work) -> bool:
    """The parameter changes due at t (``sched.changes`` from row count[C_CHANGES] on) into P,
    the derived constants remade (True when any was due)."""
    changed = False
    nch = sched.changes.shape[0]
    while count[C_CHANGES] < nch and sched.changes[count[C_CHANGES], CHANGE_T] <= t + 1e-12:
        P[int(sched.changes[count[C_CHANGES], CHANGE_INDEX])] = sched.changes[count[C_CHANGES], CHANGE_VALUE]
        count[C_CHANGES] += 1
        changed = True
    if changed:
        derive(P, w)
    return changed


@inline_kernel
def next_time_event(t: float, t_end: float, sched: Schedule) -> float:
    """The first scheduled time strictly inside (t, t_end): a pulse's or a periodic
    input's onset or end, a knot of the u0 course (t_end when there is none); located
    switching splits a step there (:mod:`taga_mj.sim.switching`)."""
    best = t_end
    for k in range(sched.pulses.shape[0]):
        for col in (PULSE_ON, PULSE_OFF):
            te = sched.pulses[k, col]
            if t < te < best:
                best = te
    for k in range(sched.periodic.shape[0]):
        for col in (PERIODIC_ON, PERIODIC_OFF):
            te = sched.periodic[k, col]
            if t < te < best:
                best = te
    for k in range(sched.u0.shape[0]):
        te = sched.u0[k, U0_T]
        if t < te < best:
            best = te
    return best


# -- the controllers ---------------------------------------------------------------------

def _python_stage(t, q, qd, c, latch, kin, T_a, dc):
    """Object-mode call of the user's Python controller (slot set by simulate)."""
    (engaged, x_rest), (pos, vel, F_g, T_p) = latch, kin
    fr = BodyFrame(q.copy(), qd.copy(), pos.copy(), vel.copy(), F_g.copy(),
                   ContactLatch(engaged.copy(), x_rest.copy()), T_p.copy())
    ta, rate = PYTHON_CONTROLLER[0](t, fr, c.copy())
    T_a[:] = ta
    if dc.shape[0]:
        dc[:] = rate


#: The Python controller of the running PYTHON-kind loop (one per process at a time).
PYTHON_CONTROLLER: list = [None]


@call_kernel
def python_stage(t, q, qd, c, latch, kin, T_a, dc) -> None:
    """The PYTHON controller at one stage, through numba's object mode: its torques into
    T_a and its state's rate into dc, from the body (q, qd), its state c, the ground's
    latches (engaged, x_rest) and the body's kinematics and forces (pos, vel, F_g, T_p)."""
    with objmode():
        _python_stage(t, q, qd, c, latch, kin, T_a, dc)


@inline_kernel
def body_forces(q: np.ndarray, qd: np.ndarray, engaged: np.ndarray, x_rest: np.ndarray,
                m: Model, P: np.ndarray, s: Scratch) -> None:
    """The body at one instant: heel/toe kinematics, ground forces (eq. 11) and passive
    torques (eq. 12) into s.pos, s.vel, s.r, s.F_g, s.T_p. The kinematics are taken as
    they are when s.kin_ok says the loop has just computed them for this state (after a
    step, for the latches)."""
    if not s.kin_ok[0]:
        contact_points(q, qd, m.body.foot, s.pos, s.vel, s.r)
    s.kin_ok[0] = False
    if m.use_ground and not m.mj.contact:
        ground_forces(s.pos, s.vel, engaged, x_rest, P[GROUND0:GROUND1], P[EXT0:EXT1], s.F_g)
    else:
        s.F_g[:, :] = 0.0
    if m.use_passive and not m.mj.joints:
        passive_torques(q[2 * N_SEG:], qd[2 * N_SEG:], P[PASSIVE0:PASSIVE1], s.T_p)
    else:
        s.T_p[:] = 0.0


@inline_kernel
def evaluate(t: float, state: LoopState, m: Model, sched: Schedule,
             s: Scratch, w: Work, dc: np.ndarray) -> None:
    """One stage: the body's forces, then the controller (T_a into s.T_a, dc/dt into dc)."""
    q, qd, c, engaged, x_rest, P = state
    body_forces(q, qd, engaged, x_rest, m, P, s)
    if m.mj.contact or m.mj.joints:
        mujoco_frame(q, qd, m, s)
    if m.ctrl_kind == NEURAL:
        schedule_inputs(t, sched, P, s.added)
        neural_controller(q, qd, (s.pos, s.F_g, x_rest), c, m.body.mass, P, w, s.added, dc)
        copy_into(w.T_a, s.T_a)
    elif m.ctrl_kind == TORQUE:
        hold_torques(t, q[2 * N_SEG:], qd[2 * N_SEG:], m.hold, s.T_a)
    else:
        python_stage(t, q, qd, c, (engaged, x_rest), (s.pos, s.vel, s.F_g, s.T_p), s.T_a, dc)


@kernel
def evaluate_once(t: float, state: LoopState, m: Model,
                  sched: Schedule, s: Scratch, w: Work, dc: np.ndarray) -> None:
    """:func:`evaluate`, not inlined: for the rare evaluations (a crossing landed on, the
    record at a fall; keeping them out of line keeps the step's code small)."""
    evaluate(t, state, m, sched, s, w, dc)


#: numba's options for the compiled form of a tag-dispatched function (as kernel's).
_TAGGED = {"_nrt": False, "fastmath": False, "error_model": "numpy"}


def _tag(m, field: str):
    """The class of the tag ``field`` of the numba type of a Model ``m``."""
    return m.types[m.fields.index(field)].instance_class


@kernel
def mujoco_frame(q: np.ndarray, qd: np.ndarray, m: Model, s: Scratch) -> None:
    """MuJoCo's own contact forces into s.F_g (``m.mj.contact``) and its joint limit and
    damping torques into s.T_p (``m.mj.joints``): ``mj_forward`` at (q, qd) with the last
    joint torques and no applied forces, read from the MJCF's sensors ``grf_*`` (the net
    contact force on each heel and toe, world frame: F_x, F_y = its x, z) and
    ``limit_*`` (``jointlimitfrc``), plus the hinges' damping -b qvel; T_p in the paper's
    sign through each motor's gear. The paper's halves are left as they are. Where
    s.mj_at says MjData holds the state's qpos, qvel already (a stage of
    :func:`step_coupled`), they are taken as they are."""
    F_g, T_p = s.F_g, s.T_p
    if s.mj_at[0]:
        s.mj_at[0] = False
    else:
        from_inertial(q, qd, m.coords, m.mj.qpos, m.mj.qvel)
    m.mj.xfrc[:, :] = 0.0
    mj_forward(m.mj.m_ptr, m.mj.d_ptr)
    if m.mj.contact:
        for k in range(4):
            a = m.mj.grf_adr[k]
            F_g[k, 0] = m.mj.sensordata[a]
            F_g[k, 1] = m.mj.sensordata[a + 2]
    if m.mj.joints:
        for j in range(N_JOINT):
            dof = m.mj.hinge_dof[j]
            # jointlimitfrc is the limit row's force (>= 0); its generalized force pushes
            # away from the nearer bound: + at the lower, - at the upper
            side = 1.0 if m.mj.qpos[dof] < m.mj.hinge_mid[j] else -1.0
            T_p[j] = m.mj.gear[j] * (side * m.mj.sensordata[m.mj.limit_adr[j]]
                                  - m.mj.hinge_damping[j] * m.mj.qvel[dof])


@inline_kernel
def state_rate_held(t: float, state: LoopState, m: Model,
                    sched: Schedule, s: Scratch, w: Work,
                    dc: np.ndarray) -> None:
    """dc/dt with the body held at the start of the step (inner RK4 stages of NATIVE):
    the sensory state in ``w`` is kept, eq. 8 (with eq. 27) is re-evaluated."""
    q, qd, c, engaged, x_rest, P = state
    if m.ctrl_kind == NEURAL:
        schedule_inputs(t, sched, P, s.added)
        neural_rates(c, P, w, s.added, dc)
    elif m.ctrl_kind == PYTHON:
        python_stage(t, q, qd, c, (engaged, x_rest), (s.pos, s.vel, s.F_g, s.T_p), s.T_tmp,
                     dc)


# -- applying forces to MuJoCo --------------------------------------------------------------

@inline_kernel
def apply_mujoco(t: float, m: Model, sched: Schedule, s: Scratch) -> None:
    """ctrl = T_p + T_a on the joint motors (T_a alone with MuJoCo's own contact, whose
    limits and damping MuJoCo applies itself); eq. 11's ground forces on each foot (their
    sum at the foot's centre of mass and their clockwise moment about it = the torque
    about +y) and the scheduled pulses as xfrc_applied."""
    for j in range(N_JOINT):        # MuJoCo's own contact: its limits and damping act
        m.mj.ctrl[j] = s.T_a[j] if m.mj.joints else s.T_a[j] + s.T_p[j]
    m.mj.xfrc[:, :] = 0.0
    if not m.mj.contact:
        for k in range(4):
            b = m.mj.seg_body[B.CONTACT_FOOT[k]]
            m.mj.xfrc[b, XFRC_FX] += s.F_g[k, 0]
            m.mj.xfrc[b, XFRC_FZ] += s.F_g[k, 1]
            m.mj.xfrc[b, XFRC_TY] += B.clockwise_moment(s.r[k, 0], s.r[k, 1], s.F_g[k, 0],
                                                     s.F_g[k, 1])
    for k in range(sched.pulses.shape[0]):
        row = sched.pulses[k]
        if row[PULSE_ON] <= t < row[PULSE_OFF]:
            b = m.mj.seg_body[int(row[PULSE_SEGMENT])]
            m.mj.xfrc[b, XFRC_FX] += row[PULSE_FX]
            m.mj.xfrc[b, XFRC_FZ] += row[PULSE_FY]
            m.mj.xfrc[b, XFRC_TY] += row[PULSE_M]


@inline_kernel
def pulse_forces(t: float, sched: Schedule, Qg: np.ndarray) -> None:
    """The scheduled pulses as generalised forces on (x, y, theta) of their segments."""
    for k in range(sched.pulses.shape[0]):
        row = sched.pulses[k]
        if row[PULSE_ON] <= t < row[PULSE_OFF]:
            i = int(row[PULSE_SEGMENT])
            Qg[i] += row[PULSE_FX]
            Qg[N_SEG + i] += row[PULSE_FY]
            Qg[2 * N_SEG + i] += row[PULSE_M]


@kernel
def copy_into(src: np.ndarray, dst: np.ndarray) -> None:
    """dst[:] = src for 1-d arrays of equal length (without the temporary a slice
    assignment may make)."""
    for i in range(dst.shape[0]):
        dst[i] = src[i]


# -- RK4, once -------------------------------------------------------------------------------

@kernel
def rk4_combine(y0: np.ndarray, k: np.ndarray, h: float, out: np.ndarray) -> None:
    """Classical RK4: out = y0 + h/6 (k1 + 2 k2 + 2 k3 + k4), k (4, n)."""
    for i in range(y0.shape[0]):
        out[i] = y0[i] + h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])


@kernel
def rk4_stage(y0: np.ndarray, k: np.ndarray, stage: int, h: float, out: np.ndarray) -> None:
    """The state at RK4 stage ``stage`` (1..3): y0 + a h k[stage - 1], a = 1/2, 1/2, 1."""
    a = 1.0 if stage == 3 else 0.5
    for i in range(y0.shape[0]):
        out[i] = y0[i] + a * h * k[stage - 1, i]


_SQRT2 = math.sqrt(2.0)
#: The Runge-Kutta-Gill method (Gill 1951; section 4.6 of the paper) as a Butcher
#: tableau: stage times 0, 1/2, 1/2, 1 as classical RK4, a_31 = (sqrt2 - 1)/2,
#: a_32 = (2 - sqrt2)/2, a_42 = -sqrt2/2, a_43 = 1 + sqrt2/2, weights
#: 1/6, (2 - sqrt2)/6, (2 + sqrt2)/6, 1/6. Gill's storage-saving form (with its
#: rounding-error register) is the same method in exact arithmetic; this tableau form
#: differs from it in rounding only.
GILL_A = np.array([[0.0, 0.0, 0.0],
                   [0.5, 0.0, 0.0],
                   [(_SQRT2 - 1.0) / 2.0, (2.0 - _SQRT2) / 2.0, 0.0],
                   [0.0, -_SQRT2 / 2.0, 1.0 + _SQRT2 / 2.0]])
GILL_B = np.array([1.0 / 6.0, (2.0 - _SQRT2) / 6.0, (2.0 + _SQRT2) / 6.0, 1.0 / 6.0])


@kernel
def tableau_stage(A: np.ndarray, y0: np.ndarray, k: np.ndarray, stage: int, h: float,
                  out: np.ndarray) -> None:
    """The state at stage ``stage`` (1..3) of the tableau A (Gill's, Bogacki-Shampine's):
    y0 + h sum_j a_sj k_j."""
    for i in range(y0.shape[0]):
        acc = 0.0
        for j in range(stage):
            acc += A[stage, j] * k[j, i]
        out[i] = y0[i] + h * acc


@kernel
def gill_combine(y0: np.ndarray, k: np.ndarray, h: float, out: np.ndarray) -> None:
    """Runge-Kutta-Gill: out = y0 + h sum_s b_s k_s, k (4, n)."""
    for i in range(y0.shape[0]):
        out[i] = y0[i] + h * (GILL_B[0] * k[0, i] + GILL_B[1] * k[1, i]
                              + GILL_B[2] * k[2, i] + GILL_B[3] * k[3, i])


#: The Bogacki-Shampine 3(2) pair (Bogacki and Shampine 1989; ``solve_ivp``'s RK23), the
#: error-controlled step's method (``sim.step = "adaptive"``): stage times 0, 1/2, 3/4, 1,
#: a_21 = 1/2, a_32 = 3/4, a_4j = the third-order weights 2/9, 1/3, 4/9 (so that the fourth
#: stage is evaluated at the step's end: first same as last), and the error of the step,
#: h sum_s e_s k_s, with e = the third-order less the second-order weights (7/24, 1/4,
#: 1/3, 1/8).
BS3_A = np.array([[0.0, 0.0, 0.0],
                  [0.5, 0.0, 0.0],
                  [0.0, 0.75, 0.0],
                  [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0]])
BS3_E = np.array([2.0 / 9.0 - 7.0 / 24.0, 1.0 / 3.0 - 1.0 / 4.0, 4.0 / 9.0 - 1.0 / 3.0,
                  -1.0 / 8.0])


@kernel
def step_error(y0: np.ndarray, y1: np.ndarray, k: np.ndarray, h: float, rtol: float,
               atol: float) -> float:
    """The Bogacki-Shampine step's error estimate h sum_s e_s k_s, each component over
    atol + rtol max(|y0|, |y1|), in the largest of them (the max norm)."""
    worst = 0.0
    for i in range(y0.shape[0]):
        e = h * (BS3_E[0] * k[0, i] + BS3_E[1] * k[1, i] + BS3_E[2] * k[2, i]
                 + BS3_E[3] * k[3, i])
        sc = atol + rtol * max(abs(y0[i]), abs(y1[i]))
        r = abs(e) / sc
        if r != r:
            return math.inf         # a non-finite step is rejected
        if r > worst:
            worst = r
    return worst


@inline_kernel
def rk_stage(rk: int, y0: np.ndarray, k: np.ndarray, stage: int, h: float,
             out: np.ndarray) -> None:
    """Stage ``stage`` (1..3) of the method ``rk`` (CLASSIC, GILL or BS3)."""
    if rk == GILL:
        tableau_stage(GILL_A, y0, k, stage, h, out)
    elif rk == BS3:
        tableau_stage(BS3_A, y0, k, stage, h, out)
    else:
        rk4_stage(y0, k, stage, h, out)


@inline_kernel
def rk_combine(rk: int, y0: np.ndarray, k: np.ndarray, h: float, out: np.ndarray) -> None:
    """The step of the method ``rk`` (CLASSIC, GILL or BS3) from the stage rates k (4, n)."""
    if rk == GILL:
        gill_combine(y0, k, h, out)
    elif rk == BS3:
        tableau_stage(BS3_A, y0, k, 3, h, out)   # the fourth stage's state: a_4j = b_j
    else:
        rk4_combine(y0, k, h, out)


@inline_kernel
def stage_state(st: int, h: float, x0: np.ndarray, v0: np.ndarray, c0: np.ndarray,
                rk: int, s: "Scratch") -> None:
    """The state of stage ``st`` (0..3) of the method ``rk`` of positions, velocities
    and controller state into s.x, s.v, s.c, from the start of the step and the rates
    in s.kx, s.kv, s.kc."""
    if st == 0:
        copy_into(x0, s.x)
        copy_into(v0, s.v)
        copy_into(c0, s.c)
    else:
        rk_stage(rk, x0, s.kx, st, h, s.x)
        rk_stage(rk, v0, s.kv, st, h, s.v)
        rk_stage(rk, c0, s.kc, st, h, s.c)


@inline_kernel
def advance_controller_state(c: np.ndarray, h: float, rk: int, m: "Model",
                             s: "Scratch") -> None:
    """c <- the combination of the method ``rk`` of the stage rates in s.kc (nothing
    for a stateless controller)."""
    if m.n_c > 0:
        rk_combine(rk, c, s.kc, h, s.c)
        copy_into(s.c, c)


# -- the three schemes -----------------------------------------------------------------

#: The stage times c_s of each method (rows CLASSIC, GILL, BS3).
STAGE_C = np.array([[0.0, 0.5, 0.5, 1.0],
                    [0.0, 0.5, 0.5, 1.0],
                    [0.0, 0.5, 0.75, 1.0]])


@inline_kernel
def step_native(t: float, h: float, state: LoopState, m: Model,
                sched: Schedule, s: Scratch, w: Work) -> None:
    """One mj_step of length h (MuJoCo's timestep set to h for a part of a step, then
    back to dt); the controller advanced by RK4 with the body held. Expects the
    stage-1 evaluation at (t, q, qd, c) in s, w and s.kc[0] (:func:`run_steps` makes
    it): the forces held over the step."""
    q, qd, c, engaged, x_rest, P = state
    if m.n_c > 0:
        for st in range(1, 4):
            rk4_stage(c, s.kc, st, h, s.c)
            state_rate_held(t + STAGE_C[CLASSIC, st] * h,
                            LoopState(q, qd, s.c, engaged, x_rest, P), m, sched, s, w, s.kc[st])
    apply_mujoco(t, m, sched, s)
    from_inertial(q, qd, m.coords, m.mj.qpos, m.mj.qvel)
    if h != m.num.dt:
        m.mj.timestep[0] = h
        mj_step(m.mj.m_ptr, m.mj.d_ptr)
        m.mj.timestep[0] = m.num.dt
    else:
        mj_step(m.mj.m_ptr, m.mj.d_ptr)
    to_inertial(m.mj.qpos, m.mj.qvel, m.coords, q, qd)
    advance_controller_state(c, h, CLASSIC, m, s)


@inline_kernel
def step_coupled(t: float, h: float, state: LoopState, m: Model,
                 sched: Schedule, s: Scratch, w: Work) -> None:
    """One step of length h of the method m.num.rk over (qpos, qvel, c), mj_forward at each
    stage. Expects the stage-1 evaluation at (t, q, qd, c) in s, w and s.kc[0]
    (:func:`run_steps` makes it).

    With MuJoCo's own contact or limits (``m.mj``), a stage's evaluation reads them from
    an ``mj_forward`` at the stage's qpos, qvel with the last torques
    (:func:`mujoco_frame`); the stage's accelerations then come from ``mj_forwardSkip``
    from the velocity stage, the positions' and velocities' computations kept, with the
    controller's new torques (MuJoCo's constraint solver at every stage, as MuJoCo's own
    RK4 integrates its contact, and every force re-evaluated there)."""
    q, qd, c, engaged, x_rest, P = state
    p0 = s.x0
    v0 = s.v0
    from_inertial(q, qd, m.coords, p0, v0)
    for st in range(4):
        if st == 0 and s.k0_ok[0]:
            continue                    # stage 1's rates known (the adaptive step)
        ts = t + STAGE_C[m.num.rk, st] * h
        stage_state(st, h, p0, v0, c, m.num.rk, s)
        own = st > 0 and (m.mj.contact or m.mj.joints)
        if st > 0:                      # stage 1 is the evaluation at (t, q, qd, c)
            to_inertial(s.x, s.v, m.coords, s.q, s.qd)
            if own:
                copy_into(s.x, m.mj.qpos)
                copy_into(s.v, m.mj.qvel)
                s.mj_at[0] = True
            evaluate(ts, LoopState(s.q, s.qd, s.c, engaged, x_rest, P), m, sched, s, w,
                     s.kc[st])
        apply_mujoco(ts, m, sched, s)
        if own:
            mj_forward_skip(m.mj.m_ptr, m.mj.d_ptr, MJ_STAGE_VEL, 0)
        else:
            copy_into(s.x, m.mj.qpos)
            copy_into(s.v, m.mj.qvel)
            mj_forward(m.mj.m_ptr, m.mj.d_ptr)
        copy_into(s.v, s.kx[st])
        copy_into(m.mj.qacc, s.kv[st])
    rk_combine(m.num.rk, p0, s.kx, h, m.mj.qpos)
    rk_combine(m.num.rk, v0, s.kv, h, m.mj.qvel)
    advance_controller_state(c, h, m.num.rk, m, s)
    to_inertial(m.mj.qpos, m.mj.qvel, m.coords, q, qd)


@inline_kernel
def step_reference(t: float, h: float, state: LoopState, m: Model,
                   sched: Schedule, s: Scratch, w: Work) -> None:
    """One step of length h of the method m.num.rk of eq. 16-18 over (q, qd, c), then the
    projection of eq. 19. Expects the stage-1 evaluation at (t, q, qd, c) in s, w and
    s.kc[0] (:func:`run_steps`)."""
    q, qd, c, engaged, x_rest, P = state
    for st in range(4):
        if st == 0 and s.k0_ok[0]:
            continue                    # stage 1's rates known (the adaptive step)
        ts = t + STAGE_C[m.num.rk, st] * h
        stage_state(st, h, q, qd, c, m.num.rk, s)
        if st > 0:                      # stage 1 is the evaluation at (t, q, qd, c)
            evaluate(ts, LoopState(s.x, s.v, s.c, engaged, x_rest, P), m, sched, s, w,
                     s.kc[st])
        s.Q_ext[:] = 0.0
        pulse_forces(ts, sched, s.Q_ext)
        accelerations(s.x, s.v, s.r, s.F_g, s.T_p, s.T_a, s.Q_ext, m.body, m.use_gravity,
                      s.ref, s.kv[st])
        copy_into(s.v, s.kx[st])
    rk_combine(m.num.rk, q, s.kx, h, s.q)
    rk_combine(m.num.rk, qd, s.kv, h, s.qd)
    advance_controller_state(c, h, m.num.rk, m, s)
    copy_into(s.q, q)
    if m.num.project:
        project_velocities(q, s.qd, m.body, s.ref, qd)
    else:
        copy_into(s.qd, qd)


def scheme_step(t, h, state, m, sched, s, w):
    """One step of length h of the model's scheme (stage-1 evaluation in s, w, s.kc[0]).
    Compiled, the scheme is chosen when the loop is compiled (by the type of
    ``m.scheme_tag``), so a loop holds one scheme's code."""
    if m.num.scheme == NATIVE:
        step_native(t, h, state, m, sched, s, w)
    elif m.num.scheme == COUPLED:
        step_coupled(t, h, state, m, sched, s, w)
    else:
        step_reference(t, h, state, m, sched, s, w)


@overload(scheme_step, jit_options=_TAGGED)
def _scheme_step_typed(t, h, state, m, sched, s, w):
    scheme = _tag(m, "scheme_tag")
    if scheme is NativeScheme:
        return lambda t, h, state, m, sched, s, w: step_native(t, h, state, m, sched, s, w)
    if scheme is CoupledScheme:
        return lambda t, h, state, m, sched, s, w: step_coupled(t, h, state, m, sched, s, w)
    return lambda t, h, state, m, sched, s, w: step_reference(t, h, state, m, sched, s, w)


# -- located switching (taga_mj.sim.switching) ---------------------------------------------

@inline_kernel
def located_values(state: LoopState, m: Model, s: Scratch, w: Work, out: np.ndarray) -> None:
    """The switching functions at the state just evaluated (s, w hold its evaluation)."""
    q, qd, c, engaged, x_rest, P = state
    switch_values(q, qd, c, (engaged, x_rest), (s.pos, s.vel, s.F_g), w.angle[A_PHI],
                  (m.use_ground, m.ctrl_kind == NEURAL, m.use_passive), P, out)


@kernel
def advance_and_check(t: float, h: float, state: LoopState, m: Model,
                      sched: Schedule, s: Scratch, w: Work, out: np.ndarray) -> None:
    """A step of length h from (t, q, qd, c) (stage-1 evaluation in s, w, s.kc[0]), the
    evaluation at its end and the switching functions there into ``out``."""
    scheme_step(t, h, state, m, sched, s, w)
    evaluate(t + h, state, m, sched, s, w, s.kc[0])
    located_values(state, m, s, w, out)
    s.stats[1] += 1


@inline_kernel
def from_start(t: float, h: float, state: LoopState, m: Model,
               sched: Schedule, s: Scratch, w: Work, out: np.ndarray) -> None:
    """:func:`advance_and_check` of length h from the sub-step's start (s.q_s, s.qd_s,
    s.c_s), evaluated there again."""
    q, qd, c, engaged, x_rest, P = state
    copy_into(s.q_s, q)
    copy_into(s.qd_s, qd)
    copy_into(s.c_s, c)
    evaluate_once(t, state, m, sched, s, w, s.kc[0])
    advance_and_check(t, h, state, m, sched, s, w, out)


@inline_kernel
def keep_far_end(q: np.ndarray, qd: np.ndarray, c: np.ndarray, s: Scratch) -> None:
    """The state just stepped to, kept as the bracket's far end (s.q_h, s.qd_h, s.c_h)."""
    copy_into(q, s.q_h)
    copy_into(qd, s.qd_h)
    copy_into(c, s.c_h)


@inline_kernel
def write_event(events: np.ndarray, count: np.ndarray, t: float, k: int,
                state: LoopState) -> None:
    """One latch change of point k at t into row count[C_EVENTS] of ``events`` (the EV_*
    columns), if there is room."""
    q, qd, c, engaged, x_rest, P = state
    e = count[C_EVENTS]
    if e >= events.shape[0]:
        return
    events[e, EV_T] = t
    events[e, EV_POINT] = k
    events[e, EV_ON] = 1.0 if engaged[k] else 0.0
    if events.shape[1] > EV_C:
        for i in range(4):
            events[e, EV_ENGAGED + i] = 1.0 if engaged[i] else 0.0
            events[e, EV_REST + i] = x_rest[i]
        for i in range(q.shape[0]):
            events[e, EV_Q + i] = q[i]
            events[e, EV_QD + i] = qd[i]
        for i in range(c.shape[0]):
            events[e, EV_C + i] = c[i]
    count[C_EVENTS] = e + 1


@inline_kernel
def latch_events(t: float, state: LoopState, m: Model,
                 s: Scratch, events: np.ndarray, count: np.ndarray) -> bool:
    """update_latches at the state whose heel/toe kinematics s.pos holds (eq. 11), each
    change written as an event at t with that state; True when a latch changed."""
    q, qd, c, engaged, x_rest, P = state
    for k in range(4):
        s.prev[k] = engaged[k]
    update_latches(s.pos, engaged, x_rest, P[GROUND0:GROUND1])
    changed = False
    for k in range(4):
        if engaged[k] != s.prev[k]:
            changed = True
            write_event(events, count, t, k, state)
    return changed


@inline_kernel
def located_start(t: float, state: LoopState, m: Model, sched: Schedule, s: Scratch,
                  w: Work, io: LoopIO, known: bool) -> bool:
    """The start of a located step at (t, state), evaluated in s, w: the latches there
    (eq. 11) and the switching functions there into s.sw[0] (``known``: s.sw[0] holds
    them already, from the end of the step before, unless a latch changes here). True
    when a latch changed here (and the state was evaluated again)."""
    latched = False
    if m.use_ground and latch_events(t, state, m, s, io.events, io.count):
        # a state set from outside (a restart, a section of taga_mj.analysis.floquet) may hold a
        # free point below the ground: latched here, as held switching does after a step
        evaluate_once(t, state, m, sched, s, w, s.kc[0])
        known = False
        latched = True
    if not known:
        located_values(state, m, s, w, s.sw[0])
    return latched


@kernel
def step_located(t: float, t_end: float, state: LoopState, m: Model, sched: Schedule,
                 s: Scratch, w: Work, io: LoopIO, tried: bool) -> float:
    """From t to t_end with every crossing of a switching function (and every scheduled
    time) inside located and the step split there (:mod:`taga_mj.sim.switching`).

    Expects the stage-1 evaluation at (t, q, qd, c) in s, w and s.kc[0], and the step's
    start made (:func:`located_start`: the latches there, the functions in s.sw[0]).
    Each sub-step is tried whole; if a function's region differs at its end, the
    earliest crossing is searched (:mod:`taga_mj.sim.crossing`: a bracket narrowed by
    trials from the sub-step's start, each a step of the scheme to the time the bracket
    proposes); the state is taken at the bracket's far end, the latches are updated
    there (a touchdown latches its rest point at the crossing; the event is written with
    that time) and the rest of the step follows. Leaves the evaluation at t_end in s, w.

    ``tried``: the step's first trial, whole from t to t_end, is done already
    (:func:`run_steps` takes every step so, and calls this only when that trial
    crossed): the state and the evaluation are the trial's end, s.sw[0] and s.sw[1] the
    functions at its two ends, s.q_s, ... its start.

    On the error-controlled step (``m.num.adaptive``) it ends at the first crossing
    located, not at t_end: the step goes on from there with a length of its own choosing.
    Returns the time reached (t_end, or that crossing's)."""
    q, qd, c, engaged, x_rest, P = state
    g0, g1 = s.sw[0], s.sw[1]
    n_located = 0
    while t < t_end:
        t_stop = next_time_event(t, t_end, sched)
        h = t_stop - t
        if tried:
            tried = False
        else:
            copy_into(q, s.q_s)
            copy_into(qd, s.qd_s)
            copy_into(c, s.c_s)
            advance_and_check(t, h, state, m, sched, s, w, g1)
        j, frac = earliest_change(g0, g1)
        if j < 0 or n_located >= MAX_LOCATED:
            if j >= 0:
                s.stats[2] += 1
            t = t_stop
            copy_into(g1, g0)
            continue
        hi = locate_crossing(t, h, j, state, m, sched, s, w)
        # land just past the crossing (the state kept at hi), switch there, and go on
        copy_into(s.q_h, q)
        copy_into(s.qd_h, qd)
        copy_into(s.c_h, c)
        t = t + hi
        if t > t_end:
            t = t_end
        n_located += 1
        s.stats[0] += 1
        s.stats[3 + int(s.br_j[0])] += 1
        if m.use_ground:
            contact_points(q, qd, m.body.foot, s.pos, s.vel, s.r)
            latch_events(t, state, m, s, io.events, io.count)
        evaluate_once(t, state, m, sched, s, w, s.kc[0])
        located_values(state, m, s, w, g0)
        if m.num.adaptive:
            break
    return t


@inline_kernel
def locate_crossing(t: float, h: float, j: int, state: LoopState, m: Model,
                    sched: Schedule, s: Scratch, w: Work) -> float:
    """The earliest crossing inside the sub-step of length h from t (at whose end
    function j's region differs from its start's; the functions at its ends in s.sw[0],
    s.sw[1], the state at its end the current one): the bracket of
    :mod:`taga_mj.sim.crossing` on function j (its value less the breakpoint crossed)
    narrowed by trials from the sub-step's start (:func:`from_start`), on whichever
    function crosses earliest inside it. Returns the bracket's far end hi, with the state
    there in s.q_h, s.qd_h, s.c_h and the function located in s.br_j[0]."""
    q, qd, c, engaged, x_rest, P = state
    g0, g1, glo, ghi = s.sw[0], s.sw[1], s.sw[2], s.sw[3]
    br = s.br
    keep_far_end(q, qd, c, s)
    copy_into(g0, glo)
    copy_into(g1, ghi)
    bp = crossed_breakpoint(glo[j], ghi[j], KINDS[j])
    bracket_start(br, h, glo[j] - bp, ghi[j] - bp)
    for _ in range(MAX_ITER):
        tau = bracket_trial(br)
        if tau < 0.0:
            break
        from_start(t, tau, state, m, sched, s, w, g1)
        jj, _f = earliest_change(g0, g1)
        if jj >= 0:
            bracket_drop_hi(br, tau)
            copy_into(g1, ghi)
            keep_far_end(q, qd, c, s)
            jn, _f = earliest_change(glo, ghi)
            if jn != j and jn >= 0:
                j = jn
                bp = crossed_breakpoint(glo[j], ghi[j], KINDS[j])
                bracket_restart(br, glo[j] - bp, ghi[j] - bp)
            elif bracket_past(br, ghi[j] - bp):
                break
        else:
            copy_into(g1, glo)
            bracket_before(br, tau, glo[j] - bp)
    s.br_j[0] = j
    return br[BR_HI]


# -- the loop ----------------------------------------------------------------------------

@kernel
def fall_code(q: np.ndarray, qd: np.ndarray, c: np.ndarray) -> int:
    """RUNNING, or why the state counts as fallen (or diverged)."""
    for i in range(q.shape[0]):
        if not (math.isfinite(q[i]) and math.isfinite(qd[i])):
            return DIVERGED
    for i in range(c.shape[0]):
        if not math.isfinite(c[i]):
            return DIVERGED
    if q[N_SEG + B.PELVIS] < PELVIS_MIN_HEIGHT:
        return FELL_PELVIS
    if abs(q[2 * N_SEG + B.HAT] - _HALF_PI) > TRUNK_TILT_MAX:
        return FELL_TRUNK
    return RUNNING


@kernel
def write_record(row: np.ndarray, t: float, q: np.ndarray, qd: np.ndarray, s: Scratch,
                 w: Work, neural: bool) -> None:
    """One record row (:data:`RECORD`, by its R_* columns) from the stage-1 evaluation in
    s and w."""
    row[R_T] = t
    copy_into(q, row[R_Q:R_Q + N_Q])
    copy_into(qd, row[R_QD:R_QD + N_Q])
    for k in range(4):
        row[R_FG + 2 * k] = s.F_g[k, 0]
        row[R_FG + 2 * k + 1] = s.F_g[k, 1]
    copy_into(s.T_p, row[R_TP:R_TP + N_JOINT])
    copy_into(s.T_a, row[R_TA:R_TA + N_JOINT])
    if neural:
        copy_into(w.Q, row[R_Q27:R_Q27 + 14])
        copy_into(w.S, row[R_S:R_S + 14])
        copy_into(w.angle, row[R_ANGLE:R_ANGLE + 8])
        copy_into(w.contact, row[R_CONTACT:R_CONTACT + 6])
        copy_into(w.s_g, row[R_SG:R_SG + 8])
        copy_into(w.T_mr, row[R_TMR:R_TMR + 20])
        copy_into(w.T_mi, row[R_TMI:R_TMI + 20])
        copy_into(w.T_m, row[R_TM:R_TM + 20])


@inline_kernel
def append_record(io: LoopIO, t: float, state: LoopState, dc: np.ndarray, s: Scratch, w: Work,
                  neural: bool) -> None:
    """The record of the state at t (its evaluation in s, w and dc) into row
    count[C_RECORDS] of ``io.rec``, ``io.rec_c``, ``io.rec_dc``, and count[C_RECORDS] on
    by one (the caller checks the room)."""
    k = io.count[C_RECORDS]
    write_record(io.rec[k], t, state.q, state.qd, s, w, neural)
    copy_into(state.c, io.rec_c[k])
    copy_into(dc, io.rec_dc[k])
    io.count[C_RECORDS] = k + 1


@kernel
def run_steps(n_end: int, state: LoopState, m: Model, sched: Schedule, s: Scratch, w: Work,
              io: LoopIO) -> int:
    """Advance the run to step ``n_end`` (or a fall), in place.

    io.clock: [t, t_origin, offset]: the time now, and t = t_origin + (step + offset) dt
    after each step, with step + offset the state's absolute step count (so that a
    resumed run keeps the same clock to the bit); io.count: [steps done, records
    written, events written, next parameter change]. Records are written at the start of
    every ``io.every``-th step (counted from the run's start), each from the stage-1
    evaluation at that state; the record of a run's final state is the caller's
    (:meth:`taga_mj.sim.simulate.Runner.record`), since n_end may end a chunk only. Returns
    RUNNING when n_end is reached, a FELL_* or DIVERGED code after the step that fell
    (the state after a fall is recorded when ``io.record_fall``: the run ends there),
    EVENTS_FULL after a step when the event buffer has no room left for the
    next step's events (the caller empties it and calls again).
    """
    clock, count, rec, events, every = io.clock, io.count, io.rec, io.events, io.every
    q, qd, c, engaged, x_rest, P = state
    neural = m.ctrl_kind == NEURAL
    dc = s.kc[0]
    s.kin_ok[0] = False              # the state may have been changed since the last call
    s.eval_ok[0] = False
    # located: a step with no scheduled time inside is first tried whole, out of line as
    # held takes it ("pending"); the evaluation at the top of the loop is then the one
    # at the trial's end, and the switching functions there tell whether step_located
    # must split the step
    pending = False
    known = False                    # located: s.sw[0] holds the functions at this state
    t_trial = 0.0                    # a pending trial's start time
    t_ev = 0.0                       # the time of the evaluation at the top of the loop
    while True:
        i = count[C_STEPS]
        t = clock[K_T]
        changed = False
        if not pending:
            changed = apply_changes(t, count, sched, P, w)
            if i >= n_end:
                return RUNNING
            t_ev = t
        # the loop's one evaluation: a pending trial's end, or stage 1 of every scheme at
        # the start of the step, which is also what a record at this instant holds
        # (located: the last step's evaluation at its end is it, unless a parameter changed)
        if s.eval_ok[0] and not changed and not pending:
            s.kin_ok[0] = False
        else:
            evaluate(t_ev, state, m, sched, s, w, dc)
            known = False
        stepped = False
        if pending:
            pending = False
            located_values(state, m, s, w, s.sw[1])
            s.stats[1] += 1
            j, _f = earliest_change(s.sw[0], s.sw[1])
            if j >= 0:
                # ``tried`` is passed as a variable, never as a literal True or False:
                # numba compiles a separate step_located for each literal it is given
                step_located(t_trial, t, state, m, sched, s, w, io, j >= 0)
            else:
                copy_into(s.sw[1], s.sw[0])
            known = True                 # s.sw[0]: the functions at t (step_located's too)
            s.kin_ok[0] = False
            s.eval_ok[0] = True          # the evaluation at t (or step_located's last)
            stepped = True
        else:
            s.eval_ok[0] = False
            want_record = i % every == 0 and count[C_RECORDS] < rec.shape[0]
            for k in range(4):
                s.prev[k] = engaged[k]
            if want_record:
                append_record(io, t, state, dc, s, w, neural)
            t_next = clock[K_ORIGIN] + (i + 1 + clock[K_OFFSET]) * m.num.dt
            count[C_STEPS] = i + 1
            clock[K_T] = t_next
            if m.num.located:
                # latches and events inside the step
                located_start(t, state, m, sched, s, w, io, known)
                split = next_time_event(t, t_next, sched) < t_next
                if split:
                    # a scheduled time inside the step: split there from the start, not
                    # tried whole (tried is False, passed as a variable: see above)
                    tried = not split
                    step_located(t, t_next, state, m, sched, s, w, io, tried)
                    t = t_next
                    known = True
                    s.kin_ok[0] = False
                    s.eval_ok[0] = True  # step_located ends with the evaluation at t_next
                    stepped = True
                else:
                    copy_into(q, s.q_s)
                    copy_into(qd, s.qd_s)
                    copy_into(c, s.c_s)
                    h = t_next - t
                    scheme_step(t, h, state, m, sched, s, w)
                    pending = True
                    t_trial = t
                    t_ev = t + h
            else:
                scheme_step(t, m.num.dt, state, m, sched, s, w)
                t = t_next
                # ground latches (eq. 11) and contact events at the step's resolution
                contact_points(q, qd, m.body.foot, s.pos, s.vel, s.r)
                s.kin_ok[0] = True       # the next evaluation is at this state
                if m.use_ground:
                    # with MuJoCo's contact the latches carry no force; they still mark
                    # each heel's and toe's touchdown and lift-off (the gait events)
                    update_latches(s.pos, engaged, x_rest, P[GROUND0:GROUND1])
                    for k in range(4):
                        if engaged[k] != s.prev[k]:
                            write_event(events, count, t, k, state)
                    if count[C_EVENTS] + 4 > events.shape[0]:
                        return EVENTS_FULL   # no room left for a step's events (four at most)
                stepped = True
        if not stepped:
            continue
        if m.num.located and count[C_EVENTS] + 4 + MAX_LOCATED > events.shape[0]:
            return EVENTS_FULL
        if io.check_fall:
            code = fall_code(q, qd, c)
            if code != RUNNING:
                if io.record_fall and code != DIVERGED and count[C_RECORDS] < rec.shape[0]:
                    evaluate_once(t, state, m, sched, s, w, dc)
                    append_record(io, t, state, dc, s, w, neural)
                return code
