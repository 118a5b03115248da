"""Runs: an engine and a controller stepped through the one compiled loop
(:mod:`taga_mj.sim.loop`), falls detected, records kept.

:class:`Runner` prepares the loop for an engine, a controller and a perturbation
schedule (:mod:`taga_mj.sim.schedule`) and advances a :class:`SimState` in place;
every stepping caller (``simulate``, each engine's ``step``, the viewer, the
cross-validation, the checks) goes through it. Shaped like ``scipy.integrate.solve_ivp``: :func:`simulate` takes an engine, a
controller and a duration with keyword-only options and returns a frozen
:class:`SimResult` with ``t``, the states, ``status``, ``message`` and
``success``. A fall is a terminal event, not an exception.
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import sys
import threading
import time
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable

import numba
import numpy as np
from numba.core.caching import UserProvidedCacheLocator

from . import adaptive, loop
from ..config.packing import N_PACKED, pack
from ..errors import ConfigError
from ..files import existing_ancestor, save_npz
from ..model.body import segments as B
from ..model.neural.controller import NeuralController, derive, new_work, record_fields
from .loop import PELVIS_MIN_HEIGHT
from .schedule import Schedule, compile_schedule
from .state import Controller, Engine, SimState


#: Longest stretch of simulated time per call of the compiled loop [s].
CHUNK_S = 1.0


def fall_reason(st: SimState) -> str | None:
    """Why the body counts as fallen (or diverged) in state ``st``, or None
    (:func:`taga_mj.sim.loop.fall_code`)."""
    return _REASONS[loop.fall_code(st.q, st.qd, st.c)](st)


_REASONS = {
    loop.RUNNING: lambda st: None,
    loop.DIVERGED: lambda st: "diverged: non-finite state",
    loop.FELL_PELVIS: lambda st: (f"fell: pelvis at {st.q[B.Y][B.PELVIS]:.3f} m, below "
                                  f"{PELVIS_MIN_HEIGHT} m"),
    loop.FELL_TRUNK: lambda st: (f"fell: trunk tilted "
                                 f"{math.degrees(st.q[B.TH][B.HAT] - math.pi / 2):+.1f} deg "
                                 "from vertical"),
}


def controller_kind(controller: Controller) -> tuple[int, dict | None]:
    """How the loop runs ``controller``: NEURAL, TORQUE (with its data) or PYTHON."""
    if type(controller) is NeuralController:
        return loop.NEURAL, None
    spec = getattr(controller, "torque_spec", None)
    if spec is not None:
        return loop.TORQUE, spec()
    return loop.PYTHON, None


#: The schemes whose compiled loop this process has looked for (:func:`announce_compile`).
_LOOKED: set[str] = set()
#: The schemes whose compiled loop this process has run (:func:`mark_compiled`).
_MARKED: set[str] = set()


def _compiled_marker(scheme: str) -> str:
    """The file that says the loop of ``scheme`` is in numba's cache for this copy of the
    package (in the cache folder numba keeps for loop.py's own source folder, so that
    another checkout's loop does not count)."""
    where = str(numba.config.CACHE_DIR)
    sub = UserProvidedCacheLocator.get_suitable_cache_subpath(loop.__file__)
    return os.path.join(where, sub, f"loop.run_steps.{scheme}.compiled")


def announce_compile(scheme: str) -> None:
    """Once per process and scheme, before the first closed loop of that scheme is built:
    when numba's cache holds no compiled loop of it for this copy of the package (the first
    run after an install, or after an edit of a kernel module,
    :func:`taga_mj.jit.kernel_sources`), say on stderr that the next minute or so is the
    one-time compile, and where it is cached. Each scheme (``native``, ``coupled``,
    ``reference``) is compiled when first used."""
    if scheme in _LOOKED or numba.config.DISABLE_JIT:
        return
    _LOOKED.add(scheme)
    if not os.path.exists(_compiled_marker(scheme)):
        print(f"taga-mj: compiling the closed loop of the {scheme} scheme once, about a minute "
              f"on 2 cores (cached in {numba.config.CACHE_DIR}; later runs start in a "
              "second)", file=sys.stderr, flush=True)


def mark_compiled(scheme: str) -> None:
    """After a loop of ``scheme`` has run: its marker for :func:`announce_compile`."""
    if scheme in _MARKED or numba.config.DISABLE_JIT:
        return
    _MARKED.add(scheme)
    path = _compiled_marker(scheme)
    try:
        if not os.path.exists(path):
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w"):
                pass
    except OSError:          # a read-only cache: the announcement is only a courtesy
        pass


class Runner:
    """The one loop prepared for an engine, a controller and a schedule: the kernel's
    model, the packed parameters, the work arrays. :meth:`advance` steps a
    :class:`SimState` in place; :func:`simulate` and every engine's ``step`` use it."""

    def __init__(self, engine: Engine, controller: Controller, schedule=None):
        self.engine, self.controller = engine, controller
        kind, torque = controller_kind(controller)
        n_c = int(getattr(controller, "n_state", 0))
        self.kind = kind
        self.model = engine.kernel_model(kind, n_c, torque)
        self.scheme_name = loop.SCHEME_NAMES[self.model.num.scheme]
        self._run = loop.run_steps
        if self.model.num.adaptive:
            self.scheme_name += "-adaptive"
            self._run = adaptive.run_adaptive
        # adaptive: the state, time and grid origin the loop last returned (a call that
        # goes on from there keeps the step's own state: its length, its first stage)
        self._resume: tuple = (math.nan, 0.0, None)
        announce_compile(self.scheme_name)
        P = getattr(controller, "P", None)
        #: the packed parameters of the configuration (or the controller's); a run's own
        #: (:meth:`params`) are these with the changes its state carries
        self.P = pack(engine.cfg) if P is None else P.copy()
        self.work = new_work(self.P)
        self._derived = self.P.tobytes()     # the parameters self.work was derived from
        self.sched = compile_schedule(schedule if schedule is not None else Schedule())
        n_x = self.model.mj.qpos.shape[0] if self.model.num.scheme != loop.REFERENCE else B.N_Q
        self.scratch = loop.new_scratch(n_x, n_c)
        self._ev = np.zeros((256, loop.EV_C + n_c))   # the loop's event rows (EV_*)
        self._norec = (np.zeros((0, loop.N_COLS)), np.zeros((0, n_c)), np.zeros((0, n_c)))

    @contextmanager
    def _python_slots(self):
        """The Python objects the loop's object-mode bridges call, set for the duration."""
        if self.kind == loop.PYTHON:
            loop.PYTHON_CONTROLLER[0] = self.controller
        try:
            yield
        finally:
            loop.PYTHON_CONTROLLER[0] = None

    def params(self, st: SimState | None = None) -> np.ndarray:
        """The packed parameters of a run at the state ``st``: :attr:`P` with the changes
        it carries (:attr:`SimState.changes`), the derived arrays of the work made from
        them. None: :attr:`P`."""
        P = self.P.copy()
        if st is not None and len(st.changes):
            P[st.changes[:, 0].astype(np.int64)] = st.changes[:, 1]
        key = P.tobytes()
        if key != self._derived:             # derived once per set of parameters
            derive(P, self.work)
            self._derived = key
        return P

    def changes(self, P: np.ndarray) -> np.ndarray:
        """The rows (index in P, value) where a run's parameters P differ from :attr:`P`."""
        i = np.flatnonzero(P != self.P)
        return np.column_stack([i.astype(float), P[i]])

    def evaluate(self, t: float, q: np.ndarray, qd: np.ndarray, c: np.ndarray,
                 latch, P: np.ndarray | None = None) -> np.ndarray:
        """One evaluation at (t, q, qd, c) (:func:`taga_mj.sim.loop.evaluate`), with the
        parameters P (None: :meth:`params` of none): the forces and the controller's
        intermediates into the scratch and work arrays; returns dc/dt."""
        dc = np.zeros(self.scratch.c.shape[0])
        self.scratch.kin_ok[0] = False
        P = self.params() if P is None else P
        with self._python_slots():
            loop.evaluate(t, loop.LoopState(q, qd, c, latch.engaged, latch.x_rest, P),
                          self.model, self.sched, self.scratch, self.work, dc)
        return dc

    def record(self, st: SimState, rec, count: np.ndarray) -> None:
        """Write the record of the state ``st`` (the final state of a run) into row
        count[loop.C_RECORDS] of ``rec`` (:func:`taga_mj.sim.loop.write_record`), from one evaluation."""
        k = int(count[loop.C_RECORDS])
        dc = self.evaluate(st.t, st.q, st.qd, st.c, st.latch, self.params(st))
        loop.write_record(rec[0][k], st.t, st.q, st.qd, self.scratch, self.work,
                          self.kind == loop.NEURAL)
        rec[1][k], rec[2][k] = st.c, dc
        count[loop.C_RECORDS] = k + 1

    def advance(self, st: SimState, n_steps: int, *, every: int = 1, rec=None,
                check_fall: bool = True, record_fall: bool = True,
                events: list | None = None, count: np.ndarray | None = None,
                event_rows: list | None = None) -> int:
        """Step ``st`` ``n_steps`` times (in place) through :func:`taga_mj.sim.loop.run_steps`;
        returns its code (RUNNING, a fall, DIVERGED). ``rec``: (rows, rows_c, rows_dc)
        record arrays; ``count`` the run's counters (kept across calls); ``events``:
        a list to which each latch change's (t, point, on) is appended; ``event_rows``:
        one to which its whole row (the state there: loop.EV_*) is appended."""
        if count is None:
            count = loop.new_counters()
        rec = self._norec if rec is None else rec
        dt = self.engine.dt
        origin = st.t - st.n_steps * dt
        if self.model.num.adaptive:
            t_r, origin_r, y_r = self._resume
            if st.t == t_r and np.array_equal(y_r, _whole(st)):
                # going on from the state the loop returned: the step's state stands (a
                # chunked run is the same to the bit), and a return inside a record
                # interval (a fall) goes on on its grid
                if self.scratch.mid[0]:
                    origin = origin_r
            else:
                self.scratch.mid[0] = False
                self.scratch.k0_ok[0] = False
        clock = loop.new_clock(st.t, origin, float(st.n_steps - count[loop.C_STEPS]))
        done0 = int(count[loop.C_STEPS])
        P = self.params(st)
        state = loop.LoopState(st.q, st.qd, st.c, st.latch.engaged, st.latch.x_rest, P)
        io = loop.LoopIO(clock, count, rec[0], rec[1], rec[2], self._ev, every, check_fall,
                         record_fall)
        with self._python_slots():
            while True:
                count[loop.C_EVENTS] = 0
                code = self._run(done0 + n_steps, state, self.model, self.sched,
                                 self.scratch, self.work, io)
                if events is not None:
                    events.extend(map(tuple, self._ev[:count[loop.C_EVENTS], :3].tolist()))
                if event_rows is not None:
                    event_rows.extend(self._ev[:count[loop.C_EVENTS]].copy())
                if code != loop.EVENTS_FULL:
                    break
        mark_compiled(self.scheme_name)
        st.n_steps += int(count[loop.C_STEPS]) - done0
        st.t = float(clock[loop.K_T])
        st.changes = self.changes(P)
        self._derived = P.tobytes()          # the loop derived the work at each change
        if self.model.num.adaptive:
            self._resume = (st.t, float(clock[loop.K_ORIGIN]), _whole(st))
        self.engine.after_run(st)
        return int(code)


def _whole(st: SimState) -> np.ndarray:
    """Every number of a state but its time: body, controller, latches."""
    return np.concatenate([st.q, st.qd, st.c, st.latch.engaged, st.latch.x_rest])


@dataclass(frozen=True)
class SimResult:
    """A run's record.

    Attributes:
      t: (n,) record times [s].
      q, qd: (n, 24) body state in the paper's inertial coordinates.
      c: (n, n_state) controller state.
      F_g: (n, 4, 2) ground forces per heel and toe (order body.CONTACTS).
      T_p, T_a: (n, 7) passive and active joint torques.
      extra: controller intermediates recorded at the same times (name -> (n, ...)).
      status: "completed", "fell", "diverged" or "interrupted" (Ctrl-C; the run up to
        there is kept); message says why.
      t_fall: time of the fall or divergence, or None.
      final: the complete state at the end (restore it to continue the run).
      wall_s: wall-clock seconds of the run.
      contact_initial: (4,) bool, the latches at the start.
      dt: the engine's integration step [s].
      contact_events: (m, 3) every change of a heel or toe latch (eq. 11) at the
        integration step's resolution: time [s], contact index (order
        body.CONTACTS), 1 for touchdown / 0 for lift-off. Gait events are timed
        from these (see :mod:`taga_mj.analysis.gait`), not from the coarser records.
      steps: how the run was stepped: ``step`` ("fixed" or "adaptive"), the steps
        ``taken`` (accepted), ``rejected`` (adaptive), their ``mean_s`` and the switches
        ``located`` inside them (``sim.switching = "located"``).
      scheme: what the engine needs to be made again (:func:`scheme_words`): its ``mode``
        (MuJoCo's native or coupled; None for the reference engine), ``integrator`` and
        ``contact``; a run folder written from the result carries it in metrics.json.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    c: np.ndarray
    F_g: np.ndarray
    T_p: np.ndarray
    T_a: np.ndarray
    extra: dict[str, np.ndarray]
    status: str
    message: str
    t_fall: float | None
    final: SimState
    wall_s: float
    engine: str
    record_dt: float
    contact_events: np.ndarray
    contact_initial: np.ndarray
    dt: float
    steps: dict = field(default_factory=dict)
    scheme: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == "completed"

    def arrays(self, series: bool = True) -> dict[str, np.ndarray]:
        """All time series as a flat dict (the layout of ``trajectory.npz``), then the
        contact events, the start latches and the final state; ``series=False``: those
        last only (what a run whose records went to a ``sink`` adds at its end)."""
        out = {}
        if series:
            out = {"t": self.t, "q": self.q, "qd": self.qd, "c": self.c, "F_g": self.F_g,
                   "T_p": self.T_p, "T_a": self.T_a, **self.extra}
        out["contact_events"] = self.contact_events
        out["contact_initial"] = self.contact_initial
        for k, v in self.final.to_arrays().items():
            out[f"final_{k}"] = v
        return out


def record_bytes(duration: float, record_dt: float, n_c: int) -> int:
    """The bytes a run's records take, in memory or raw on disk: one row of the loop's
    columns (loop.N_COLS) and the controller's state and rate (2 n_c) every
    ``record_dt`` over ``duration`` (float64)."""
    return int((duration / record_dt + 2) * (loop.N_COLS + 2 * n_c) * 8)


def check_record_size(duration: float, record_dt: float, n_c: int, *, memory: bool = True,
                      disk=None, what: str = "--duration") -> None:
    """Refuse (ConfigError naming the size) a run whose records would not fit: with
    ``memory``, in half of this machine's memory (a run kept whole, :func:`simulate`
    without a sink); with ``disk`` (the run's folder), on that folder's file system,
    where a run written as it goes (:class:`taga_mj.analysis.run.RunWriter`) holds its
    raw records and, at the end, their compressed copy as well (at most as large).
    ``what`` names the duration in the refusal (the option or key that sets it)."""
    need = record_bytes(duration, record_dt, n_c)
    if memory and hasattr(os, "sysconf") and "SC_PHYS_PAGES" in os.sysconf_names:
        mem = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        if need > mem // 2:
            raise ConfigError(f"{what} {duration:g} s: its records take {_size(need)} at "
                              f"record_dt {record_dt * 1e3:g} ms, more than half of this "
                              f"machine's {_size(mem)} of memory; a shorter {what} or a "
                              "longer sim.record_dt fits")
    if disk is not None:
        where = existing_ancestor(disk)
        free = shutil.disk_usage(where).free
        if 2 * need > free:
            raise ConfigError(f"{what} {duration:g} s: writing its trajectory takes up to "
                              f"{_size(2 * need)} of disk ({_size(need)} of records at record_dt "
                              f"{record_dt * 1e3:g} ms, and their compressed copy), more "
                              f"than the {_size(free)} free on {where}")


def _size(b: float) -> str:
    """``b`` bytes in B, KiB, MiB, GiB or TiB (one decimal)."""
    for unit in ("B", "KiB", "MiB", "GiB"):
        if b < 1024:
            return f"{b:,.1f} {unit}" if unit != "B" else f"{b:,.0f} B"
        b /= 1024
    return f"{b:,.1f} TiB"


def simulate(engine: Engine, controller: Controller, duration: float, *,
             state: SimState | None = None, record_dt: float = 0.005,
             stop_on_fall: bool = True, progress: bool | Callable[[str], None] = False,
             progress_every: float = 5.0, schedule=None,
             keep_interrupted: bool = False,
             sink: Callable[[dict[str, np.ndarray]], None] | None = None) -> SimResult:
    """Run ``engine`` with ``controller`` for ``duration`` seconds in the compiled loop
    (:mod:`taga_mj.sim.loop`).

    Args:
      state: start here (a restored :class:`SimState`); default list K via
        ``engine.initial``. The given state is not modified.
      record_dt: recording interval, a whole multiple of the engine's step.
      stop_on_fall: end the run at the first fall (see :func:`fall_reason`).
      progress: True prints progress lines to stderr; a callable receives them.
      schedule: perturbations (:class:`taga_mj.sim.schedule.Schedule`): force pulses,
        a u0 time course, periodic neural inputs, parameter changes.
      keep_interrupted: on Ctrl-C, return the run up to there with status
        "interrupted" (``taga-mj walk`` keeps it); otherwise KeyboardInterrupt is
        raised once the loop has stopped cleanly between chunks (so no caller takes
        a cut-short run for a result).
      sink: each chunk's records are handed to ``sink(arrays)`` as the run goes (the
        time series of :meth:`SimResult.arrays`, in order) instead of being kept, so
        that memory does not grow with ``duration``; the result's time series then have
        no rows (:class:`taga_mj.analysis.run.RunWriter` writes them to a run folder).
    Returns:
      The :class:`SimResult`; samples are taken at the start and every
      ``record_dt`` after it, at the fall that ends a run (``stop_on_fall``), and at
      the end of an interrupted run that stopped at a record time.
    """
    dt = engine.dt
    every = int(round(record_dt / dt))
    if every < 1 or abs(every * dt - record_dt) > 1e-9 * record_dt:
        raise ValueError(f"record_dt {record_dt:g} is not a whole multiple of the time step {dt:g}")
    if not (duration >= 0 and math.isfinite(duration)):
        raise ValueError(f"duration must be a finite number >= 0, got {duration!r}")
    st = engine.initial(controller) if state is None else state.copy()
    n_steps = int(round(duration / dt))
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress is True else (
        progress if callable(progress) else None)
    if sink is None:
        check_record_size(duration, record_dt, int(getattr(controller, "n_state", 0)))
    runner = Runner(engine, controller, schedule)
    n_c = runner.scratch.c.shape[0]
    neural = runner.kind == loop.NEURAL
    # at most CHUNK_S simulated per compiled call, so Ctrl-C is seen within a fraction of
    # a second (the loop is restart-invariant: chunking changes no bit of the run)
    chunk = max(1, int(round(min(progress_every if say is not None else math.inf,
                                 CHUNK_S) / dt)))
    # the records of the whole run, or (sink) of one chunk: a record every `every` steps,
    # at a fall, and at the end
    n_rec = (n_steps if sink is None else min(chunk, n_steps)) // every + 3
    rec = (np.zeros((n_rec, loop.N_COLS)), np.zeros((n_rec, n_c)), np.zeros((n_rec, n_c)))
    count = loop.new_counters()

    events: list[tuple[float, int, int]] = []
    event_parts: list[np.ndarray] = []         # each chunk's events, as (m, 3) arrays

    def flush():
        event_parts.append(np.array(events, dtype=float).reshape(-1, 3))
        events.clear()
        if sink is not None and count[loop.C_RECORDS] > 0:
            k = int(count[loop.C_RECORDS])
            main, extra = _series(rec[0][:k], rec[1][:k], rec[2][:k], neural)
            sink({**main, **extra})
            count[loop.C_RECORDS] = 0

    engaged0 = st.latch.engaged.copy()
    t_start = st.t
    status, message, t_fall = "completed", f"ran {duration:g} s", None
    t0 = time.perf_counter()
    done = 0
    check = True
    every_say = max(1, int(round(progress_every / dt)))
    next_say = every_say
    with _ctrl_c() as stop:
        while done < n_steps:
            if stop[0]:             # Ctrl-C, seen between chunks: keep what was run
                status, message = "interrupted", f"interrupted at t = {st.t:.3f} s"
                break
            n = min(chunk, n_steps - done)
            before = int(count[loop.C_STEPS])
            code = runner.advance(st, n, every=every, rec=rec, check_fall=check,
                                  record_fall=stop_on_fall, events=events, count=count)
            done += int(count[loop.C_STEPS]) - before
            flush()
            if code != loop.RUNNING:
                reason = fall_reason(st) or ("diverged: non-finite state"
                                             if code == loop.DIVERGED else "fell")
                kind, _, why = reason.partition(": ")
                if t_fall is None or kind == "diverged":
                    status, message, t_fall = kind, f"{why} at t = {st.t:.3f} s", st.t
                if stop_on_fall or kind == "diverged":
                    break
                check = False
                continue
            if say is not None and done >= next_say:
                next_say += every_say
                wall = time.perf_counter() - t0
                say(f"  t = {st.t:6.1f} s   x_pelvis = {st.q[B.X][B.PELVIS]:7.2f} m   "
                    f"wall {wall:6.1f} s ({done * dt / max(wall, 1e-9):4.2f}x real time)")
    if status == "interrupted" and not keep_interrupted:
        raise KeyboardInterrupt(message)
    ended_by_fall = status == "diverged" or (status == "fell" and stop_on_fall)
    if done % every == 0 and not ended_by_fall:
        runner.record(st, rec, count)            # the final state is a record time
    flush()
    wall = time.perf_counter() - t0
    k = int(count[loop.C_RECORDS])
    main, extra = _series(rec[0][:k], rec[1][:k], rec[2][:k], neural)
    return SimResult(
        **main, extra=extra,
        contact_events=np.concatenate(event_parts), contact_initial=engaged0,
        dt=dt, status=status, message=message, t_fall=t_fall, final=st, wall_s=wall,
        engine=engine.name, record_dt=record_dt,
        steps=_step_counts(runner, done, st.t - t_start), scheme=scheme_words(engine))


def scheme_words(engine: Engine) -> dict:
    """The engine's scheme as metrics.json keeps it: ``mode`` (None for the reference
    engine), ``integrator`` (MuJoCo native's own; the paper's schemes are RK4) and
    ``contact``."""
    mode = getattr(engine, "mode", None)
    return {"mode": mode,
            "integrator": getattr(engine, "integrator", "rk4") if mode == "native" else "rk4",
            "contact": getattr(engine, "contact", "paper")}


def _step_counts(runner: Runner, done: int, sim_s: float) -> dict:
    """:attr:`SimResult.steps` of a run over ``sim_s`` simulated seconds, ``done`` steps of
    ``dt`` on the run's grid, on ``runner``."""
    s, m = runner.scratch, runner.model
    taken = int(s.ad_stats[adaptive.AD_ACCEPTED]) if m.num.adaptive else done
    return {"step": "adaptive" if m.num.adaptive else "fixed", "taken": taken,
            "rejected": int(s.ad_stats[adaptive.AD_REJECTED]),
            "mean_s": sim_s / taken if taken else None, "located": int(s.stats[0])}


def _series(rows: np.ndarray, rows_c: np.ndarray, rows_dc: np.ndarray,
            neural: bool) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The time series of records (copies): the :class:`SimResult` fields (t, q, qd, c,
    F_g, T_p, T_a), and the controller intermediates (``extra``; none unless
    ``neural``)."""
    R = loop.RECORD
    main = {name: rows_c.copy() if name == "c" else R.read(rows, name)
            for name in ("t", "q", "qd", "c", "F_g", "T_p", "T_a")}
    return main, (_extras(rows, rows_c, rows_dc) if neural else {})


@contextmanager
def _ctrl_c():
    """A flag set by Ctrl-C (SIGINT) for the duration, instead of KeyboardInterrupt, so
    that a run stops cleanly between chunks and keeps its records (main thread only;
    elsewhere Ctrl-C is left as it is)."""
    flag = [False]
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        flag[0] = True

    old = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, old)


def concatenate(parts: list[SimResult], t0: float | None = None) -> SimResult:
    """One record of runs that continue each other (each started from the previous one's
    ``final``, e.g. before and after a change of the body): records joined without the
    repeated sample at each seam, events joined; status, message, fall and end state of
    the last part; wall time summed. ``t0``: the first record's time, for parts whose
    records went to a ``sink`` (they hold none; the sink drops the repeated ones)."""
    if not parts:
        raise ValueError("nothing to concatenate")
    first, last = parts[0], parts[-1]
    for a, b in zip(parts, parts[1:]):
        if len(b.t) and abs(b.t[0] - a.final.t) > 1e-9 or b.dt != a.dt:
            raise ValueError(f"a run starting at t = {b.t[0]:g} s does not continue one that "
                             f"ended at {a.final.t:g} s")
    drop = [0] + [1 if len(a.t) and abs(b.t[0] - a.t[-1]) < 1e-12 else 0
                  for a, b in zip(parts, parts[1:])]
    cat = lambda get: np.concatenate([get(r)[d:] for r, d in zip(parts, drop)])  # noqa: E731
    extra = {k: cat(lambda r, k=k: r.extra[k]) for k in first.extra}
    return SimResult(
        t=cat(lambda r: r.t), q=cat(lambda r: r.q), qd=cat(lambda r: r.qd),
        c=cat(lambda r: r.c), F_g=cat(lambda r: r.F_g), T_p=cat(lambda r: r.T_p),
        T_a=cat(lambda r: r.T_a), extra=extra,
        contact_events=np.concatenate([r.contact_events for r in parts]),
        contact_initial=first.contact_initial, dt=first.dt, status=last.status,
        message=(f"ran {last.final.t - (first.t[0] if t0 is None else t0):g} s"
                 if last.status == "completed"
                 else last.message), t_fall=last.t_fall, final=last.final,
        wall_s=float(sum(r.wall_s for r in parts)), engine=last.engine,
        record_dt=first.record_dt, steps=_joined_steps([r.steps for r in parts]),
        scheme=last.scheme)


def _joined_steps(parts: list[dict]) -> dict:
    """The step counts of runs that continue each other (:func:`concatenate`)."""
    if not parts or not all(parts):
        return {}
    taken = sum(p["taken"] for p in parts)
    sim_s = sum(p["taken"] * p["mean_s"] for p in parts if p["mean_s"] is not None)
    kinds = {p["step"] for p in parts}
    return {"step": kinds.pop() if len(kinds) == 1 else "mixed", "taken": taken,
            "rejected": sum(p["rejected"] for p in parts),
            "mean_s": sim_s / taken if taken else None,
            "located": sum(p["located"] for p in parts)}


def _extras(rows: np.ndarray, c: np.ndarray, dc: np.ndarray) -> dict[str, np.ndarray]:
    """The controller intermediates of the records (:class:`ControllerRecord` fields)."""
    R = loop.RECORD
    return record_fields(c, dc, *(R.view(rows, name) for name in (
        "Q", "S", "angle", "contact", "s_g", "T_mr", "T_mi", "T_m", "T_a")))._asdict()


def save_state(path: str | os.PathLike, st: SimState) -> None:
    """Save the complete state of a run (body, controller, latches, time) to ``.npz``."""
    save_npz(path, st.to_arrays())


def load_state(path: str | os.PathLike) -> SimState:
    """Load a state written by :func:`save_state`."""
    with np.load(path) as a:
        return SimState.from_arrays(a)


def read_state(path: str | os.PathLike, n_state: int, what: str = "--resume") -> SimState:
    """:func:`load_state` of a file a user named (``what`` says where), checked: a
    missing, damaged or foreign file, or one with another number of controller states
    than ``n_state``, is a :class:`~taga_mj.errors.ConfigError` naming it."""
    if not os.path.isfile(path):
        why = "is a folder" if os.path.isdir(path) else "does not exist"
        raise ConfigError(f"{what}: {path} {why} (give DIR/state.npz of a run)")
    try:
        st = load_state(path)
    except (KeyError, ValueError, OSError, EOFError, zipfile.BadZipFile) as e:
        raise ConfigError(f"{what}: {path} is not a taga-mj state file ({e})") from None
    if st.c.shape != (n_state,):
        raise ConfigError(f"{what}: {path} holds {st.c.shape[0]} controller states; the "
                          f"controller has {n_state}")
    i = st.changes[:, 0]
    if not (np.all(i == np.round(i)) and np.all((i >= 0) & (i < N_PACKED))
            and np.all(np.isfinite(st.changes[:, 1]))):
        raise ConfigError(f"{what}: {path}: its parameter changes are not rows (index "
                          f"0..{N_PACKED - 1}, finite value); damaged?")
    return st


def settled_state(engine: Engine, controller: Controller, settle: float,
                  what: str = "the configuration") -> SimState:
    """The end state of ``settle`` s walked from list K (on or near the limit cycle):
    the start the analyses perturb. RuntimeError when the walk falls."""
    res = simulate(engine, controller, settle)
    if not res.success:
        raise RuntimeError(f"{what} does not walk {settle:g} s from list K: {res.message}")
    return res.final
