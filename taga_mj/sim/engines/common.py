"""What the two engines share around the one loop: the kernel model of an engine, the
start state, one instant evaluated for analysis, single steps, and the check of the
numerical settings against the scheme. The engines are
:mod:`taga_mj.sim.engines.reference` and :mod:`taga_mj.sim.engines.mujoco`;
:mod:`taga_mj.sim.engines.factory` builds them by name."""

from __future__ import annotations

import numpy as np

from ...errors import ConfigError
from ...model.body import segments as B
from ...model.body.dynamics import accelerations
from ...model.body.ground import ContactLatch, update_latches
from ...model.frame import BodyFrame
from ...model.torques import HoldSpec, ZeroTorques, torque_spec
from .. import loop
from ..simulate import Runner
from ..state import Controller, SimState

def check_numerics(sim, scheme: str, contact: str) -> None:
    """Refuse numerical settings (``cfg.sim``) that mean nothing for the scheme: Gill's
    method is the paper's schemes' (coupled, reference), and located switching needs
    the paper's contact or the coupled scheme (MuJoCo's own contact switches inside
    mj_step; the coupled scheme evaluates it at every stage through mj_forward, so its
    touchdowns, which are the heel and toe points' crossings of y_g, can be located)."""
    if sim.rk != "classic" and scheme == "native":
        raise ConfigError(f"sim.rk = {sim.rk!r}: the native scheme steps with MuJoCo's own "
                          "integrator (--integrator); choose 'classic', or --mode coupled or "
                          "--engine reference")
    if sim.step == "adaptive":
        if scheme == "native":
            raise ConfigError("sim.step = 'adaptive': the native scheme steps with MuJoCo's own "
                              "fixed-step integrator; use --mode coupled or --engine reference, "
                              "or sim.step = 'fixed'")
        if sim.switching != "located":
            raise ConfigError("sim.step = 'adaptive' locates every switch inside its step: it "
                              "needs sim.switching = 'located' (a switch held to a step of "
                              "varying length is an error of that length)")
        if sim.rk != "classic":
            raise ConfigError(f"sim.rk = {sim.rk!r}: the adaptive step has its own method "
                              "(Bogacki-Shampine 3(2)); sim.rk is the fixed step's, leave it "
                              "'classic'")
    if sim.switching == "located" and contact != "paper" and scheme != "coupled":
        raise ConfigError("sim.switching = 'located' (the default): MuJoCo's own contact "
                          "(--contact mujoco) switches inside mj_step, where it cannot be "
                          "located; use --mode coupled (the default, whose stages can be "
                          "split at a crossing), or add --switching held (--set "
                          "sim.switching=held)")


def build(engine, ctrl_kind: int, n_c: int, torque: HoldSpec | dict | None, *,
          scheme: str) -> loop.Model:
    """The :class:`taga_mj.sim.loop.Model` of ``engine`` for a controller of kind
    ``ctrl_kind`` with ``n_c`` states (``torque``: its joint torques for the TORQUE kind,
    a :class:`~taga_mj.model.torques.HoldSpec` or a dict of its fields)."""
    hold = (torque_spec() if torque is None else
            torque if isinstance(torque, HoldSpec) else torque_spec(**torque))
    sim = engine.cfg.sim
    check_numerics(sim, scheme, getattr(engine, "contact", "paper"))
    adaptive = sim.step == "adaptive"
    code = loop.SCHEMES[scheme]                   # the scheme as an int and as a type
    num = loop.Numerics(scheme=code, dt=engine.dt, located=sim.switching == "located",
                        rk=loop.BS3 if adaptive else loop.RK[sim.rk], adaptive=adaptive,
                        rtol=sim.rtol, atol=sim.atol, h_max=sim.h_max,
                        project=scheme == "reference" and engine.project_velocities)
    mj = loop.NO_MUJOCO if scheme == "reference" else _mj_views(engine)
    return loop.Model(scheme_tag=loop.SCHEME_TAGS[code], num=num, body=engine.body_arrays,
                      coords=engine.coords.arrays, use_ground=engine.use_ground,
                      use_passive=engine.use_passive, use_gravity=engine.use_gravity,
                      ctrl_kind=ctrl_kind, n_c=n_c, mj=mj, hold=hold)


def _mj_views(engine) -> loop.MjViews:
    """The views of a MuJoCo engine's model and data the loop uses."""
    m, d = engine.model, engine.data
    adr = lambda names: np.array([m.sensor_adr[m.sensor(n).id] for n in names],  # noqa: E731
                                 dtype=np.int64)
    dof = engine.hinge_dof
    return loop.MjViews(
        contact=engine.contact == "mujoco", joints=engine.joints == "mujoco",
        m_ptr=m._address, d_ptr=d._address, qpos=d.qpos, qvel=d.qvel, qacc=d.qacc,
        ctrl=d.ctrl, xfrc=d.xfrc_applied, sensordata=d.sensordata,
        timestep=engine.timestep_view, seg_body=engine.seg_body,
        grf_adr=adr([f"grf_{s}" for s in B.CONTACTS]),
        limit_adr=adr([f"limit_{j}" for j in B.JOINTS]), hinge_dof=dof, gear=engine.gear,
        hinge_damping=m.dof_damping[dof].copy(),
        hinge_mid=np.array([m.joint(j).range.mean() for j in B.JOINTS]))


def initial_state(engine, controller: Controller, q=None, qd=None, t: float = 0.0) -> SimState:
    """The start state: list K's body unless given (for MuJoCo, projected onto the
    constraints by the coordinate map), the controller's initial state, and latches
    for every point already below the ground."""
    if q is None or qd is None:
        q0, qd0 = B.initial_state(engine.cfg, engine.geom)
        q = q0 if q is None else q
        qd = qd0 if qd is None else qd
    q, qd = np.array(q, dtype=float), np.array(qd, dtype=float)
    coords = getattr(engine, "coords", None)
    if coords is not None:
        q, qd = coords.to_inertial(*coords.from_inertial(q, qd))
    st = SimState(t, q, qd, np.array(controller.initial_state(), dtype=float))
    if engine.use_ground:
        pos, _, _ = B.contact_kinematics(st.q, st.qd, engine.cfg.body)
        update_latches(pos, st.latch.engaged, st.latch.x_rest, engine.terrain.packed)
    engine.after_run(st)
    return st


def frame(engine, q: np.ndarray, qd: np.ndarray, latch: ContactLatch) -> BodyFrame:
    """The body at one instant as a controller sees it (:func:`taga_mj.sim.loop.body_forces`;
    for MuJoCo's contact, MuJoCo's own contact forces and limit torques)."""
    runner = _runner(engine, None)
    s = runner.scratch
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    s.kin_ok[0] = False
    loop.body_forces(q, qd, latch.engaged, latch.x_rest, runner.model, runner.params(), s)
    if runner.model.mj.contact or runner.model.mj.joints:
        s.mj_at[0] = False
        loop.mujoco_frame(q, qd, runner.model, s)
    F_g, T_p = s.F_g.copy(), s.T_p.copy()
    return BodyFrame(q, qd, s.pos.copy(), s.vel.copy(), F_g, latch, T_p)


def evaluate(engine, t, q, qd, c, latch: ContactLatch, controller: Controller) -> dict:
    """Everything at one instant, for analysis: ``qdd`` (24,), ``F`` (14 joint forces of
    eq. 10), ``F_g``, ``T_p``, ``T_a``, ``dc``, ``pos``, ``vel`` (and ``qacc`` for MuJoCo)."""
    runner = _runner(engine, controller)
    s, m = runner.scratch, runner.model
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    dc = runner.evaluate(t, q, qd, np.asarray(c, float), latch)
    out = {"F_g": s.F_g.copy(), "T_p": s.T_p.copy(), "T_a": s.T_a.copy(), "dc": dc,
           "pos": s.pos.copy(), "vel": s.vel.copy()}
    if m.num.scheme == loop.REFERENCE:
        qdd = np.empty(B.N_Q)
        accelerations(q, qd, s.r, s.F_g, s.T_p, s.T_a, np.zeros(B.N_Q), m.body, m.use_gravity,
                      s.ref, qdd)
        out.update(qdd=qdd, F=s.ref.F.copy())
    else:
        out.update(engine._accelerations(t, q, qd, m, runner.sched, s))
    return out


def _runner(engine, controller):
    """A :class:`taga_mj.sim.simulate.Runner` of ``engine`` for ``controller`` (cached by
    the controller's identity; None: no torques)."""
    key = id(controller)
    r = engine._runners.get(key)
    if r is None or r.controller is not controller and controller is not None:
        r = Runner(engine, controller if controller is not None else ZeroTorques())
        if len(engine._runners) > 8:
            engine._runners.clear()
        engine._runners[key] = r
    return r


def step(engine, st: SimState, controller: Controller) -> SimState:
    """One step of ``st`` (in place) through the one loop (no records, no fall check)."""
    _runner(engine, controller).advance(st, 1, check_fall=False)
    return st
