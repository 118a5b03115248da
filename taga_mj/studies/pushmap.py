"""Push-recovery map: ``taga-mj experiment push-map``.

The largest forward and the largest backward horizontal push on the HAT (a 0.1 s
force pulse at its centre of mass, its size the impulse in N s) that the gait
survives, at :data:`N_PHASES` phases of the cycle (percent of the cycle after a
right heel strike). Survives: no fall in the ``after`` s after the push, and the
cycle period back within 1 % of the unperturbed period and staying there to the
end (:func:`taga_mj.studies.experiment.recovery`, at least 3 cycles). The largest size is
found by expanding (:data:`EXPAND_NS`) until a push is not survived and bisecting to
:data:`TOLERANCE_NS`. Survival need not be monotonic in the size (a larger push can
land the swing foot better); the map gives the first boundary from 0, and every size
tried with its outcome is in ``push_map.json``.

Every evaluation starts from the same state on the limit cycle (``settle`` s from
list K), a little before the right heel strike from which the phase is counted, so
the runs differ only by the push.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..files import atomic_write, save_json
from ..model.neural.controller import NeuralController
from ..sim.schedule import Schedule, impulse_pulse
from ..sim.simulate import settled_state, simulate
from . import common
from ..analysis.gait import recovery, reference_cycle, right_heel_strikes
from .pool import Workers

N_PHASES = 20
PUSH_LENGTH = 0.1
EXPAND_NS = (5.0, 10.0, 20.0, 40.0, 80.0)
TOLERANCE_NS = 0.25
SEGMENT = "hat"


@dataclasses.dataclass(frozen=True)
class Setup(common.Setup):
    """The map's evaluations: :class:`taga_mj.studies.common.Setup` (configuration,
    settle, scheme, overrides) and ``after``, the run after each push [s]."""

    after: float = 10.0


def reference(setup: Setup):
    """(start state, time of the right heel strike the phases count from, period):
    the state after ``settle`` s from list K, the first right heel strike at least 0.5 s
    later, and the mean of the unperturbed cycle periods after it
    (:func:`taga_mj.analysis.gait.reference_cycle`)."""
    cfg = setup.load()
    st = settled_state(setup.engine(cfg), NeuralController(cfg), setup.settle,
                       f"configuration {setup.config!r}")
    ahead = simulate(setup.engine(cfg), NeuralController(cfg), 2.0 + setup.after, state=st)
    t_strike, period = reference_cycle(right_heel_strikes(ahead), st.t + 0.5)
    return st, t_strike, period


def survives(setup: Setup, state, t_strike: float, period: float, phase: float,
             impulse: float) -> dict[str, Any]:
    """One push of ``impulse`` N s (+ forward) at ``phase`` percent after ``t_strike``."""
    cfg = setup.load()
    return push(setup.engine(cfg), NeuralController(cfg), state, t_strike, period, phase,
                impulse, setup.after)


def push(engine, controller, state, t_strike: float, period: float, phase: float,
         impulse: float, after: float) -> dict[str, Any]:
    """One push of ``impulse`` N s (+ forward) at ``phase`` percent of ``period`` after
    ``t_strike``, run from ``state`` on ``engine`` and ``controller`` to ``after`` s past
    the push: survived (the module docstring) or not."""
    t_on = t_strike + phase / 100.0 * period
    sched = Schedule(pulses=(impulse_pulse(SEGMENT, t_on, (impulse, 0.0), PUSH_LENGTH),))
    res = simulate(engine, controller, t_on - state.t + after, state=state, schedule=sched)
    if not res.success:
        return {"impulse_Ns": impulse, "survives": False, "fell_at": res.t_fall}
    s = right_heel_strikes(res)
    k = recovery(s[:-1], np.diff(s), t_on, period)
    return {"impulse_Ns": impulse, "survives": k is not None, "strides_to_recover": k}


def search(job) -> dict[str, Any]:
    """The largest survived push at one phase in one direction (module docstring)."""
    setup, state, t_strike, period, phase, direction = job
    tried = []

    def ok(j: float) -> bool:
        r = survives(setup, state, t_strike, period, phase, direction * j)
        tried.append(r)
        return r["survives"]

    good, bad = 0.0, None
    for j in EXPAND_NS:
        if ok(j):
            good = j
        else:
            bad = j
            break
    while bad is not None and bad - good > TOLERANCE_NS:
        mid = 0.5 * (good + bad)
        if ok(mid):
            good = mid
        else:
            bad = mid
    return {"phase_pct": phase, "direction": direction, "max_Ns": good, "first_fail_Ns": bad,
            "tried": tried}


def run(setup: Setup = Setup(), *, jobs: int | None = None, progress: bool = True,
        phases: np.ndarray | None = None) -> dict[str, Any]:
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)
    t0 = time.perf_counter()
    phases = np.arange(N_PHASES) * (100.0 / N_PHASES) if phases is None else np.asarray(phases)
    state, t_strike, period = reference(setup)
    jobs_ = [(setup, state, t_strike, period, float(p), d) for p in phases for d in (1, -1)]
    rows = []
    with Workers(jobs) as workers:
        for i, r in enumerate(workers.ordered(search, jobs_), 1):
            rows.append(r)
            say(f"[{i}/{len(jobs_)} {time.perf_counter() - t0:5.0f} s] phase {r['phase_pct']:4.0f} % "
                f"{'forward ' if r['direction'] > 0 else 'backward'}: survives {r['max_Ns']:.2f} N s"
                + (f", not {r['first_fail_Ns']:.2f}" if r["first_fail_Ns"] is not None else ""))
    fwd = [r["max_Ns"] for r in rows if r["direction"] > 0]
    bwd = [r["max_Ns"] for r in rows if r["direction"] < 0]
    return {"config": setup.config, "segment": SEGMENT, "push_length_s": PUSH_LENGTH,
            "after_s": setup.after, "integrator": setup.scheme.integrator,
            "scheme": setup.scheme.as_dict(),
            "tolerance_Ns": TOLERANCE_NS, "period_s": period, "t_strike_s": t_strike,
            "phase_pct": [float(p) for p in phases], "max_forward_Ns": fwd,
            "max_backward_Ns": bwd, "searches": rows, "wall_s": time.perf_counter() - t0}


def plot(result: dict[str, Any], path: Path) -> None:
    import matplotlib          # deferred: loaded only to draw (Agg, no display)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ph = np.asarray(result["phase_pct"])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(ph, result["max_forward_Ns"], "o-", color="tab:red", label="forward")
    ax.plot(ph, -np.asarray(result["max_backward_Ns"]), "o-", color="tab:blue", label="backward")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("phase of the push [% of the cycle after right heel strike]")
    ax.set_ylabel("largest survived impulse [N s]")
    ax.set_title(f"Push recovery ({result['config']}): {result['push_length_s']:g} s pulse on "
                 f"the {result['segment'].upper()}")
    ax.legend()
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120), suffix=".png")
    plt.close(fig)


def main(out: Path, *, jobs: int | None = None, config: str = "default") -> int:
    """``taga-mj experiment push-map [--config NAME]``: run, write OUT/push_map.json and
    .png."""
    result = run(Setup(config=config), jobs=jobs)
    save_json(out / "push_map.json", {k: v for k, v in result.items()})
    plot(result, out / "push_map.png")
    f, b = result["max_forward_Ns"], result["max_backward_Ns"]
    print(f"forward: {min(f):.2f} to {max(f):.2f} N s; backward: {min(b):.2f} to "
          f"{max(b):.2f} N s over {len(f)} phases")
    print(f"wrote {out / 'push_map.json'}, {out / 'push_map.png'} ({result['wall_s']:.0f} s)")
    return 0
