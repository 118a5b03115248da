"""Fine cycles: a run re-simulated at the integration step, for the GRF peaks.

Sampling. A run records every ``sim.record_dt`` (5 ms by default); gait events
come from the latch events at the 0.25 ms step. The model's heel-strike spike
lasts a few ms, so 5 ms samples blunt it: :func:`fine_cycles` continues the run
from its saved end state (``state.npz``, already on the limit cycle) for a few
cycles recorded at every step, and the GRF peaks are read from that.
"""

from __future__ import annotations

import zipfile
import zlib

import numpy as np

from ..errors import ConfigError
from ..files import save_npz
from ..model.neural.controller import NeuralController
from ..model.torques import ZeroTorques
from ..sim.engines.factory import Scheme
from ..sim.simulate import read_state, simulate
from .run import Run


#: Cycles recorded at every step by :func:`fine_cycles`.
FINE_CYCLES = 2
FINE_FILE = "fine_cycles.npz"


def scheme_of(run: Run) -> Scheme:
    """The scheme a run was made with, from its metrics (engine, mode, integrator,
    contact; a record without a mode is native's, of before the coupled scheme); its
    switching and rk are its configuration's."""
    name = str(run.metrics.get("engine", ""))
    if name == "reference":
        return Scheme(engine="reference")
    if name.startswith("mujoco"):
        return Scheme(mode=run.metrics.get("mode") or "native",
                      integrator=run.metrics.get("integrator") or "rk4",
                      contact=run.metrics.get("contact") or "paper")
    raise ConfigError(f"metrics.json: unknown engine {name!r} (damaged?)")


def make_engine(run: Run):
    """The engine a run was made with (:func:`scheme_of`), checked by its name."""
    eng = scheme_of(run).make_engine(run.cfg)
    name = str(run.metrics.get("engine", ""))
    if eng.name != name:
        raise ConfigError(f"metrics.json: cannot rebuild engine {name!r} from its mode, "
                          f"integrator and contact (got {eng.name!r}; damaged?)")
    return eng


def make_controller(run: Run):
    if run.metrics.get("controller", "neural") == "passive":
        return ZeroTorques()
    return NeuralController(run.cfg)


def fine_cycles(run: Run, *, n_cycles: int = FINE_CYCLES, cache: bool = True) -> Run | None:
    """The run continued from its end state (``state.npz``) for ``n_cycles`` + 1
    cycle periods, recorded at every integration step, or None when the run has no
    end state or no steady walking.

    :func:`taga_mj.sim.simulate.simulate` continues bit-identically from a saved state;
    the end of a walking run is on its limit cycle, so these cycles stand for the
    steady cycles of the record at 0.25 ms. Cached in ``run_dir/fine_cycles.npz``
    (remade when state.npz is newer).
    """
    if run.path is None:
        return None
    state_file = run.path / "state.npz"
    period = run.metrics.get("cycle_period_s")
    if not state_file.exists() or run.metrics.get("status") != "walking" or not period:
        return None
    out = run.path / FINE_FILE
    if cache and out.exists() and out.stat().st_mtime >= state_file.stat().st_mtime:
        try:
            with np.load(out) as z:
                return Run({k: z[k] for k in z.files}, run.metrics, run.cfg, None)
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error):
            pass                                 # a damaged cache: made again
    engine = make_engine(run)
    controller = make_controller(run)
    state = read_state(state_file, int(getattr(controller, "n_state", 0)), "--run")
    res = simulate(engine, controller, (n_cycles + 1) * float(period) + 0.1,
                   state=state, record_dt=run.cfg.sim.dt)
    keep = ("t", "F_g", "contact_events", "contact_initial")
    arrays = {k: v for k, v in res.arrays().items() if k in keep}
    if cache:
        save_npz(out, arrays)
    return Run(arrays, run.metrics, run.cfg, None)
