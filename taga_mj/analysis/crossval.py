"""Cross-validation of the MuJoCo engine against the reference engine (eq. 10-19).

:func:`run` (the ``taga-mj compare-engines`` command) does three things and writes
``engines.json`` and ``engines.png``:

1. **One quantity at a time over random states** (:func:`compare_states`): at
   ``n_states`` seeded random states (angles in and beyond the joint ranges of
   eq. 12, heel or toe at or below the ground with latched rest points, random
   rates and joint torques) it compares, each with the relative error
   ``max |mujoco - reference| / (1 + |reference|)``:

   * ``mass_matrix``: ``mj_fullM`` vs ``J^T diag(m) J`` (J = d q_inertial / d qpos);
   * ``bias``: ``qfrc_bias`` vs ``J^T diag(m) Jdot qvel - J^T Q_gravity``;
   * ``joint_torques``: the motors' ``qfrc_actuator`` vs ``J^T`` of the reference's
     ``C (T_p + T_a)``, and vs the same torques applied to the segment bodies with
     ``mj_applyFT`` (MuJoCo's own rotational Jacobians);
   * ``ground_forces``: the generalized force MuJoCo makes of the engine's
     ``xfrc_applied`` vs ``J^T`` of the reference's ground terms of eq. 10, and vs
     eq. 11's forces applied at the MJCF heel and toe sites with ``mj_applyFT``;
   * ``contact_points``: site positions and velocities vs
     :func:`taga_mj.model.body.segments.contact_kinematics`;
   * ``joint_reactions``: the 14 constraint forces F of eq. 18 vs MuJoCo's
     ``cfrc_int``;
   * ``qacc``: MuJoCo's ``qacc`` vs the reference's accelerations (eq. 18) in qpos
     coordinates, and ``inertial_acc``: the 24 inertial accelerations
     ``J qacc + Jdot qvel`` vs eq. 18.

2. **Trajectories** (:func:`compare_trajectories`): ``duration`` seconds from list K
   under the same seeded :class:`~taga_mj.model.torques.RandomTorques`, the reference
   against MuJoCo coupled, native RK4 and native implicitfast: the largest
   difference of the 8 inertial angles, and the wall time per simulated second of
   each engine.

3. **MuJoCo's soft contact vs eq. 11** (:func:`compare_contact`): the static sag and
   the peak vertical force of a drop, for a rigid foot (the heel-toe pair of one
   foot carrying half or all of the body weight, translation only) and for the
   whole body held in its upright posture by a stiff joint PD controller.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ..config.packing import pack_group
from ..config.params import Config, apply_overrides
from ..files import atomic_write, write_text
from ..model.body import mjcf
from ..model.body import coords as C
from ..model.body import segments as B
from ..model.body.dynamics import generalized_forces
from ..model.body.ground import ContactLatch, Terrain, ground_forces, update_latches
from ..model.body.passive import joint_angles
from ..model.frame import BodyFrame
from ..model.torques import HoldSpec, PostureHold, RandomTorques, torque_spec
from ..sim.engines.factory import make_engine
from ..sim.engines.mujoco import MujocoEngine
from ..sim.loop import rk4_combine, rk4_stage
from ..sim.simulate import simulate
from ..sim.state import SimState

#: Relative tolerance of the state-by-state comparisons: |d| <= TOL (1 + |value|).
TOLERANCE = 1e-9
#: Largest inertial-angle difference allowed between coupled MuJoCo and the
#: reference over the trajectory [rad].
TRAJECTORY_TOLERANCE = 1e-6
QUANTITIES: tuple[str, ...] = ("mass_matrix", "bias", "joint_torques", "ground_forces",
                               "contact_points", "joint_reactions", "qacc", "inertial_acc")

# Random-state distribution (compare_states).
ANGLE_SPREAD = 0.5          # rad, about the reference angles (reaches beyond eq. 12's ranges)
RATE_SPREAD = 3.0           # rad/s
PELVIS_SPEED_SPREAD = 1.0   # m/s
TORQUE_SPREAD = 40.0        # N m
PENETRATION_RANGE = (-0.005, 0.02)   # m, of one randomly chosen heel or toe
REST_SPREAD = 0.003         # m, latched rest point about the current x
AIRBORNE_FRACTION = 0.1     # states with every point lifted clear of the ground
AIRBORNE_CLEARANCE = 0.05   # m


def _log(msg: str) -> None:
    print(f"[compare-engines] {msg}", file=sys.stderr, flush=True)


def rel_error(value: np.ndarray, reference: np.ndarray) -> float:
    """max |value - reference| / (1 + |reference|), the measure of every comparison."""
    value, reference = np.asarray(value, float), np.asarray(reference, float)
    return float(np.max(np.abs(value - reference) / (1.0 + np.abs(reference))))


class HeldTorques:
    """A controller with no state returning fixed joint torques T_a (7,)."""

    n_state = 0

    def __init__(self, T_a: np.ndarray):
        self.T_a = np.asarray(T_a, dtype=float)

    def initial_state(self) -> np.ndarray:
        return np.zeros(0)

    def __call__(self, t: float, frame: BodyFrame, c: np.ndarray):
        return self.T_a, np.zeros(0)

    def torque_spec(self) -> HoldSpec:
        """The same torques as data for the compiled loop: one mode per joint of zero
        frequency and phase pi/2, T_a sin(pi/2) = T_a exactly."""
        return torque_spec(A=self.T_a[:, None].copy(), w=np.zeros((B.N_JOINT, 1)),
                           phi=np.full((B.N_JOINT, 1), np.pi / 2))


@dataclass(frozen=True)
class RandomState:
    """One sample: a constraint-consistent body state, latches and joint torques."""

    q: np.ndarray
    qd: np.ndarray
    latch: ContactLatch
    T_a: np.ndarray


def random_states(cfg: Config, n: int, rng: np.random.Generator) -> list[RandomState]:
    """``n`` seeded random states (see the module docstring). In most of them one
    heel or toe is placed at a penetration in :data:`PENETRATION_RANGE` so that
    eq. 11's ramp and full-strength regimes both occur."""
    geom = B.Geometry.from_params(cfg.body)
    terrain = Terrain(cfg.ground)
    th0 = C.reference_angles(cfg.body)
    out = []
    for _ in range(n):
        theta = th0 + rng.normal(0.0, ANGLE_SPREAD, B.N_SEG)
        dtheta = rng.normal(0.0, RATE_SPREAD, B.N_SEG)
        dx2, dy2 = rng.normal(0.0, PELVIS_SPEED_SPREAD, 2)
        x2 = rng.uniform(-1.0, 1.0)
        q, qd = B.assemble(x2, 0.0, theta, dx2, dy2, dtheta, geom=geom)
        pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
        if rng.uniform() < AIRBORNE_FRACTION:
            lift = terrain(pos[:, 0]).max() - pos[:, 1].min() + AIRBORNE_CLEARANCE
        else:
            k = rng.integers(len(B.CONTACTS))
            lift = terrain(pos[k, 0]) - pos[k, 1] - rng.uniform(*PENETRATION_RANGE)
        q, qd = B.assemble(x2, float(lift), theta, dx2, dy2, dtheta, geom=geom)
        pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
        engaged = pos[:, 1] < terrain(pos[:, 0])
        latch = ContactLatch(engaged, pos[:, 0] + rng.normal(0.0, REST_SPREAD, len(B.CONTACTS)))
        out.append(RandomState(q, qd, latch, rng.normal(0.0, TORQUE_SPREAD, B.N_JOINT)))
    return out


class StateComparison:
    """Evaluates one quantity at a time in both engines at a given state."""

    def __init__(self, cfg: Config):
        self.cfg = cfg
        self.ref = make_engine(cfg, "reference")
        self.mj = make_engine(cfg, "mujoco", mode="coupled")
        self.coords = self.mj.coords
        self.geom = self.mj.geom
        m = self.mj.model
        self.M = np.zeros((m.nv, m.nv))
        self.seg_ids = np.array([m.body(s).id for s in B.SEGMENTS])
        self.site_ids = np.array([m.site(s).id for s in mjcf.CONTACT_SITES])
        self.site_body = m.site_bodyid[self.site_ids]
        self.g_force = np.zeros(B.N_Q)
        self.g_force[B.Y] = -self.geom.mass * cfg.body.g

    def _eq10(self, q, r, F_g, T_p, T_a) -> np.ndarray:
        """The reference's terms of eq. 10 without gravity and constraint forces, (24,)
        (:func:`taga_mj.model.body.dynamics.generalized_forces`)."""
        Q = np.empty(B.N_Q)
        generalized_forces(q, r, F_g, T_p, T_a, np.zeros(B.N_Q), self.ref.body_arrays, False, Q)
        return Q

    def evaluate(self, s: RandomState) -> dict[str, float]:
        """Relative error of each of :data:`QUANTITIES` at state ``s``."""
        mj, m, d, co = self.mj, self.mj.model, self.mj.data, self.coords
        ctl = HeldTorques(s.T_a)
        ref_out = self.ref.evaluate(0.0, s.q, s.qd, np.zeros(0), s.latch, ctl)
        fr = self.ref.frame(s.q, s.qd, s.latch)
        mj_out = mj.evaluate(0.0, s.q, s.qd, np.zeros(0), s.latch, ctl)   # leaves d at s
        qpos, qvel = d.qpos.copy(), d.qvel.copy()
        J = co.jacobian(qpos)
        err: dict[str, float] = {}

        mujoco.mj_fullM(m, d, self.M)
        err["mass_matrix"] = rel_error(self.M, J.T @ (self.geom.m_diag[:, None] * J))

        bias_ref = J.T @ (self.geom.m_diag * co.centripetal(qpos, qvel)) - J.T @ self.g_force
        err["bias"] = rel_error(d.qfrc_bias, bias_ref)

        zeros_F = np.zeros_like(fr.F_g)
        zeros_T = np.zeros(B.N_JOINT)
        _, _, r = B.contact_kinematics(s.q, s.qd, self.cfg.body)   # heel/toe offsets from the feet
        Q_joint = self._eq10(s.q, r, zeros_F, fr.T_p, s.T_a)
        joint_ref = J.T @ Q_joint
        via_ft = np.zeros(m.nv)
        tau = B.JOINT_TORQUE_MAP @ (fr.T_p + s.T_a)          # clockwise = about +y
        for i, b in enumerate(self.seg_ids):
            mujoco.mj_applyFT(m, d, np.zeros(3), np.array([0.0, tau[i], 0.0]), d.xipos[b], b, via_ft)
        err["joint_torques"] = max(rel_error(d.qfrc_actuator, joint_ref), rel_error(via_ft, joint_ref))

        Q_ground = self._eq10(s.q, r, fr.F_g, zeros_T, zeros_T)
        ground_ref = J.T @ Q_ground
        via_xfrc = d.qfrc_smooth - d.qfrc_actuator + d.qfrc_bias - d.qfrc_passive - d.qfrc_applied
        at_sites = np.zeros(m.nv)
        for k, sid in enumerate(self.site_ids):
            F3 = np.array([fr.F_g[k, 0], 0.0, fr.F_g[k, 1]])
            mujoco.mj_applyFT(m, d, F3, np.zeros(3), d.site_xpos[sid], self.site_body[k], at_sites)
        err["ground_forces"] = max(rel_error(via_xfrc, ground_ref), rel_error(at_sites, ground_ref))

        vel6 = np.zeros(6)
        site_vel = np.zeros((len(self.site_ids), 2))
        for k, sid in enumerate(self.site_ids):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, sid, vel6, 0)
            site_vel[k] = vel6[3], vel6[5]
        site_pos = d.site_xpos[self.site_ids][:, [0, 2]]
        err["contact_points"] = max(rel_error(site_pos, fr.pos), rel_error(site_vel, fr.vel))

        err["joint_reactions"] = rel_error(mj_out["F"], ref_out["F"])
        _, qacc_ref = co.from_inertial(s.q, ref_out["qdd"])   # the map of rates applies to qdd
        err["qacc"] = rel_error(d.qacc, qacc_ref)
        err["inertial_acc"] = rel_error(mj_out["qdd"], ref_out["qdd"])
        return err


def compare_states(cfg: Config, n_states: int = 1000, seed: int = 0) -> dict[str, np.ndarray]:
    """Per-state relative errors, ``{quantity: (n_states,)}`` for :data:`QUANTITIES`."""
    states = random_states(cfg, n_states, np.random.default_rng(seed))
    cmp = StateComparison(cfg)
    errs = {k: np.empty(n_states) for k in QUANTITIES}
    for i, s in enumerate(states):
        e = cmp.evaluate(s)
        for k in QUANTITIES:
            errs[k][i] = e[k]
    return errs


# -- trajectories --------------------------------------------------------------------

TRAJECTORY_ENGINES: dict[str, dict[str, str]] = {
    "coupled": {"mode": "coupled"},
    "native_rk4": {"mode": "native", "integrator": "rk4"},
    "native_implicitfast": {"mode": "native", "integrator": "implicitfast"},
}


def every_step(engine, controller, duration: float, st: SimState | None = None):
    """``duration`` s of ``engine`` from list K (or ``st``) in the one loop
    (:func:`taga_mj.sim.simulate.simulate`, a record at every step, a fall not stopping
    the run). Returns the result and the indices of its n+1 records at steps 0..n
    (simulate adds a record at the state after a fall, which at this record rate is
    the next step's record once more; it is left out)."""
    res = simulate(engine, controller, duration, state=st, record_dt=engine.dt,
                   stop_on_fall=False)
    n = int(round(duration / engine.dt))
    keep = np.flatnonzero(np.r_[True, np.diff(res.t) > 0])
    if res.status == "diverged" or len(keep) != n + 1:
        raise RuntimeError(f"{engine.name}: {res.message}")
    return res, keep


def run_engine(engine, controller, duration: float, st: SimState | None = None
               ) -> tuple[np.ndarray, np.ndarray, float]:
    """Run ``engine`` for ``duration`` s from list K (or ``st``) in the one loop
    (:func:`every_step`). Returns (t (n+1,), q (n+1, 24), wall seconds of the loop)."""
    res, keep = every_step(engine, controller, duration, st)
    return res.t[keep], res.q[keep], res.wall_s


def compare_trajectories(cfg: Config, duration: float = 1.0, seed: int = 0,
                         **switches: bool) -> dict[str, Any]:
    """Reference vs each of :data:`TRAJECTORY_ENGINES` under the same
    ``RandomTorques(default_rng(seed))`` from list K.

    Returns ``t``, ``angle_diff`` ({engine: (n+1,) max over the 8 angles of
    |theta - theta_ref|}), ``max_angle_diff`` ({engine: float}) and
    ``wall_per_sim_s`` ({engine or "reference": seconds per simulated second}).
    ``switches`` (gravity, ground, passive) go to every engine.
    """
    torques = lambda: RandomTorques(np.random.default_rng(seed))
    t, q_ref, wall = run_engine(make_engine(cfg, "reference", **switches), torques(), duration)
    out: dict[str, Any] = {"t": t, "angle_diff": {}, "max_angle_diff": {},
                           "wall_per_sim_s": {"reference": wall / duration}}
    for name, opts in TRAJECTORY_ENGINES.items():
        _, q, wall = run_engine(make_engine(cfg, "mujoco", **opts, **switches), torques(),
                                duration)
        diff = np.max(np.abs(q[:, B.TH] - q_ref[:, B.TH]), axis=1)
        out["angle_diff"][name] = diff
        out["max_angle_diff"][name] = float(np.max(diff))
        out["wall_per_sim_s"][name] = wall / duration
    return out


# -- MuJoCo's soft contact vs eq. 11 ---------------------------------------------------

#: Settling times for the static sag [s]; the sag is averaged over the last
#: REST_FRACTION of the run (the held whole body sways slowly). Drop heights [m]
#: and durations [s].
FOOT_SETTLE_S = 1.5
BODY_SETTLE_S = 3.0
REST_FRACTION = 1.0 / 3.0
FOOT_DROP_HEIGHT = 0.02
BODY_DROP_HEIGHT = 0.05
DROP_S = 0.5
#: Height [m] at which the two unused contact slots of eq. 11 are parked in the rigid-foot test.
_FAR_ABOVE = 1e3
#: Joint PD holding the upright posture in the whole-body test (trunk, hips, knees, ankles).
#: Stiff enough to keep the upright body (an inverted pendulum on its feet) standing,
#: soft enough for native mode, which holds the torques over each step (explicit).
HOLD_STIFFNESS = np.array([3000.0, 3000.0, 3000.0, 3000.0, 3000.0, 5000.0, 5000.0])   # N m/rad
HOLD_DAMPING = np.array([100.0, 50.0, 50.0, 50.0, 50.0, 20.0, 20.0])                   # N m s/rad



def _rigid_foot_model(cfg: Config, mass: float) -> mujoco.MjModel:
    """A rigid foot (translation only) with the heel and toe spheres and ground pairs
    of scene.xml (the same :func:`taga_mj.model.body.mjcf.add_contact_pair`), their solref
    scaled by the foot's own inverse weight: compiled once for ``body_invweight0``,
    then again with the pairs."""
    fp = C.foot_points(cfg.body)
    r = cfg.mujoco_contact.radius
    spec = mujoco.MjSpec()
    spec.modelname = "rigid_foot"
    o = spec.option
    o.timestep, o.gravity, o.impratio = cfg.sim.dt, [0.0, 0.0, -cfg.body.g], mjcf.CONTACT_IMPRATIO
    o.integrator, o.cone = mujoco.mjtIntegrator.mjINT_RK4, mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
                            pos=[0.0, 0.0, cfg.ground.height - r])
    foot = spec.worldbody.add_body(name="foot")
    for name, axis in (("x", [1.0, 0.0, 0.0]), ("z", [0.0, 0.0, 1.0])):
        foot.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    foot.explicitinertial = True
    foot.mass, foot.inertia = mass, [1.0, 1.0, 1.0]
    for name in ("heel", "toe"):
        p = fp[name] - fp["com"]
        foot.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0.0, 0.0],
                      pos=[float(p[0]), 0.0, float(p[1])], contype=0, conaffinity=0)
    m0 = spec.compile()
    invweight = float(m0.body_invweight0[m0.body("foot").id, 0])
    for name in ("heel", "toe"):
        mjcf.add_contact_pair(spec, cfg, invweight, name, "ground", name)
    return spec.compile()


def rigid_foot(cfg: Config, mass: float, height: float, duration: float
               ) -> dict[str, np.ndarray]:
    """A rigid foot of ``mass`` released with its sole ``height`` above the ground,
    on eq. 11 (classical RK4 at dt, latches updated after each step) and on MuJoCo's
    soft contact (mj_step, RK4). Returns ``t`` and, per model ("paper", "mujoco"),
    the total vertical force (n,) and mean heel/toe penetration (n,)."""
    fp = C.foot_points(cfg.body)
    offs = np.stack([fp["heel"] - fp["com"], fp["toe"] - fp["com"]])       # (2, 2)
    y0 = cfg.ground.height - offs[:, 1].min() + height
    n = int(round(duration / cfg.sim.dt))
    h, g = cfg.sim.dt, cfg.body.g
    terrain = Terrain(cfg.ground)
    gp, ep = pack_group(cfg.ground), pack_group(cfg.extensions)
    out: dict[str, np.ndarray] = {"t": h * np.arange(1, n + 1)}

    # eq. 11 (only two points; ground_forces takes the four of body.CONTACTS, so pad)
    def forces(x: np.ndarray, v: np.ndarray, latch: ContactLatch) -> np.ndarray:
        pos = np.zeros((len(B.CONTACTS), 2))
        vel = np.zeros_like(pos)
        pos[:, 1] = _FAR_ABOVE
        pos[:2] = x + offs
        vel[:2] = v
        F = np.empty((len(B.CONTACTS), 2))
        ground_forces(pos, vel, latch.engaged, latch.x_rest, gp, ep, F)
        return F[:2]

    def acc(x, v, latch):
        return forces(x, v, latch).sum(axis=0) / mass + np.array([0.0, -g])

    def rate(y: np.ndarray) -> np.ndarray:          # y = (x, z, xdot, zdot)
        return np.concatenate([y[2:], acc(y[:2], y[2:], latch)])

    latch = ContactLatch()
    y = np.array([0.0, y0, 0.0, 0.0])
    k, ys = np.empty((4, 4)), np.empty(4)
    Fy, pen = np.empty(n), np.empty(n)
    for i in range(n):          # classical RK4, the loop's own (taga_mj.sim.loop.rk4_*)
        k[0] = rate(y)
        for st in range(1, 4):
            rk4_stage(y, k, st, h, ys)
            k[st] = rate(ys)
        rk4_combine(y, k, h, ys)
        y = ys.copy()
        x, v = y[:2], y[2:]
        pts = np.full((len(B.CONTACTS), 2), _FAR_ABOVE)
        pts[:2] = x + offs
        update_latches(pts, latch.engaged, latch.x_rest, gp)
        Fy[i] = forces(x, v, latch)[:, 1].sum()
        pen[i] = float(np.mean(terrain(x[0] + offs[:, 0]) - (x[1] + offs[:, 1])))
    out["paper_force"], out["paper_penetration"] = Fy, pen

    m = _rigid_foot_model(cfg, mass)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_WARMSTART)
    d = mujoco.MjData(m)
    d.qpos[m.joint("z").qposadr[0]] = y0
    f6 = np.zeros(6)
    zadr = m.joint("z").qposadr[0]
    Fy, pen = np.empty(n), np.empty(n)
    for i in range(n):
        mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        total = 0.0
        for c in range(d.ncon):
            mujoco.mj_contactForce(m, d, c, f6)
            total += (d.contact[c].frame.reshape(3, 3).T @ f6[:3])[2]
        Fy[i] = total
        pen[i] = float(np.mean(cfg.ground.height - (d.qpos[zadr] + offs[:, 1])))
    out["mujoco_force"], out["mujoco_penetration"] = Fy, pen
    if any(d.warning.number):
        raise RuntimeError(f"MuJoCo warnings in the rigid-foot test: {d.warning.number}")
    return out


def whole_body(cfg: Config, height: float, duration: float) -> dict[str, np.ndarray]:
    """The body upright (qpos = 0: joints straight, soles flat), held by
    :class:`~taga_mj.model.torques.PostureHold`, released with its soles ``height``
    above the ground, on the reference engine (eq. 11) and on MuJoCo native RK4 with
    MuJoCo's soft contact.
    Returns ``t`` and per model the total vertical ground force and the mean
    heel/toe penetration, each (n,). Both hold their switches (``sim.switching =
    "held"``): MuJoCo's own contact cannot locate them, and the comparison is of the
    two contacts at the same step."""
    cfg = apply_overrides(cfg, {"sim.switching": "held"}, source="whole-body contact test")
    coords = C.Coordinates(cfg.body)
    q0, qd0 = coords.to_inertial(np.zeros(C.NQ), np.zeros(C.NQ))
    q0[B.Y] += cfg.ground.height + height
    terrain = Terrain(cfg.ground)
    hold = PostureHold(joint_angles(q0[B.TH]), HOLD_STIFFNESS, HOLD_DAMPING)
    out: dict[str, np.ndarray] = {}
    for name, eng in (("paper", make_engine(cfg, "reference")),
                      ("mujoco", make_engine(cfg, "mujoco", mode="native", contact="mujoco"))):
        st = eng.initial(hold, q0, qd0)
        n = int(round(duration / eng.dt))
        # the one loop, a record at every step: record k is the state after k steps with
        # its ground forces (eq. 11, or MuJoCo's contact forces), record 0 the start
        res, keep = every_step(eng, hold, duration, st)
        after = keep[1:]
        Fy = res.F_g[after, :, 1].sum(axis=1)
        pen = np.empty(n)
        for i, k in enumerate(after):
            pos, _, _ = B.contact_kinematics(res.q[k], res.qd[k], cfg.body)
            pen[i] = float(np.mean(terrain(pos[:, 0]) - pos[:, 1]))
        out[f"{name}_force"], out[f"{name}_penetration"] = Fy, pen
        out["t"] = eng.dt * np.arange(1, n + 1)
        if isinstance(eng, MujocoEngine) and eng.warnings():
            raise RuntimeError(f"MuJoCo warnings in the whole-body test: {eng.warnings()}")
    return out


def compare_contact(cfg: Config) -> dict[str, Any]:
    """Static sag and drop peak force, eq. 11 vs MuJoCo's soft contact.

    Returns a JSON-ready dict: for the rigid foot under half and all of the body
    weight and for the whole body, ``sag_mm`` (mean heel/toe penetration at rest,
    averaged over the last :data:`REST_FRACTION` of the run)
    and ``peak_force_N`` (largest total vertical force in the drop) for "paper"
    and "mujoco"; and the drop force series of the whole body under ``series``.
    """
    M = B.Geometry.from_params(cfg.body).total_mass
    res: dict[str, Any] = {}
    for label, mass in (("rigid_foot_half_weight", M / 2), ("rigid_foot_full_weight", M)):
        stand = rigid_foot(cfg, mass, 0.0, FOOT_SETTLE_S)
        drop = rigid_foot(cfg, mass, FOOT_DROP_HEIGHT, DROP_S)
        res[label] = _summary(stand, drop, mass * cfg.body.g, FOOT_DROP_HEIGHT)
    stand = whole_body(cfg, 0.0, BODY_SETTLE_S)
    drop = whole_body(cfg, BODY_DROP_HEIGHT, DROP_S)
    res["whole_body"] = _summary(stand, drop, M * cfg.body.g, BODY_DROP_HEIGHT)
    res["series"] = {"t": drop["t"], "paper_force": drop["paper_force"],
                     "mujoco_force": drop["mujoco_force"]}
    return res


def _summary(stand: dict, drop: dict, weight: float, height: float) -> dict[str, Any]:
    out: dict[str, Any] = {"weight_N": weight, "drop_height_m": height}
    rest = stand["t"] > (1.0 - REST_FRACTION) * stand["t"][-1]
    for model in ("paper", "mujoco"):
        out[model] = {
            "sag_mm": 1e3 * float(np.mean(stand[f"{model}_penetration"][rest])),
            "force_at_rest_over_weight": float(np.mean(stand[f"{model}_force"][rest]) / weight),
            "peak_force_N": float(np.max(drop[f"{model}_force"])),
            "peak_time_s": float(drop["t"][int(np.argmax(drop[f"{model}_force"]))]),
        }
    return out


# -- the command -------------------------------------------------------------------------

def _plot(path: Path, traj: dict[str, Any], contact: dict[str, Any] | None) -> None:
    import matplotlib          # deferred: loaded only to draw (Agg, no display)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_ax = 2 if contact is not None else 1
    fig, axes = plt.subplots(n_ax, 1, figsize=(8, 3.2 * n_ax), squeeze=False)
    ax = axes[0, 0]
    for name, diff in traj["angle_diff"].items():
        ax.semilogy(traj["t"], np.maximum(diff, 1e-17), label=name)
    ax.axhline(TRAJECTORY_TOLERANCE, color="k", ls=":", lw=0.8, label="1e-6 rad")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max |theta - theta_ref| [rad]")
    ax.set_title("MuJoCo vs reference engine, same random torques from list K")
    ax.legend(fontsize=8)
    if contact is not None:
        ax = axes[1, 0]
        s = contact["series"]
        ax.plot(s["t"], s["paper_force"], label="eq. 11 (reference engine)")
        ax.plot(s["t"], s["mujoco_force"], "--", label="MuJoCo soft contact (native)")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("total vertical ground force [N]")
        ax.set_title(f"whole body dropped {BODY_DROP_HEIGHT * 100:.0f} cm, posture held by a PD")
        ax.legend(fontsize=8)
    fig.tight_layout()
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"), suffix=".png")
    finally:
        plt.close(fig)


def run(cfg: Config, out_dir: str | Path, n_states: int = 1000, duration: float = 1.0,
        seed: int = 0, *, contact: bool = True) -> dict[str, Any]:
    """Run every comparison, write ``out_dir/engines.json`` and ``out_dir/engines.png``
    (atomically) and return the summary dict (the JSON's content).

    ``contact=False`` skips the soft-contact comparison (about 10 s).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    _log(f"{n_states} random states, one quantity at a time (tolerance {TOLERANCE:g}) ...")
    errs = compare_states(cfg, n_states, seed)
    per_q = {k: float(np.max(v)) if n_states else 0.0 for k, v in errs.items()}
    for k, v in per_q.items():
        _log(f"  {k:16s} max relative error {v:.2e}")
    _log(f"{duration:g} s of motion under random torques: reference, coupled, native ...")
    traj = compare_trajectories(cfg, duration, seed)
    for k, v in traj["max_angle_diff"].items():
        _log(f"  {k:20s} max angle difference {v:.2e} rad, "
             f"{traj['wall_per_sim_s'][k]:.2f} s wall per simulated s")
    _log(f"  reference            {traj['wall_per_sim_s']['reference']:.2f} s wall per simulated s")
    _log("native drift with the ground (eq. 11) switched off ...")
    traj_ng = compare_trajectories(cfg, duration, seed, ground=False)
    contact_res = None
    if contact:
        _log("MuJoCo soft contact vs eq. 11: static sag and drop ...")
        contact_res = compare_contact(cfg)
        for label in ("rigid_foot_half_weight", "rigid_foot_full_weight", "whole_body"):
            r = contact_res[label]
            _log(f"  {label:24s} sag {r['paper']['sag_mm']:.2f} / {r['mujoco']['sag_mm']:.2f} mm, "
                 f"drop peak {r['paper']['peak_force_N']:.0f} / {r['mujoco']['peak_force_N']:.0f} N "
                 "(paper / mujoco)")
    summary: dict[str, Any] = {
        "config": cfg.name,
        "mujoco_version": mujoco.__version__,
        "seed": seed,
        "n_states": n_states,
        "tolerance": TOLERANCE,
        "errors": per_q,
        "max_qacc_error": max(per_q["qacc"], per_q["inertial_acc"]),
        "states_passed": bool(all(v <= TOLERANCE for v in per_q.values())),
        "duration_s": duration,
        "dt": cfg.sim.dt,
        "max_angle_diff_coupled": traj["max_angle_diff"]["coupled"],
        "max_angle_diff_native": traj["max_angle_diff"]["native_rk4"],
        "max_angle_diff_native_implicitfast": traj["max_angle_diff"]["native_implicitfast"],
        "trajectory_tolerance": TRAJECTORY_TOLERANCE,
        "coupled_passed": bool(traj["max_angle_diff"]["coupled"] <= TRAJECTORY_TOLERANCE),
        "max_angle_diff_without_ground": traj_ng["max_angle_diff"],
        "wall_s_per_simulated_s": traj["wall_per_sim_s"],
    }
    if contact_res is not None:
        summary["soft_contact"] = {k: v for k, v in contact_res.items() if k != "series"}
    summary["wall_s"] = time.perf_counter() - t_start
    _plot(out_dir / "engines.png", traj, contact_res)
    write_text(out_dir / "engines.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
    _log(f"wrote {out_dir / 'engines.json'} and {out_dir / 'engines.png'} "
         f"({summary['wall_s']:.0f} s)")
    return summary
