"""``taga-mj bench``: each closed loop against bare ``mj_step`` of the same model, in one run.

Measured, never asserted. In one process pinned to one core: the configuration
walking from list K for ``duration`` simulated seconds with full recording on
each scheme (MuJoCo native implicitfast and RK4, MuJoCo coupled, reference), and
``mujoco.mj_step(m, d, nstep=N)`` of the same compiled model (the same disable
flags) with each integrator, every timing the median of ``repeats`` runs. The
ratios (closed loop over bare stepping with the same integrator; RK4 for coupled
and the reference), each taken within one repeat (bare and loops timed in turn),
then the median over the repeats, are what to compare across machines; absolute
times are of this machine at this moment only.

Also: where a step's time goes, each part of the default's loop timed alone
(:mod:`taga_mj.bench_parts`); the same native implicitfast loop uncompiled (``NUMBA_DISABLE_JIT=1``, in a
child process, over 1 s) for the record, and the compile time of every kernel
(a child process with an empty numba cache).
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Any

import mujoco
import numba
import numpy as np

from . import bench_parts
from .mjlib import mujoco_timers as _mujoco_timers
from .config.load import load_config
from .model.neural.controller import NeuralController
from .model.torques import ZeroTorques
from .sim.engines.factory import Scheme
from .sim.simulate import simulate

#: Thread-pool sizes set to 1 for the benchmark (numpy's BLAS must not spin beside it).
ONE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

#: (name, scheme) of the closed loops, and the integrator of their bare baseline.
SCHEMES: tuple[tuple[str, Scheme, str], ...] = (
    ("native_implicitfast", Scheme(mode="native", integrator="implicitfast"), "implicitfast"),
    ("native_rk4", Scheme(mode="native"), "rk4"),
    ("coupled", Scheme(mode="coupled"), "rk4"),
    ("reference", Scheme(engine="reference"), "rk4"),
)
#: Numerical variants of each paper-contact loop (name suffix, switching, rk and step of
#: the scheme, the loops): held switching (no suffix) and located on every scheme,
#: Runge-Kutta-Gill on the paper's schemes, and the paper's schemes on the error-controlled
#: step (located). ``coupled_located`` is the default scheme; ``native_rk4`` (held) is
#: the row every loop is also compared with (:data:`NATIVE_HELD`).
VARIANTS: tuple[tuple[str, str, str | None, str | None, tuple[str, ...]], ...] = (
    ("", "held", None, None, ("native_implicitfast", "native_rk4", "coupled", "reference")),
    ("_located", "located", None, None,
     ("native_implicitfast", "native_rk4", "coupled", "reference")),
    ("_gill", "held", "gill", None, ("coupled", "reference")),
    ("_gill_located", "located", "gill", None, ("coupled", "reference")),
    ("_adaptive", "located", None, "adaptive", ("coupled", "reference")),
)
#: The row of a MuJoCo-contact bench (``--contact mujoco``) that times the same
#: configuration's default scheme on eq. 11's contact, in the same run.
EQ11_ROW = "coupled_located_eq11"
#: The name suffix of a loop on the error-controlled step (``sim.step = "adaptive"``, at
#: the configuration's tolerances): a loop of its own to compile.
ADAPTIVE_SUFFIX = "_adaptive"
#: The row against which every loop's cost is also given (on the same configuration):
#: MuJoCo's own RK4 step with the neural controller beside it and the switches held.
NATIVE_HELD = "native_rk4"
#: The q6-tuned configuration on native RK4 with held switches, scheme and configuration:
#: the cheapest walking loop of the project. With ``config="default"`` it is timed in every
#: repeat too, and ``default_over_q6_native_held`` is the default (``coupled_located`` of
#: the default configuration) over it, within each repeat.
Q6_NATIVE_HELD_RUN = ("q6_native_held", "q6-tuned", Scheme(mode="native", switching="held"))


def pin_to_one_core() -> int | None:
    """Pin this process to one CPU (the first it may use); returns it, or None where the
    platform has no affinity call."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return cpu


class _Bare:
    """Bare ``mj_step(m, d, nstep=n)`` on the engine's own model (paper-mode flags),
    from list K's pose."""

    def __init__(self, cfg, integrator: str, contact: str = "paper"):
        self.eng = Scheme(mode="native", integrator=integrator,
                          contact=contact, switching="held").make_engine(cfg)
        self.st = self.eng.initial(ZeroTorques())

    def us_per_step(self, n_steps: int) -> float:
        m = self.eng.model
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:] = self.eng.coords.from_inertial(self.st.q, self.st.qd)
        mujoco.mj_forward(m, d)
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=n_steps)
        return 1e6 * (time.perf_counter() - t0) / n_steps


class _Loop:
    """The closed loop of ``cfg`` on ``scheme`` (with its switching and rk) walking from
    list K with full recording (every record_dt, the controller's intermediates, contact
    events)."""

    def __init__(self, cfg, scheme: Scheme):
        cfg = scheme.configure(cfg)
        self.cfg, self.eng, self.simulate = cfg, scheme.make_engine(cfg), simulate
        self.ctl = NeuralController
        simulate(self.eng, NeuralController(cfg), 0.01)          # compiled (or loaded) here

    def us_per_step(self, duration: float) -> tuple[float, str]:
        res = self.simulate(self.eng, self.ctl(self.cfg), duration,
                            record_dt=self.cfg.sim.record_dt)
        n = int(round(duration / self.eng.dt))
        return 1e6 * res.wall_s / n, ("walked" if res.success else res.message)


def loop_us_per_step(cfg, scheme: Scheme, duration: float, repeats: int) -> dict[str, Any]:
    """Median us per step of the closed loop over ``repeats`` runs of ``duration`` s."""
    lp = _Loop(cfg, scheme)
    runs = [lp.us_per_step(duration) for _ in range(repeats)]
    return {"us_per_step": statistics.median(u for u, _ in runs), "status": runs[-1][1]}


def _child(code: str, env_extra: dict[str, str], timeout: float = 1800.0) -> dict:
    env = dict(os.environ, **env_extra)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=timeout)
    if out.returncode != 0:
        raise RuntimeError(f"bench child failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


_UNCOMPILED = """
import json, sys
from taga_mj.bench import pin_to_one_core, loop_us_per_step
from taga_mj.config.load import load_config
from taga_mj.sim.engines.factory import Scheme
pin_to_one_core()
cfg = load_config({config!r})
r = loop_us_per_step(cfg, Scheme(mode="native", integrator="implicitfast"), {duration!r}, 1)
print(json.dumps(r))
"""

_COMPILE = """
import json, resource, time
t0 = time.perf_counter()
from taga_mj.config.load import load_config
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.simulate import simulate
cfg = load_config({config!r})
t1 = time.perf_counter()
by = {{}}
peak = {{}}
for name, record in {schemes!r}:
    t = time.perf_counter()
    simulate(Scheme.from_dict(record).make_engine(cfg), NeuralController(cfg), 0.01)
    by[name] = time.perf_counter() - t
    peak[name] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({{"import_s": t1 - t0, "first_runs_s": time.perf_counter() - t1,
                  "first_run_s_by_scheme": by, "peak_rss_mb_after": peak}}))
"""

#: The order of the compile child's first runs: the default's scheme first (its time is
#: a first walk's compile), then the others (each compiled when first used).
COMPILE_ORDER = ("coupled", "reference", "native_implicitfast", "native_rk4", "coupled_adaptive",
                 "reference_adaptive")


def compile_seconds(config: str, cached: bool) -> dict[str, Any]:
    """Wall time of the first 10 ms run of each scheme in turn (:data:`COMPILE_ORDER`) in a
    fresh process, and the process's peak resident memory after each: with an empty numba
    cache (``cached=False``: the compile time) or with the package's cache."""
    by_name = {name: s for name, s, _ in SCHEMES}
    for name in ("coupled", "reference"):
        by_name[name + ADAPTIVE_SUFFIX] = dataclasses.replace(by_name[name], step="adaptive")
    code = _COMPILE.format(config=config,
                           schemes=[(n, by_name[n].as_dict()) for n in COMPILE_ORDER])
    if cached:
        return _child(code, {})
    with tempfile.TemporaryDirectory(prefix="taga-mj-numba-") as tmp:
        return _child(code, {"NUMBA_CACHE_DIR": tmp})


def _compile_key(scheme: Scheme) -> str:
    """The :data:`COMPILE_ORDER` name whose first run compiled ``scheme``'s loop: one
    loop per scheme, so both native integrators share the first native run's."""
    tail = ADAPTIVE_SUFFIX if scheme.step == "adaptive" else ""
    if scheme.engine == "reference":
        return "reference" + tail
    return "coupled" + tail if scheme.mode == "coupled" else "native_implicitfast"


def table(schemes: dict[str, Any]) -> list[str]:
    """The bench's one table, a line a row: us per simulated 0.25 ms step, the ratio to
    bare RK4 and to bare implicitfast ``mj_step`` (medians of the within-repeat ratios),
    the real-time factor, the compile seconds and peak resident memory of the row's
    scheme (its first run in the compile child; '-' when not measured), the ratio to
    native RK4 held of the same configuration, and whether it walked."""
    head = (f"{'loop':28s} {'us/step':>8s} {'x RK4':>6s} {'x impl':>6s} {'x real':>7s} "
            f"{'compile s':>9s} {'peak MB':>8s} {'x ' + NATIVE_HELD:>13s}  status")
    out = [head, "-" * len(head)]
    for name, r in schemes.items():
        c, m = r.get("compile_s"), r.get("compile_peak_rss_mb")
        p = r.get("over_native_held")
        out.append(f"{name:28s} {r['us_per_step']:8.2f} {r['over_bare_rk4']:6.2f} "
                   f"{r['over_bare_implicitfast']:6.2f} {r['realtime_factor']:7.1f} "
                   f"{'-' if c is None else f'{c:.1f}':>9s} "
                   f"{'-' if m is None else f'{m:.0f}':>8s} "
                   f"{'-' if p is None else f'{p:.2f}':>13s}  {r['status']}")
    return out


def run_parts(config: str = "default", repeats: int = 3, calls: int = 20000,
              say=print) -> dict[str, Any]:
    """Only where a step's time goes (:mod:`taga_mj.bench_parts`), pinned to one core,
    against bare RK4 ``mj_step`` of the same model; returns the FILE.json content."""
    cpu = pin_to_one_core()
    cfg = load_config(config)
    bare = _Bare(cfg, "rk4")
    out = {"config": config, "repeats": repeats, "cpu_pinned": cpu,
           "parts": bench_parts.parts(config, n=calls, repeats=repeats,
                                         bare=bare.us_per_step)}
    for line in bench_parts.table(out["parts"]):
        say(line)
    return out


def _timed(name: str, suffix: str, contact: str, variants: bool) -> bool:
    """Whether the bench times the loop ``name`` + ``suffix`` on ``contact``: every loop
    and (``variants``) its variants on eq. 11's contact; on MuJoCo's own, the native
    loops held and the coupled one held and located (the reference engine has eq. 11
    only, and mj_step cannot be split at a crossing)."""
    if contact == "paper":
        return not suffix or variants
    return (name.startswith("native") and not suffix) or (
        name == "coupled" and suffix in ("", "_located"))


def run(config: str = "default", duration: float = 10.0, repeats: int = 3,
        uncompiled_s: float = 1.0, measure_compile: bool = True,
        say=print, contact: str = "paper", variants: bool = True,
        mujoco_timers: bool = False, parts_calls: int = 20000) -> dict[str, Any]:
    """The benchmark (see the module docstring); returns the FILE.json content.

    ``contact="mujoco"``: the MJCF's own contact and limits (MuJoCo native, held, and
    the coupled scheme, held and located; the bare baseline steps the same model with
    contact and limits on); the top-level ratio keys of the reference engine are then
    absent.
    ``variants``: also each loop with located switching and the paper's schemes with
    Runge-Kutta-Gill (:data:`VARIANTS`). ``mujoco_timers``: MuJoCo's profiling timers on
    for the loops and bare stepping alike (:func:`taga_mj.mjlib.mujoco_timers`; off, the
    default of taga-mj's engines); bare RK4 stepping is also timed in each repeat with the
    other setting, for the timers' own cost. ``parts_calls``: calls of each part of
    :mod:`taga_mj.bench_parts` per repeat (0: not timed)."""
    if duration < 10.0 or repeats < 3:
        say(f"taga-mj bench: note: duration {duration:g} s / {repeats} repeats is below the "
            "issue's 10 s x 3 (a quick look only)")
    cpu = pin_to_one_core()
    cfg = load_config(config)
    _mujoco_timers(mujoco_timers)
    out: dict[str, Any] = {"config": config, "duration_s": duration, "repeats": repeats,
                           "dt": cfg.sim.dt, "record_dt": cfg.sim.record_dt, "contact": contact,
                           "mujoco_timers": mujoco_timers}
    # (name, scheme, bare integrator, configuration) of every loop timed
    schemes_run = [(name + suffix, dataclasses.replace(
                        scheme, switching=switching, rk=rk, step=step,
                        **({"contact": contact} if scheme.engine == "mujoco" else {})),
                    integ, config) for name, scheme, integ in SCHEMES
                   for suffix, switching, rk, step, which in VARIANTS
                   if name in which and _timed(name, suffix, contact, variants)]
    if contact != "paper":
        # the same configuration's default scheme on eq. 11's contact, beside (its
        # over_bare is against bare stepping with MuJoCo's contact on)
        schemes_run.append((EQ11_ROW, Scheme(mode="coupled", switching="located"), "rk4",
                            config))
    q6_name, q6_config, q6_scheme = Q6_NATIVE_HELD_RUN
    with_q6 = (config == "default" and contact == "paper"
                  and any(r[0] == "coupled_located" for r in schemes_run))
    if with_q6:
        schemes_run.append((q6_name, q6_scheme, "rk4", q6_config))
    if measure_compile and contact == "paper":
        say("compiling every kernel in a fresh process with an empty cache ...")
        cold = compile_seconds(config, cached=False)
        warm = compile_seconds(config, cached=True)
        out["compile_s"] = cold["first_runs_s"]
        out["compile_s_by_scheme"] = cold["first_run_s_by_scheme"]
        out["compile_peak_rss_mb"] = cold["peak_rss_mb_after"]
        out["cached_first_run_s"] = warm["first_runs_s"]
        first = COMPILE_ORDER[0]
        say(f"  compile {cold['first_runs_s']:.1f} s in all; the first walk ({first}) "
            f"{cold['first_run_s_by_scheme'][first]:.1f} s, peak resident "
            f"{cold['peak_rss_mb_after'][first]:.0f} MB; with the cache "
            f"{warm['first_runs_s']:.2f} s")
        for name in COMPILE_ORDER[1:]:
            say(f"    then {name}: {cold['first_run_s_by_scheme'][name]:.1f} s, peak "
                f"{cold['peak_rss_mb_after'][name]:.0f} MB")
    n = int(round(duration / cfg.sim.dt))
    # Interleaved: each repeat times bare stepping with both integrators and then every
    # loop, so that a change of the machine's load between repeats hits both sides of a
    # ratio; each ratio is taken within its repeat, then the median over the repeats.
    bares = {integ: _Bare(cfg, integ, contact) for integ in ("implicitfast", "rk4")}
    loops = {name: _Loop(load_config(cname), scheme) for name, scheme, _, cname in schemes_run}
    t_bare: dict[str, list[float]] = {k: [] for k in bares}
    t_bare_other: list[float] = []        # bare RK4 with the timers the other way
    t_loop: dict[str, list[float]] = {k: [] for k in loops}
    over_native: dict[str, list[float]] = {k: [] for k in loops}
    status: dict[str, str] = {}
    # each loop over each bare integrator, within each repeat (its own integrator's: the
    # ratio the row is compared by)
    ratio: dict[str, dict[str, list[float]]] = {k: {i: [] for i in bares} for k in loops}
    for rep in range(repeats):
        for integ, b in bares.items():
            t_bare[integ].append(b.us_per_step(n))
        _mujoco_timers(not mujoco_timers)
        t_bare_other.append(bares["rk4"].us_per_step(n))
        _mujoco_timers(mujoco_timers)
        for name, _, integ, _ in schemes_run:
            us, status[name] = loops[name].us_per_step(duration)
            t_loop[name].append(us)
            for i in bares:
                ratio[name][i].append(us / t_bare[i][-1])
        if NATIVE_HELD in t_loop:
            for name in loops:
                over_native[name].append(t_loop[name][-1] / t_loop[NATIVE_HELD][-1])
        say(f"repeat {rep + 1}/{repeats}: " + ", ".join(
            f"{k} {ratio[k][integ][-1]:.2f}x" for k, _, integ, _ in schemes_run))
    bare = {k: statistics.median(v) for k, v in t_bare.items()}
    out["bare_us_per_step"] = bare
    out["bare_us_per_step_repeats"] = t_bare
    for integ in bare:
        say(f"bare mj_step {integ:13s} {bare[integ]:7.2f} us/step")
    other = "on" if not mujoco_timers else "off"
    out["bare_rk4_other_timers"] = {"mujoco_timers": not mujoco_timers,
                                    "us_per_step": statistics.median(t_bare_other),
                                    "repeats_us_per_step": t_bare_other}
    say(f"bare mj_step rk4, MuJoCo's timers {other}: "
        f"{out['bare_rk4_other_timers']['us_per_step']:7.2f} us/step")
    schemes: dict[str, Any] = {}
    for name, scheme, integ, cname in schemes_run:
        us = statistics.median(t_loop[name])
        r = {"us_per_step": us, "realtime_factor": cfg.sim.dt / (us * 1e-6),
             "over_bare": statistics.median(ratio[name][integ]), "bare_integrator": integ,
             "steps": n, "status": status[name], "repeats_us_per_step": t_loop[name],
             "repeats_over_bare": ratio[name][integ], "sets": list(scheme.sets()),
             "config": cname, **scheme.as_dict()}
        for i in bares:                          # the row against each bare integrator
            r[f"over_bare_{i}"] = statistics.median(ratio[name][i])
        if "compile_s_by_scheme" in out:         # its scheme's first compile
            key = _compile_key(scheme)
            r["compile_s"] = out["compile_s_by_scheme"].get(key)
            r["compile_peak_rss_mb"] = out["compile_peak_rss_mb"].get(key)
        if over_native[name]:
            r["over_native_held"] = statistics.median(over_native[name])
        schemes[name] = r
    if with_q6:                 # beside the schemes, not one of them
        out["q6_native_held"] = schemes.pop(q6_name)
    out["schemes"] = schemes
    for line in table(schemes):
        say(line)
    if uncompiled_s > 0 and contact == "paper":
        say(f"the native implicitfast loop uncompiled (NUMBA_DISABLE_JIT=1), {uncompiled_s:g} s ...")
        u = _child(_UNCOMPILED.format(config=config, duration=uncompiled_s),
                   {"NUMBA_DISABLE_JIT": "1"})
        out["uncompiled_native_us_per_step"] = u["us_per_step"]
        out["uncompiled_native_over_bare_ratio"] = u["us_per_step"] / bare["implicitfast"]
        say(f"  {u['us_per_step']:.1f} us/step, {out['uncompiled_native_over_bare_ratio']:.0f}x bare")
    if parts_calls > 0 and contact == "paper":
        say("where a step's time goes (each part alone, compiled as in the loop) ...")
        out["parts"] = bench_parts.parts(config, n=parts_calls, repeats=repeats,
                                         bare=bares["rk4"].us_per_step)
        for line in bench_parts.table(out["parts"]):
            say(line)
    s = schemes
    out.update(
        native_realtime_factor=s["native_implicitfast"]["realtime_factor"],
        native_over_bare_ratio=s["native_implicitfast"]["over_bare"],
        native_rk4_over_bare_ratio=s["native_rk4"]["over_bare"])
    if with_q6:
        per_rep = [a / b for a, b in zip(t_loop["coupled_located"], t_loop[q6_name])]
        out["default_over_q6_native_held"] = statistics.median(per_rep)
        out["default_over_q6_native_held_repeats"] = per_rep
        say(f"{q6_config} on native RK4, held: "
            f"{out['q6_native_held']['us_per_step']:7.2f} us/step; the default "
            f"(coupled, located) {out['default_over_q6_native_held']:.2f}x it")
    elif "coupled_located" in s:
        out.update(default_over_native_held=s["coupled_located"].get(
            "over_native_held"))
    for name in ("coupled", "reference"):
        if name in s:
            out.update({f"{name}_realtime_factor": s[name]["realtime_factor"],
                        f"{name}_over_bare_ratio": s[name]["over_bare"]})
    out["machine"] = {"platform": platform.platform(), "processor": platform.processor(),
                      "threads_env": {v: os.environ.get(v) for v in ONE_THREAD},
                      "python": platform.python_version(), "cpu_pinned": cpu,
                      "cpus": os.cpu_count(), "mujoco": mujoco.__version__,
                      "numba": numba.__version__, "numpy": np.__version__,
                      "load_avg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}
    return out
