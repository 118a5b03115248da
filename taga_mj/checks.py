"""Diagnostic scenarios shared by the tests and scripts: a stiff-jointed standing
body, and the flight-energy check of the reference engine.

Not part of the model: tools to check it (tests/test_reference.py,
scripts/reference_invariants.py).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import body as B
from .engine import ZeroTorques
from .params import Config


def with_dt(cfg: Config, dt: float) -> Config:
    """``cfg`` with another integration step."""
    return dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, dt=dt, record_dt=dt))


class StiffJoints:
    """PD joint torques holding a posture: T = -K (d - d0) - D w (extensor positive).

    With eq. 12's sign convention (positive torque extends), an extensor torque
    decreases d_j = theta_a - theta_b at trunk, hips and ankles and increases it at
    the knees (see :func:`taga_mj.passive.joint_angles`), so the restoring torque is
    +K (d - d0) there and -K (d - d0) at the knees. Optional extra torques (a
    function of t) are added.

    ``D_balance`` damps the whole body's rocking on its feet (the "ankle
    strategy"): a plantarflexor torque proportional to the shank's absolute rate
    (theta_shank grows as the body leans forward).
    """

    n_state = 0

    def __init__(self, d0: np.ndarray, K: float = 20000.0, D: float = 50.0, extra=None,
                 D_balance: float = 0.0):
        from .passive import joint_angles
        self._angles = joint_angles
        self.d0 = np.asarray(d0, dtype=float)
        self.K, self.D, self.extra, self.D_balance = K, D, extra, D_balance
        self.sign = np.array([-1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0])

    def initial_state(self):
        return np.zeros(0)

    def torque_spec(self) -> dict | None:
        """The same torques as data for the compiled loop (``extra`` must be the
        ``torques`` method of a :class:`~taga_mj.engine.RandomTorques`, or None)."""
        from .engine import RandomTorques, torque_spec
        A = w = phi = None
        if self.extra is not None:
            owner = getattr(self.extra, "__self__", None)
            if not isinstance(owner, RandomTorques):
                raise TypeError("StiffJoints.extra: only RandomTorques.torques runs compiled")
            A, w, phi = owner.A, owner.w, owner.phi
        return torque_spec(self.d0, self.K, self.D, self.sign, self.D_balance, A, w, phi)

    def __call__(self, t, frame, c):
        th, dth = frame.q[B.TH], frame.qd[B.TH]
        d = self._angles(th)
        w = self._angles(dth)
        T = -self.sign * (self.K * (d - self.d0) + self.D * w)
        if self.D_balance:
            T[5] += self.D_balance * dth[B.SHANK_R]
            T[6] += self.D_balance * dth[B.SHANK_L]
        if self.extra is not None:
            T = T + self.extra(t)
        return T, np.zeros(0)


def standing_state(cfg: Config, geom: B.Geometry, theta_foot: float = 0.9849,
                   sink: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """An upright posture, both feet flat at ``theta_foot`` (the angle at which the
    printed alpha1, alpha2 make the sole flat, ERRATA 11), soles ``sink`` below y = 0."""
    th = np.array([np.pi / 2, np.pi / 2, np.pi / 2, np.pi / 2, np.pi / 2, np.pi / 2,
                   theta_foot, theta_foot])
    q, qd = B.assemble(0.0, 1.0, th, geom=geom)
    pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
    q, qd = B.assemble(0.0, 1.0 - pos[:, 1].min() - sink, th, geom=geom)
    return q, qd


def flight_energy_error(cfg: Config, dt: float, duration: float = 2.0) -> float:
    """Max |E(t) - E(0)| [J] of the reference engine in flight from list K (gravity
    on; torques, damping and ground off) over ``duration`` at step ``dt``."""
    from .reference import ReferenceEngine
    eng = ReferenceEngine(with_dt(cfg, dt), ground=False, passive=False)
    g, ctrl = eng.geom, ZeroTorques()
    st = eng.initial(ctrl)
    E0 = B.kinetic_energy(st.qd, g) + B.potential_energy(st.q, g)
    err = 0.0
    for _ in range(int(round(duration / dt))):
        eng.step(st, ctrl)
        err = max(err, abs(B.kinetic_energy(st.qd, g) + B.potential_energy(st.q, g) - E0))
    return err


def assert_restore_reproduces(engine, controller, n_steps: int) -> None:
    """Step ``n_steps``, snapshot, step ``n_steps`` more; restore the snapshot and
    step again: the two ends must be bit-identical (body, latches, time)."""
    st = engine.initial(controller)
    for _ in range(n_steps):
        engine.step(st, controller)
    snap = st.copy()
    for _ in range(n_steps):
        engine.step(st, controller)
    again = snap.copy()
    for _ in range(n_steps):
        engine.step(again, controller)
    assert np.array_equal(st.q, again.q) and np.array_equal(st.qd, again.qd)
    assert np.array_equal(st.latch.x_rest, again.latch.x_rest) and st.t == again.t
