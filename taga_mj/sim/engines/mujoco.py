"""The MuJoCo engine: the body of models/taga8.xml driven by the paper's forces.

Same interface as :class:`taga_mj.sim.engines.reference.ReferenceEngine` (``name``, ``cfg``,
``geom``, ``dt``, :meth:`~MujocoEngine.initial`, :meth:`~MujocoEngine.step`,
:meth:`~MujocoEngine.frame`, :meth:`~MujocoEngine.evaluate`); the run state
:class:`~taga_mj.sim.state.SimState` keeps the engine-neutral 24 inertial
coordinates, and MuJoCo's qpos/qvel are derived from them at every step through
:class:`taga_mj.model.body.coords.Coordinates` (so a step is a pure function of the state:
restoring a snapshot and stepping on reproduces a run bit for bit).

Forces (``contact="paper"``, the default, paper-exact):

* ground, eq. 11: heel and toe positions and velocities from
  :func:`taga_mj.model.body.segments.contact_kinematics`, forces from
  :func:`taga_mj.model.body.ground.ground_forces` (the reference engine's code), applied
  to each foot body as ``xfrc_applied`` (the sum of its heel and toe forces at the
  foot's centre of mass and their clockwise moment about it, which is MuJoCo's
  torque about +y); latches updated after each step with
  :func:`taga_mj.model.body.ground.update_latches`, as the reference engine does.
* joints, eq. 12 plus the controller: ``ctrl = T_p + T_a`` on the motors of
  taga8.xml, whose gears are the signs of ``A^T C`` (:func:`taga_mj.model.body.coords.joint_gears`).
* MuJoCo's own contact, joint limits, joint damping and springs are disabled
  (``mjDSBL_CONTACT | mjDSBL_LIMIT | mjDSBL_DAMPER | mjDSBL_SPRING``); armature is
  0, gravity is ``cfg.body.g`` along -z, the time step ``cfg.sim.dt``.

``contact="mujoco"`` (either mode; the coupled one integrates MuJoCo's constraint forces
by RK4 over ``mj_forward`` with every force re-evaluated at each stage, with located or
held switching) instead keeps MuJoCo's soft contact
(scene.xml's heel/toe-ground pairs), its joint limits (the ranges of eq. 12) and
joint damping (eq. 12's linear b1, b2); eq. 11 and eq. 12 are then not applied
and the controller gets MuJoCo's contact forces as ``F_g``. See models/README.md
for how solref/solimp are chosen and how far this mode is from the paper.

Every step runs in the one compiled loop (:mod:`taga_mj.sim.loop`), which calls
``mj_step`` / ``mj_forward`` from compiled code on this engine's ``MjModel`` and
``MjData``; this class builds the model and reads MuJoCo's results for analysis.

Integration (``mode``):

* ``native``: ``mj_step`` at ``dt`` with MuJoCo's ``RK4`` or ``implicitfast``
  integrator (``integrator``). Ground and joint torques are computed once at the
  start of the step and held over it (MuJoCo's RK4 re-evaluates only its own
  forces at the inner stages), and the controller state is advanced by RK4 with
  the body held (:func:`taga_mj.sim.loop.step_native`).
* ``coupled``: the paper's scheme, one classical RK4 over body (qpos, qvel) and
  controller state together, every stage evaluating eq. 11, eq. 12 and the
  controller and calling ``mj_forward`` for the accelerations. On hinge and slide
  joints qpos integrates linearly, so this is RK4 on the same ODE as the
  reference engine, in minimal coordinates.
"""

from __future__ import annotations

import ctypes

import mujoco
import numpy as np

from ...config.params import Config
from ...mjlib import mujoco_timers
from ...model.body import coords as C
from ...model.body import mjcf
from ...model.body import segments as B
from ...model.body.ground import ContactLatch, Terrain
from ...model.frame import BodyFrame
from .. import loop
from ..state import Controller, SimState
from . import common

MODES = ("native", "coupled")
INTEGRATORS = {"rk4": mujoco.mjtIntegrator.mjINT_RK4,
               "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
CONTACT_MODELS = ("paper", "mujoco")

_DS = mujoco.mjtDisableBit
#: MuJoCo's mechanisms that eq. 11 (the ground) and eq. 12 (the joints) replace; the
#: paper-exact mode disables both.
_MJ_GROUND = _DS.mjDSBL_CONTACT
_MJ_JOINTS = _DS.mjDSBL_LIMIT | _DS.mjDSBL_DAMPER | _DS.mjDSBL_SPRING
PAPER_DISABLED = _MJ_GROUND | _MJ_JOINTS

# Spatial-force layout of MuJoCo (xfrc_applied, cfrc_int): torque (0:3), force (3:6);
# xfrc_applied is force (0:3), torque (3:6). Axis indices in the world frame:
_AX_X, _AX_Z = 0, 2
_CFRC_FORCE = 3


def timestep_view(m: mujoco.MjModel) -> np.ndarray:
    """A (1,) float64 array over ``m.opt.timestep`` in the C struct, so that compiled code
    can step part of a step (located switching, :func:`taga_mj.sim.loop.step_native`). The
    field's place is found by writing a probe value through the bindings and searching
    the struct for it, then checked both ways."""
    old = m.opt.timestep
    probe = 0.000123456789012345
    m.opt.timestep = probe
    try:
        raw = ctypes.string_at(m._address, 4096)
        off = raw.find(np.float64(probe).tobytes())
        if off < 0 or off % 8:
            raise RuntimeError("MjModel.opt.timestep not found in the model struct")
        view = np.ctypeslib.as_array((ctypes.c_double * 1).from_address(m._address + off))
        view[0] = 2 * probe
        if m.opt.timestep != 2 * probe:
            raise RuntimeError("MjModel.opt.timestep view does not write the model")
    finally:
        m.opt.timestep = old
    return view


class MujocoEngine:
    """Eq. 10-19's body in MuJoCo (models/taga8.xml built from ``cfg``).

    Args:
      cfg: the configuration; the MJCF is generated from it, so body overrides apply.
      mode: ``"native"`` (mj_step) or ``"coupled"`` (RK4 over mj_forward).
      integrator: MuJoCo integrator of the native mode, ``"rk4"`` or ``"implicitfast"``.
      contact: ``"paper"`` (eq. 11 and eq. 12, exact) or ``"mujoco"`` (MuJoCo's soft
        contact, joint limits and damping).
      joints: the joints' model when it differs from ``contact`` (the contact
        diagnosis): ``"paper"`` (eq. 12 as torques) or ``"mujoco"`` (MuJoCo's limits and
        damping); default: the same as ``contact``.
      gravity, ground, passive: switch gravity, the ground and the passive joint
        torques, as for the reference engine.
    """

    def __init__(self, cfg: Config, *, mode: str = "native", integrator: str = "rk4",
                 contact: str = "paper", joints: str | None = None, gravity: bool = True,
                 ground: bool = True, passive: bool = True):
        if mode not in MODES:
            raise ValueError(f"mode {mode!r}: choose one of {', '.join(MODES)}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator {integrator!r}: choose one of {', '.join(INTEGRATORS)}")
        joints = contact if joints is None else joints
        for what, v in (("contact", contact), ("joints", joints)):
            if v not in CONTACT_MODELS:
                raise ValueError(f"{what} {v!r}: choose one of {', '.join(CONTACT_MODELS)}")
        self.terrain = Terrain(cfg.ground)
        if contact == "mujoco" and ground and not self.terrain.is_flat:
            raise ValueError(f"contact='mujoco' has a flat floor only; terrain "
                             f"'{cfg.ground.terrain}' needs contact='paper'")
        if contact == "mujoco" and ground and cfg.extensions.heel_pad_depth > 0.0:
            raise ValueError("contact='mujoco' is MuJoCo's own contact, without the heel pad "
                             "of eq. 11 (extensions.heel_pad_depth = "
                             f"{cfg.extensions.heel_pad_depth:g}); use contact='paper' or set "
                             "it to 0")
        common.check_numerics(cfg.sim, mode, contact if ground else "paper")
        mujoco_timers()          # MuJoCo's profiling timers off unless asked for (mjlib.py)
        self.cfg = cfg
        self.mode, self.integrator, self.contact, self.joints = mode, integrator, contact, joints
        mixed = {("mujoco", "mujoco"): "_mjcontact", ("mujoco", "paper"): "_mjground",
                 ("paper", "mujoco"): "_mjjoints", ("paper", "paper"): ""}
        self.name = (f"mujoco_{mode}" + (f"_{integrator}" if mode == "native" else "")
                     + mixed[(contact, joints)])
        self.geom = B.Geometry.from_params(cfg.body)
        self.coords = C.Coordinates(cfg.body)
        self.dt = cfg.sim.dt
        self.use_gravity, self.use_ground, self.use_passive = gravity, ground, passive

        m = self.model = mjcf.load_model(cfg)
        self.data = mujoco.MjData(m)
        if abs(m.opt.timestep - self.dt) > 0:
            raise RuntimeError(f"model timestep {m.opt.timestep} != sim.dt {self.dt}: the MJCF "
                               "was not built from this config")
        m.opt.integrator = INTEGRATORS[integrator]
        self.timestep_view = timestep_view(m)
        flags = _DS.mjDSBL_AUTORESET                     # never reset silently on NaN
        if contact == "paper" or not ground:
            flags |= _MJ_GROUND                          # eq. 11 instead (or no ground)
        if joints == "paper" or not passive:
            flags |= _MJ_JOINTS                          # eq. 12 instead (or none)
        if "mujoco" in (contact, joints):
            flags |= _DS.mjDSBL_WARMSTART                # a step stays a function of the state
        else:
            # the MJCF's sensors (grf_*, limit_*, the sites' positions and the COG) are
            # read only for MuJoCo's own contact or limits (loop.mujoco_frame): on the
            # paper's, mj_forward skips them (about 0.5 us of each of coupled's four)
            flags |= _DS.mjDSBL_SENSOR
        if not gravity:
            flags |= _DS.mjDSBL_GRAVITY
        m.opt.disableflags |= int(flags)

        self._act = np.array([m.actuator(j).id for j in B.JOINTS])
        if np.any(self._act != np.arange(B.N_JOINT)):
            raise RuntimeError("taga8.xml actuators are not in body.JOINTS order")
        self.gear = m.actuator_gear[self._act, 0].copy()      # sign of each joint's motor
        self.hinge_dof = np.array([m.joint(j).dofadr[0] for j in B.JOINTS], dtype=np.int64)
        self._cfrc_child = np.array([m.body(B.SEGMENTS[a] if C.SEGMENT_HINGE[B.SEGMENTS[a]] == j
                                            else B.SEGMENTS[b]).id
                                     for (a, _, b, _), j in zip(B.JOINT_SEGMENTS, B.JOINTS)])
        # force on joint j's upper segment a = +cfrc_int of the child if the child is a.
        self._cfrc_sign = np.array([1.0 if C.SEGMENT_HINGE[B.SEGMENTS[a]] == j else -1.0
                                    for (a, _, b, _), j in zip(B.JOINT_SEGMENTS, B.JOINTS)])
        self.body_arrays = self.geom.arrays()
        self.seg_body = np.array([m.body(name).id for name in B.SEGMENTS], dtype=np.int64)
        self._runners: dict = {}

    # -- the one loop's view of this engine ------------------------------------------------
    def kernel_model(self, ctrl_kind: int, n_c: int, torque):
        return common.build(self, ctrl_kind, n_c, torque, scheme=self.mode)

    def after_run(self, st: SimState) -> None:
        """Leave ``self.data`` at the state ``st`` (qpos, qvel, time)."""
        d = self.data
        d.qpos[:], d.qvel[:] = self.coords.from_inertial(st.q, st.qd)
        d.time = st.t

    def initial(self, controller: Controller, q: np.ndarray | None = None,
                qd: np.ndarray | None = None, t: float = 0.0) -> SimState:
        """The start state, as :meth:`ReferenceEngine.initial`: list K's body unless
        given (projected onto the constraints by the coordinate map), the
        controller's initial state, latches for points already below the ground."""
        st = common.initial_state(self, controller, q, qd, t)
        self.sync(st)
        return st

    def frame(self, q: np.ndarray, qd: np.ndarray, latch: ContactLatch) -> BodyFrame:
        """Contact kinematics, ground forces and passive torques at (q, qd).

        Paper contact: eq. 11 and eq. 12, exactly as the reference engine. MuJoCo
        contact: MuJoCo's contact forces on heels and toes and its joint damping and
        limit torques, from ``mj_forward`` at (q, qd) with the last joint torques.
        """
        return common.frame(self, q, qd, latch)

    def evaluate(self, t: float, q: np.ndarray, qd: np.ndarray, c: np.ndarray,
                 latch: ContactLatch, controller: Controller) -> dict[str, np.ndarray]:
        """Everything at one instant, keys as :meth:`ReferenceEngine.evaluate`:
        ``qdd`` (24 inertial accelerations, J qacc + Jdot qvel), ``F`` (14 joint
        reaction forces F_x1..7, F_y1..7 of eq. 10, from MuJoCo's ``cfrc_int``),
        ``F_g``, ``T_p``, ``T_a``, ``dc``, ``pos``, ``vel``; plus ``qacc`` (10,)."""
        return common.evaluate(self, t, q, qd, c, latch, controller)

    def _accelerations(self, t, q, qd, model, sched, s) -> dict[str, np.ndarray]:
        """qdd, F and qacc at (q, qd) under the forces of the evaluation in ``s`` (for
        :func:`taga_mj.sim.engines.common.evaluate`)."""
        m, d = self.model, self.data
        qpos, qvel = self.coords.from_inertial(q, qd)
        loop.apply_mujoco(t, model, sched, s)
        d.qpos[:], d.qvel[:], d.time = qpos, qvel, t
        mujoco.mj_forward(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        return {"qdd": self.coords.accelerations(qpos, qvel, d.qacc), "F": self.joint_forces(),
                "qacc": d.qacc.copy()}

    def step(self, st: SimState, controller: Controller) -> SimState:
        """Advance ``st`` by one step of ``dt`` (in place; returns it), in the one loop."""
        return common.step(self, st, controller)

    def joint_forces(self) -> np.ndarray:
        """(14,) F = (F_x1..7, F_y1..7): joint j's force on its upper segment (eq. 10),
        from ``cfrc_int`` (needs ``mj_rnePostConstraint`` after ``mj_forward``)."""
        f = self.data.cfrc_int[self._cfrc_child]
        s = self._cfrc_sign
        return np.concatenate([s * f[:, _CFRC_FORCE + _AX_X], s * f[:, _CFRC_FORCE + _AX_Z]])

    def sync(self, st: SimState) -> None:
        """Put ``st`` into ``self.data`` (qpos, qvel, time) and run ``mj_forward``,
        e.g. before rendering."""
        self.after_run(st)
        mujoco.mj_forward(self.model, self.data)

    # -- diagnostics ------------------------------------------------------------------------
    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far (name -> count), empty when there were none."""
        w = self.data.warning
        return {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(w.number) if n}
