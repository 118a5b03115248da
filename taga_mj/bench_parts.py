"""Where a step's time goes: each part of the closed loop timed alone, compiled as the loop
compiles it (``taga-mj bench --parts``; also part of every ``taga-mj bench``).

Each part is called ``n`` times in a row from a compiled kernel at one walking state (the
default configuration after ``settle_s`` of walking from list K, on the coupled scheme),
so that the time per call is that of the part as the loop runs it: inlined, without
numba's reference counting, at the same state each time (a step of length 0: the same
operations as a real step, the state left as it was). The loop's own time per step and
bare RK4 ``mj_step`` are timed in the same repeat; every figure is the median over the
repeats. The accounting splits a located step of the default into MuJoCo's four
``mj_forward`` calls, the three evaluations of the body and controller a step makes (its
first stage's is the previous step's last), the step's other work (coordinate maps, stage
states, the Runge-Kutta combination) and what the located switches and records add.
"""

from __future__ import annotations

import statistics
import time
from typing import Any, Callable

import numpy as np

from .jit import kernel, mj_forward
from .config.load import load_config
from .model.body.coords import from_inertial, to_inertial
from .model.neural.controller import NeuralController, neural_controller
from .sim import loop
from .sim.engines.factory import Scheme
from .sim.simulate import Runner, settled_state, simulate


@kernel
def _mj_forward(n: int, m: loop.Model) -> None:
    for _ in range(n):
        mj_forward(m.mj.m_ptr, m.mj.d_ptr)


@kernel
def _evaluate(n: int, t: float, state: loop.LoopState, m: loop.Model,
              sched, s: loop.Scratch, w, dc: np.ndarray) -> None:
    for _ in range(n):
        s.kin_ok[0] = False
        loop.evaluate(t, state, m, sched, s, w, dc)


@kernel
def _controller(n: int, state: loop.LoopState, mass: np.ndarray, s: loop.Scratch, w,
                dc: np.ndarray) -> None:
    q, qd, c, engaged, x_rest, P = state
    for _ in range(n):
        neural_controller(q, qd, (s.pos, s.F_g, x_rest), c, mass, P, w, s.added, dc)


@kernel
def _body_forces(n: int, state: loop.LoopState, m: loop.Model,
                 s: loop.Scratch) -> None:
    q, qd, c, engaged, x_rest, P = state
    for _ in range(n):
        s.kin_ok[0] = False
        loop.body_forces(q, qd, engaged, x_rest, m, P, s)


@kernel
def _coordinates(n: int, state: loop.LoopState, m: loop.Model, s: loop.Scratch) -> None:
    q, qd, c, engaged, x_rest, P = state
    for _ in range(n):
        from_inertial(q, qd, m.coords, s.x0, s.v0)
        to_inertial(s.x0, s.v0, m.coords, s.q, s.qd)


@kernel
def _switching(n: int, state: loop.LoopState, m: loop.Model,
               s: loop.Scratch, w, out: np.ndarray) -> None:
    for _ in range(n):
        loop.located_values(state, m, s, w, out)


@kernel
def _step(n: int, t: float, state: loop.LoopState, m: loop.Model, sched,
          s: loop.Scratch, w) -> None:
    for _ in range(n):
        loop.scheme_step(t, 0.0, state, m, sched, s, w)


#: (name, what it is) of each part, in the table's order.
PARTS = (
    ("bare_rk4", "bare mj_step, RK4 (the baseline)"),
    ("loop_located", "the default's loop, one step (coupled RK4, located, records)"),
    ("step", "one coupled RK4 step (4 mj_forward, 3 evaluations)"),
    ("mj_forward", "mj_forward"),
    ("evaluate", "one evaluation: eq. 11/12 and the controller"),
    ("controller", "  the controller (eq. 5, 8, 9, 15, 20-30)"),
    ("body_forces", "  heel/toe kinematics, eq. 11, eq. 12"),
    ("coordinates", "coordinate maps, both ways (eq. 13)"),
    ("switching", "the switching functions at a state"),
)


def parts(config: str = "default", settle_s: float = 3.0, n: int = 20000,
          repeats: int = 3, bare: Callable[[int], float] | None = None) -> dict[str, Any]:
    """Microseconds per call of each of :data:`PARTS` (medians over ``repeats``) and the
    accounting of a located step; ``bare(n_steps)`` times bare RK4 stepping (the bench's)."""
    scheme = Scheme(mode="coupled", switching="located")
    cfg = scheme.configure(load_config(config))
    eng = scheme.make_engine(cfg)
    st = settled_state(eng, NeuralController(cfg), settle_s, f"configuration {config!r}")
    r = Runner(eng, NeuralController(cfg))
    m, s, w, sched = r.model, r.scratch, r.work, r.sched
    state = loop.LoopState(st.q, st.qd, st.c, st.latch.engaged, st.latch.x_rest, r.params(st))
    dc = np.zeros(s.kc.shape[1])
    sw = np.zeros(s.sw.shape[1])
    mass = r.controller.mass
    calls = {
        "mj_forward": lambda k: _mj_forward(k, m),
        "evaluate": lambda k: _evaluate(k, st.t, state, m, sched, s, w, dc),
        "controller": lambda k: _controller(k, state, mass, s, w, dc),
        "body_forces": lambda k: _body_forces(k, state, m, s),
        "coordinates": lambda k: _coordinates(k, state, m, s),
        "switching": lambda k: _switching(k, state, m, s, w, sw),
        "step": lambda k: _step(k, st.t, state, m, sched, s, w),
    }
    r.evaluate(st.t, st.q, st.qd, st.c, st.latch)       # s, w hold the state's evaluation
    for f in calls.values():
        f(2)                                             # compiled (or loaded) here
    simulate(eng, NeuralController(cfg), 0.01)           # the loop compiled (or loaded)
    times: dict[str, list[float]] = {k: [] for k, _ in PARTS}
    duration = n * cfg.sim.dt
    for _ in range(repeats):
        if bare is not None:
            times["bare_rk4"].append(bare(n))
        res = simulate(eng, NeuralController(cfg), duration, record_dt=cfg.sim.record_dt)
        times["loop_located"].append(1e6 * res.wall_s / n)
        for name, f in calls.items():
            t0 = time.perf_counter()
            f(n)
            times[name].append(1e6 * (time.perf_counter() - t0) / n)
    us = {k: statistics.median(v) for k, v in times.items() if v}
    loop_us = us["loop_located"]
    step_other = us["step"] - 4 * us["mj_forward"] - 3 * us["evaluate"]
    account = {
        "mj_forward_x4": 4 * us["mj_forward"],
        "evaluations_x3": 3 * us["evaluate"],
        "step_other": step_other,
        "located_and_records": loop_us - us["step"],
    }
    return {"config": config, "settle_s": settle_s, "calls": n, "repeats": repeats,
            "us_per_call": us, "us_per_call_repeats": times,
            "located_step_accounting_us": account,
            "what": dict(PARTS)}


def table(p: dict[str, Any]) -> list[str]:
    """The parts' table, a line a row, and the accounting of a located step."""
    us = p["us_per_call"]
    base = us.get("bare_rk4")
    out = [f"{'part':68s} {'us':>7s} {'x RK4':>6s}", "-" * 83]
    for name, what in PARTS:
        if name in us:
            ratio = "-" if base is None else f"{us[name] / base:.2f}"
            out.append(f"{what:68s} {us[name]:7.3f} {ratio:>6s}")
    a = p["located_step_accounting_us"]
    out.append(f"a located step, {us['loop_located']:.2f} us: "
               f"4 mj_forward {a['mj_forward_x4']:.2f}, 3 evaluations "
               f"{a['evaluations_x3']:.2f}, the step's other work {a['step_other']:.2f}, "
               f"located switches and records {a['located_and_records']:.2f}")
    return out
