"""Diagnostic scenarios shared by the tests and scripts: a stiff-jointed standing
body, and the flight-energy check of the reference engine.

Not part of the model: tools to check it (tests/test_reference.py,
scripts/reference_invariants.py).
"""

from __future__ import annotations

import sys

import numpy as np

from ..config.load import load_config
from ..config.params import Config
from ..files import save_npz
from ..jit import COMPILED
from ..model.body import segments as B
from ..model.body.ground import ContactLatch
from ..model.neural.controller import NeuralController
from ..model.torques import ZeroTorques
from ..sim.engines.factory import make_engine
from ..sim.engines.reference import ReferenceEngine
from ..sim.simulate import simulate
from ..sim.state import SimState


def with_dt(cfg: Config, dt: float) -> Config:
    """``cfg`` with another integration step."""
    return cfg.with_sim(dt=dt, record_dt=dt)



def standing_state(cfg: Config, geom: B.Geometry, theta_foot: float = 0.9849,
                   sink: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """An upright posture, both feet flat at ``theta_foot`` (the angle at which the
    printed alpha1, alpha2 make the sole flat, reading foot_neutral), soles ``sink`` below y = 0."""
    th = np.array([np.pi / 2, np.pi / 2, np.pi / 2, np.pi / 2, np.pi / 2, np.pi / 2,
                   theta_foot, theta_foot])
    q, qd = B.assemble(0.0, 1.0, th, geom=geom)
    pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
    q, qd = B.assemble(0.0, 1.0 - pos[:, 1].min() - sink, th, geom=geom)
    return q, qd


def flight_energy_error(cfg: Config, dt: float, duration: float = 2.0) -> float:
    """Max |E(t) - E(0)| [J] of the reference engine in flight from list K (gravity
    on; torques, damping and ground off) over ``duration`` at step ``dt``."""
    eng = ReferenceEngine(with_dt(cfg, dt), ground=False, passive=False)
    g = eng.geom
    res = simulate(eng, ZeroTorques(), duration, record_dt=dt, stop_on_fall=False)
    E = [B.kinetic_energy(qd, g) + B.potential_energy(q, g) for q, qd in zip(res.q, res.qd)]
    return float(np.max(np.abs(np.array(E) - E[0])))


def assert_restore_reproduces(engine, controller, n_steps: int) -> None:
    """Step ``n_steps``, snapshot, step ``n_steps`` more; restore the snapshot and
    step again: the two ends must be bit-identical (body, latches, time)."""
    dur = n_steps * engine.dt
    first = simulate(engine, controller, dur, record_dt=engine.dt, stop_on_fall=False)
    st = simulate(engine, controller, dur, state=first.final, record_dt=engine.dt,
                  stop_on_fall=False).final
    again = simulate(engine, controller, dur, state=first.final.copy(), record_dt=engine.dt,
                     stop_on_fall=False).final
    assert np.array_equal(st.q, again.q) and np.array_equal(st.qd, again.qd)
    assert np.array_equal(st.latch.x_rest, again.latch.x_rest) and st.t == again.t


def kernel_probe(cfg: Config, seed: int = 0, n_states: int = 20, n_steps: int = 8
                 ) -> dict[str, np.ndarray]:
    """Every intermediate of the closed loop over seeded random states, for comparing the
    compiled kernels with the same source uncompiled (``NUMBA_DISABLE_JIT=1``).

    States: list K's posture with every angle moved by up to 0.3 rad and every rate by up
    to 3 rad/s, the pelvis lowered so that some heels and toes are below the ground,
    random latches, a random neural state. Per state: the frame (heel/toe kinematics,
    eq. 11, eq. 12), every controller intermediate (:class:`taga_mj.model.neural.controller.Work`,
    dc/dt), the reference engine's accelerations and constraint forces, MuJoCo's
    accelerations (coupled evaluation), and ``n_steps`` steps of each scheme.
    Returns name -> array stacked over the states.
    """
    rng = np.random.default_rng(seed)
    geom = B.Geometry.from_params(cfg.body)
    ic = cfg.initial
    engines = {"reference": make_engine(cfg, "reference"),
               "coupled": make_engine(cfg, "mujoco", mode="coupled"),
               "native_rk4": make_engine(cfg, "mujoco", mode="native", integrator="rk4"),
               "native_implicitfast": make_engine(cfg, "mujoco", mode="native",
                                                  integrator="implicitfast")}
    # the numerical variants (taga_mj.sim.switching, loop.GILL_A): located switching on every
    # scheme, Runge-Kutta-Gill on the paper's two
    loc, gill = cfg.with_sim(switching="located"), cfg.with_sim(rk="gill")
    engines.update({
        "reference_located": make_engine(loc, "reference"),
        "coupled_located": make_engine(loc, "mujoco", mode="coupled"),
        "native_rk4_located": make_engine(loc, "mujoco", mode="native"),
        "reference_gill": make_engine(gill, "reference"),
        "coupled_gill": make_engine(gill, "mujoco", mode="coupled")})
    ctl = NeuralController(cfg)
    out: dict[str, list] = {}

    def put(k, v):
        out.setdefault(k, []).append(np.array(v, dtype=float))

    for _ in range(n_states):
        th = np.array(ic.theta) + rng.uniform(-0.3, 0.3, B.N_SEG)
        dth = np.array(ic.dtheta) + rng.uniform(-3.0, 3.0, B.N_SEG)
        q, qd = B.assemble(ic.x2, ic.y2 - rng.uniform(0.0, 0.05), th, ic.dx2, ic.dy2, dth,
                           geom=geom)
        pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
        latch = ContactLatch(rng.uniform(size=4) < 0.7, pos[:, 0] + rng.uniform(-0.02, 0.02, 4))
        c = rng.uniform(-1.0, 1.5, ctl.n_state)
        fr = engines["reference"].frame(q, qd, latch)
        for k in ("pos", "vel", "F_g", "T_p"):
            put(f"frame_{k}", getattr(fr, k))
        rec = ctl.record(0.0, fr, c)
        for k, v in rec._asdict().items():
            put(f"controller_{k}", v)
        ev = engines["reference"].evaluate(0.0, q, qd, c, latch, ctl)
        put("reference_qdd", ev["qdd"])
        put("reference_F", ev["F"])
        ev = engines["coupled"].evaluate(0.0, q, qd, c, latch, ctl)
        put("mujoco_qacc", ev["qacc"])
        put("mujoco_qdd", ev["qdd"])
        for name, eng in engines.items():
            st = SimState(0.0, q.copy(), qd.copy(), c.copy(), latch.copy())
            res = simulate(eng, ctl, n_steps * eng.dt, state=st, record_dt=eng.dt,
                           stop_on_fall=False)
            put(f"{name}_steps_q", res.q)
            put(f"{name}_steps_c", res.c)
    return {k: np.stack(v) for k, v in out.items()}


def _probe_main() -> None:
    """``python -m taga_mj.analysis.checks OUT.npz SEED N``: write :func:`kernel_probe` (used by
    tests/test_compiled.py in a child process with ``NUMBA_DISABLE_JIT=1``)."""
    out, seed, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    res = kernel_probe(load_config("default"), seed, n)
    res["compiled"] = np.array(COMPILED)
    save_npz(out, res)


if __name__ == "__main__":
    _probe_main()
