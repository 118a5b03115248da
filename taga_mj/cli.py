"""The ``taga-mj`` command line.

Every command takes ``--config NAME|FILE`` and ``--set group.name=value``; a bad
value is refused with a message naming the key (exit status 2), before anything
is written.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import json
import math
import os
import sys
from pathlib import Path

from . import bench
from .analysis import crossval
from .analysis.run import RunWriter, load_run
from .config.load import config_of_run, load_config, named_configs, parse_set
from .config.params import GROUPS, RK_METHODS, STEPS, SWITCHING
from .errors import ConfigError
from .files import output_dir, save_json, writable_dir, writable_file
from .media import figures, render, report, viewer
from .model.neural.controller import NeuralController
from .model.torques import ZeroTorques
from .sim.engines.factory import Scheme
from .sim.simulate import check_record_size, read_state, simulate
from .studies import contacts, initiation, stopping, sweep, tune
from .studies import experiment as E
from .studies.sweep import EXIT_INTERRUPTED

DEFAULT_CONFIG = "default"


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", default=None, metavar="NAME|FILE",
                   help=f"named configuration ({', '.join(named_configs())}) or a TOML file "
                        f"of overrides (default: {DEFAULT_CONFIG})")
    p.add_argument("--set", action="append", default=[], metavar="GROUP.NAME=VALUE",
                   help=f"override one value (repeatable); groups: {', '.join(GROUPS)}")


def _add_engine_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", choices=("mujoco", "reference"), default="mujoco",
                   help="mujoco (default) or the reference Newton-Euler engine")
    p.add_argument("--mode", choices=("native", "coupled"), default=None,
                   help="MuJoCo integration scheme: coupled (the default: one RK4 over body "
                        "and controller, every force at every stage) or native (mj_step; "
                        "the default with --integrator implicitfast or --contact mujoco)")
    p.add_argument("--integrator", choices=("rk4", "implicitfast"), default="rk4",
                   help="mj_step integrator in native mode (default rk4)")
    p.add_argument("--switching", choices=SWITCHING, default=None,
                   help="sim.switching: switches sampled at step boundaries (held) or located "
                        "inside the step (located); default: the configuration's")
    p.add_argument("--rk", choices=RK_METHODS, default=None,
                   help="sim.rk of --mode coupled and --engine reference: classic RK4 or "
                        "Runge-Kutta-Gill (gill); default: the configuration's")
    p.add_argument("--step", choices=STEPS, default=None,
                   help="sim.step: the paper's fixed step (fixed) or an error-controlled one "
                        "(adaptive: sim.rtol, sim.atol, sim.h_max; --mode coupled or --engine "
                        "reference); default: the configuration's")
    p.add_argument("--contact", choices=("paper", "mujoco"), default="paper",
                   help="paper: eq. 11 and eq. 12 as applied forces (default); mujoco: the "
                        "MJCF's own soft contact, joint limits and damping (MuJoCo only)")
    p.add_argument("--controller", choices=("neural", "passive"), default="neural",
                   help="neural: the paper's controller; passive: no active torques")


def _add_analysis_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--run", required=True, metavar="DIR", help="a directory written by walk")
    p.add_argument("--coarse", action="store_true",
                   help="use the 5 ms records only (no re-simulation of steady cycles at 0.25 ms)")


def _scheme(args) -> Scheme:
    """The scheme of ``--engine --mode --integrator --contact --switching --rk --step``
    (each left out: its default); an option that means nothing for the others is refused
    naming the options."""
    given = {k: getattr(args, k, None) for k in ("engine", "mode", "integrator", "contact",
                                                  "switching", "rk", "step")}
    return Scheme(**{k: v for k, v in given.items() if v is not None}, where="--")


def _config(args, scheme: Scheme | None = None):
    """``--config`` with ``--set``, then the scheme's ``--switching``, ``--rk`` and
    ``--step`` (sugar for ``--set sim.switching=...``)."""
    scheme = _scheme(args) if scheme is None else scheme
    return load_config(args.config, [*args.set, *scheme.sets()], default=DEFAULT_CONFIG)


def _make_engine(scheme: Scheme, cfg):
    try:
        return scheme.make_engine(cfg)
    except ValueError as e:     # an impossible combination: say which, before any output
        raise ConfigError(f"--engine {scheme.engine} --mode {scheme.mode} --contact "
                          f"{scheme.contact}: {e}") from None


def _make_controller(args, cfg):
    if args.controller == "passive":
        return ZeroTorques()
    return NeuralController(cfg)


def _resume_state(args, controller, cfg):
    """The state of ``--resume FILE`` (None without it), checked against the controller;
    when the run that wrote it (its folder's metrics.json) had another configuration than
    ``cfg``, stderr says which the run continues with and what differs."""
    if not args.resume:
        return None
    st = read_state(args.resume, controller.n_state)
    note = resumed_under(Path(args.resume).parent / "metrics.json", cfg)
    if note:
        print(f"taga-mj {args.command}: --resume: {note}", file=sys.stderr)
    return st


def resumed_under(metrics_path: Path, cfg) -> str | None:
    """What a state written with the run of ``metrics_path`` continues with under
    ``cfg``, when the two configurations differ (None when they are the same or the run's
    configuration cannot be read: :func:`taga_mj.config.load.config_of_run`)."""
    try:
        then = config_of_run(json.loads(metrics_path.read_text()))
    except (OSError, ValueError, ConfigError):
        return None
    old, now = then.to_dict(), cfg.to_dict()
    diffs = [f"{g}.{k} {old[g][k]!r} -> {v!r}" for g in GROUPS for k, v in now[g].items()
             if old[g][k] != v]
    if not diffs and then.name == cfg.name:
        return None
    shown = ", ".join(diffs[:6]) + (f", and {len(diffs) - 6} more" if len(diffs) > 6 else "")
    return (f"the state was written under configuration {then.name!r}; the run "
            f"continues under {cfg.name!r}" + (f" ({len(diffs)} values differ: {shown})"
                                              if diffs else " (the same values)"))


#: Experiments that are analyses (many runs, a table or map), by name -> module with
#: ``main(out: Path, *, jobs) -> int``; a main that also takes ``resume``, ``dask`` or
#: ``sets`` (the --set overrides, applied to every run) is given them.
ANALYSES = {"robustness": "studies.robustness", "push-map": "studies.pushmap",
            "floquet": "analysis.floquet", "curves": "studies.curves",
            "readings": "studies.readings", "transcriptions": "studies.transcriptions",
            "convergence": "studies.convergence", "scorecard": "studies.scorecard",
            "standing": "studies.standing"}


def cmd_experiment(args) -> int:
    if args.check:
        if args.experiment in ANALYSES:
            raise ConfigError(f"--check: {args.experiment} is an analysis; --check reads "
                              "experiment files")
        exp = E.load(args.experiment)       # every key, the [set] and the terrain checked
        if args.set:
            dataclasses.replace(exp, sets={**exp.sets, **dict(map(parse_set, args.set))}
                                ).configuration()
        print(f"{args.experiment}: valid")      # a [sweep] table is checked by load too
        return 0
    if args.experiment in ANALYSES:
        mod = importlib.import_module(f".{ANALYSES[args.experiment]}", __package__)
        takes = inspect.signature(mod.main).parameters
        if args.set and "sets" not in takes:
            raise ConfigError(f"--set: the {args.experiment} analysis runs the default "
                              "configuration; it takes no overrides")
        for flag, name in (("--resume", "resume"), ("--dask", "dask"), ("--config", "config")):
            if getattr(args, name) and name not in takes:
                raise ConfigError(f"{flag}: the {args.experiment} analysis does not take it")
        if args.set:
            load_config("paper", args.set)   # a bad --set is refused before anything runs
        if args.config:
            load_config(args.config)         # a bad name is refused before anything runs
        out = writable_dir(args.out if args.out else f"renders/experiments/{args.experiment}")
        given = {"jobs": args.jobs, "resume": args.resume, "dask": args.dask,
                 "sets": tuple(args.set), "config": args.config}
        kw = {k: v for k, v in given.items() if k in takes and (k != "config" or v)}
        return mod.main(out, **kw)
    if args.config:
        raise ConfigError("--config: an experiment file names its configuration (config = "
                          "...); --config is for the analyses push-map, robustness, floquet")
    exp = E.load(args.experiment)
    if exp.sweep:
        if args.set:
            raise ConfigError("--set: give the values in the experiment's [set] or [sweep]")
        out = writable_dir(args.out if args.out else f"renders/experiments/{exp.name}")
        try:
            s = E.run_sweep(exp, args.experiment, out, jobs=args.jobs, dask=args.dask,
                            resume=args.resume)
        except KeyboardInterrupt:
            return EXIT_INTERRUPTED
        print(f"wrote {out / 'summary.csv'}, {out / 'summary.json'}")
        return 0
    if args.dask or args.resume:
        raise ConfigError("--dask and --resume apply to an experiment with a [sweep] table")
    if args.set:
        exp = dataclasses.replace(exp, sets={**exp.sets, **dict(map(parse_set, args.set))})
        exp.configuration()                  # a bad --set is refused before anything runs
    # the runs go to disk as they go (flat memory); a refusal or an interruption leaves
    # no file of them, nor the folder made for them
    with output_dir(args.out if args.out else f"renders/experiments/{exp.name}") as out:
        print(f"taga-mj experiment {exp.name}: {exp.description}", file=sys.stderr)
        res = E.run(exp, progress=True, out=out)
    paths = res.written
    s = res.summary
    u = s["unperturbed"]
    print(f"unperturbed: {u['status']}: {u['message']}; cycle {u['cycle_period_s']}")
    p = s.get("perturbed")
    if p is not None:
        line = f"perturbed: {p['status']}: {p['message']}"
        if p["status"] == "walking":
            line += (f"; recovered {p['recovered']} (strides {p['strides_to_recover']}), "
                     f"settled {p['settled']} (strides {p['strides_to_settle']}), final cycle "
                     f"{p['final_period_s']:.4f} s")
            if p["final_period_change"] is not None and math.isfinite(p["final_period_change"]):
                line += f" ({p['final_period_change']:+.2%})"
            if "locked" in p:
                line += f"; locked to the {p['input_period_s']:g} s input: {p['locked']}"
        print(line)
    if "initiation" in s:
        print(initiation.describe(s["initiation"]))
    if "stop" in s:
        print(stopping.describe(s["stop"]))
    print(f"wrote {', '.join(str(q) for q in paths)}")
    return 0


def cmd_walk(args) -> int:
    scheme = _scheme(args)
    cfg = _config(args, scheme)
    if not (args.duration > 0 and math.isfinite(args.duration)):
        raise ConfigError(f"--duration: {args.duration:g} must be a finite number > 0 s")
    engine = _make_engine(scheme, cfg)
    controller = _make_controller(args, cfg)
    state = _resume_state(args, controller, cfg)
    check_record_size(args.duration, cfg.sim.record_dt, int(getattr(controller, "n_state", 0)),
                      memory=False, disk=args.out)
    # after every check, so that nothing is made for a refusal; the records go to disk as
    # the run goes (flat memory), and a failed write leaves nothing behind
    mujoco = scheme.engine == "mujoco"
    with output_dir(args.out) as out, RunWriter(out) as run:
        print(f"taga-mj walk: config '{cfg.name}', engine {engine.name}"
              + (f" ({scheme.mode}, {scheme.integrator}, contact {scheme.contact})"
                 if mujoco else "")
              + f", controller {args.controller}, {args.duration:g} s "
              + (f"at dt = {cfg.sim.dt * 1e3:g} ms" if cfg.sim.step == "fixed" else
                 f"on the adaptive step (rtol {cfg.sim.rtol:g}, atol {cfg.sim.atol:g}, "
                 f"h_max {cfg.sim.h_max * 1e3:g} ms)")
              + f", switching {cfg.sim.switching}"
              + (f", {cfg.sim.rk} RK" if cfg.sim.step == "fixed" and (
                  not mujoco or scheme.mode == "coupled") else ""),
              file=sys.stderr)
        res = simulate(engine, controller, args.duration, state=state,
                       record_dt=cfg.sim.record_dt, progress=True, keep_interrupted=True,
                       sink=run)
        m = run.finish(res, cfg, controller=args.controller)     # the scheme: res.scheme
    fmt = lambda v, spec: "-" if v is None else format(v, spec)  # noqa: E731
    print(f"{m['status']}: {res.message}; {m['distance_m']:.2f} m in "
          f"{m['duration_s']:.2f} s, speed {fmt(m['speed_mps'], '.3f')} m/s, "
          f"cycle {fmt(m['cycle_period_s'], '.4f')} s (CV {fmt(m['cycle_period_cv'], '.4%')}), "
          f"{m['n_strides']} strides, heel first {m['heel_first']}, states in order "
          f"{m['state_sequence_ok']}; wall {res.wall_s:.1f} s "
          f"({m['realtime_factor']:.2f}x real time)")
    if res.steps.get("step") == "adaptive":
        st = res.steps
        mean = None if st["mean_s"] is None else 1e3 * st["mean_s"]
        print(f"adaptive step: {st['taken']} steps, mean {fmt(mean, '.3f')} ms, "
              f"{st['rejected']} rejected, {st['located']} switches located")
    print(f"wrote {out / 'metrics.json'}, {out / 'trajectory.npz'}, {out / 'state.npz'}")
    if res.status == "interrupted":
        print(f"taga-mj walk: {res.message}; the run up to there is written, marked "
              f"interrupted (continue it with --resume {out / 'state.npz'})", file=sys.stderr)
        return 130
    if args.video:
        video = Path(args.video) if args.video is not True else out / "walk.mp4"
        rc = render.main(out, video)
        if rc == 1:
            print("taga-mj walk: the simulation results are written; only the video is missing",
                  file=sys.stderr)
        return 0 if rc in (0, 1) else rc
    return 0


def _run_dir(args) -> Path:
    """``--run DIR``, checked: its trajectory.npz and metrics.json exist and read back
    (a damaged or foreign file is refused naming it)."""
    run = Path(args.run)
    if not (run / "trajectory.npz").is_file():
        raise ConfigError(f"--run: {run} has no trajectory.npz (write one with taga-mj walk --out {run})")
    if not (run / "metrics.json").is_file():
        raise ConfigError(f"--run: {run} has no metrics.json (write one with taga-mj walk --out {run})")
    load_run(run)
    return run


def cmd_figures(args) -> int:
    run = _run_dir(args)
    with output_dir(args.out if args.out else run / "figures") as out:
        paths = figures.main(run, out, fine=not args.coarse)
    print(f"wrote {len(paths)} figure files to {paths[0].parent if paths else args.out}")
    return 0


def cmd_report(args) -> int:
    run = writable_dir(_run_dir(args), what="--run")
    md = report.main(run, fine=not args.coarse)
    print(f"wrote {md} and {md.with_suffix('.html')}")
    return 0


def cmd_view(args) -> int:
    ok, why = viewer.display_available()
    if not ok:
        print(f"taga-mj view: {why}", file=sys.stderr)
        return 1
    scheme = _scheme(args)
    cfg = _config(args, scheme)
    controller = _make_controller(args, cfg)
    return viewer.main(cfg, _make_engine(scheme, cfg), controller, duration=args.duration,
                       speed=args.speed, state=_resume_state(args, controller, cfg))


def cmd_render(args) -> int:
    # the video's folder, made before the run is read, is removed again if that is refused
    with output_dir(Path(args.out).parent, what=f"--out {args.out}: folder"):
        video = writable_file(args.out)
        run = _run_dir(args)
    return render.main(run, video, width=args.width, height=args.height,
                       fps=args.fps, speed=args.speed, overlay=not args.no_overlay,
                       start=args.start, duration=args.duration)


def cmd_compare_engines(args) -> int:
    cfg = _config(args)
    if not (args.gait >= 0 and math.isfinite(args.gait)):
        print(f"taga-mj: error: --gait {args.gait:g}: seconds >= 0 (0: no gait comparison)",
              file=sys.stderr)
        return 2
    out_dir = writable_dir(args.out)
    out = crossval.run(cfg, out_dir, n_states=args.n_states, duration=args.duration,
                       seed=args.seed)
    print(json.dumps({k: out[k] for k in out if not isinstance(out[k], (dict, list))}, indent=2))
    if args.gait > 0:
        name = args.config or DEFAULT_CONFIG
        gaits = contacts.compare(Path(out_dir) / "gaits", (name, name), args.gait,
                                 say=lambda s: print(s, file=sys.stderr))
        save_json(Path(out_dir) / "gaits.json", gaits)
        print(contacts.markdown(gaits), end="")
        print(f"wrote {Path(out_dir) / 'gaits.json'}")
    return 0


def cmd_bench(args) -> int:
    if any(os.environ.get(v) != "1" for v in bench.ONE_THREAD):
        # one core: BLAS thread pools (started when numpy was imported) must not spin
        # beside the timed loop; start again with them limited to one thread
        env = dict(os.environ, **{v: "1" for v in bench.ONE_THREAD})
        sys.stdout.flush()
        os.execve(sys.executable, [sys.executable, "-m", "taga_mj.cli", *sys.argv[1:]], env)
    if args.duration <= 0 or args.repeats < 1:
        print("taga-mj: error: bench needs --duration > 0 and --repeats >= 1", file=sys.stderr)
        return 2
    writable_file(args.out)
    if args.parts:
        out = bench.run_parts(args.config or DEFAULT_CONFIG, args.repeats)
        save_json(args.out, out)
        print(f"wrote {args.out}")
        return 0
    out = bench.run(args.config or DEFAULT_CONFIG, args.duration, args.repeats,
                    uncompiled_s=args.uncompiled, measure_compile=not args.no_compile,
                    contact=args.contact, mujoco_timers=args.mujoco_timers)
    save_json(args.out, out)
    print(f"wrote {args.out}")
    return 0


def cmd_config(args) -> int:
    cfg = _config(args)
    if args.json:
        print(json.dumps(cfg.to_dict(), indent=2))
        return 0
    d = cfg.to_dict()
    print(f'name = "{d.pop("name")}"')
    for g, vals in d.items():
        print(f"\n[{g}]")
        for k, v in vals.items():
            print(f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v!r}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="taga-mj",
        description="Taga's (1995) neuro-musculo-skeletal model of human walking: a reference "
                    "Newton-Euler engine and MuJoCo.")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", required=True)

    w = sub.add_parser("walk", help="simulate from list K's initial conditions and write "
                                    "metrics.json and trajectory.npz")
    _add_config_args(w)
    _add_engine_args(w)
    w.add_argument("--duration", type=float, default=10.0, metavar="SECONDS")
    w.add_argument("--out", default="renders/walk", metavar="DIR")
    w.add_argument("--resume", default=None, metavar="STATE.npz",
                   help="continue from a saved state (DIR/state.npz of an earlier run)")
    w.add_argument("--video", nargs="?", const=True, default=None, metavar="FILE.mp4",
                   help="also render the run to a video (default DIR/walk.mp4)")
    w.set_defaults(func=cmd_walk)

    sub.add_parser("tune", help="CMA-ES search of the configuration (objective paper or human); "
                                "see `taga-mj tune --help`", add_help=False)
    sub.add_parser("sweep", help="a parameter sweep of walks from a TOML file ([sweep] grid or "
                                 "random, [task]); see `taga-mj sweep --help`", add_help=False)

    e = sub.add_parser("experiment", help="run a perturbation experiment described in TOML "
                                          "(a shipped name or a file; see "
                                          "taga_mj/config/experiments/)")
    e.add_argument("experiment", metavar="NAME|FILE.toml",
                   help="a shipped experiment, an analysis (robustness, push-map, floquet, curves, "
                        "readings, transcriptions, convergence, scorecard, standing) or an "
                        "experiment file")
    e.add_argument("--check", action="store_true",
                   help="check the experiment file (every key, value and the configuration) "
                        "and stop: nothing runs or is written")
    e.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="parallel processes for the analyses and sweeps (default: all cores)")
    e.add_argument("--dask", default=None, metavar="tcp://HOST:PORT",
                   help="run a sweep on this Dask scheduler instead of local processes")
    e.add_argument("--resume", action="store_true",
                   help="continue an interrupted sweep or campaign (transcriptions) in --out "
                        "(finished runs are kept)")
    e.add_argument("--out", default=None, metavar="DIR",
                   help="default renders/experiments/NAME")
    e.add_argument("--set", action="append", default=[], metavar="GROUP.NAME=VALUE",
                   help="override one configuration value (repeatable), after the file's [set]")
    e.add_argument("--config", default=None, metavar="NAME|FILE.toml",
                   help="the configuration of the analyses push-map, robustness and floquet "
                        "(default: default); an experiment file names its own")
    e.set_defaults(func=cmd_experiment)

    fg = sub.add_parser("figures", help="the paper's Figs. 6-14 (and human comparison) from a run, "
                                        "PNG and SVG")
    _add_analysis_args(fg)
    fg.add_argument("--out", default=None, metavar="DIR", help="default DIR/figures")
    fg.set_defaults(func=cmd_figures)

    rp = sub.add_parser("report", help="DIR/report.md and report.html: metrics, human comparison, "
                                       "the paper's claims, figures")
    _add_analysis_args(rp)
    rp.set_defaults(func=cmd_report)

    v = sub.add_parser("view", help="run the simulation live in MuJoCo's interactive viewer "
                                    "(needs a display)")
    _add_config_args(v)
    _add_engine_args(v)
    v.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="close after this many simulated seconds (default: run until closed)")
    v.add_argument("--speed", type=float, default=1.0, help="playback speed")
    v.add_argument("--resume", default=None, metavar="STATE.npz")
    v.set_defaults(func=cmd_view)

    r = sub.add_parser("render", help="render a run directory to an H.264 MP4 (headless, EGL "
                                      "or OSMesa)")
    r.add_argument("--run", required=True, metavar="DIR", help="a directory written by walk")
    r.add_argument("--out", required=True, metavar="FILE.mp4")
    r.add_argument("--width", type=int, default=1280)
    r.add_argument("--height", type=int, default=720)
    r.add_argument("--fps", type=float, default=30.0)
    r.add_argument("--speed", type=float, default=1.0, help="playback speed (0.25 = 4x slow motion)")
    r.add_argument("--start", type=float, default=None, metavar="SECONDS",
                   help="first simulated time to show (default: the run's start)")
    r.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="simulated seconds to show (default: to the end)")
    r.add_argument("--no-overlay", action="store_true",
                   help="no neural raster, global-state strip or force arrows")
    r.set_defaults(func=cmd_render)

    c = sub.add_parser("compare-engines", help="cross-validate the MuJoCo engine against the "
                                               "reference engine; writes DIR/engines.json")
    _add_config_args(c)
    c.add_argument("--out", default="renders/engines", metavar="DIR")
    c.add_argument("--n-states", type=int, default=1000)
    c.add_argument("--duration", type=float, default=1.0, metavar="SECONDS")
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--gait", type=float, default=0.0, metavar="SECONDS",
                   help="also walk the configuration this long on eq. 11's contact and on "
                        "MuJoCo's own and compare the two gaits (speed, period, GRF peaks, "
                        "joint-angle RMS between the mean cycles; DIR/gaits.json)")
    c.set_defaults(func=cmd_compare_engines)

    b = sub.add_parser("bench", help="time each closed loop against bare mj_step of the same "
                                     "model, in one run on one core; writes FILE.json")
    b.add_argument("--config", default=None, metavar="NAME|FILE",
                   help=f"configuration to walk (default '{DEFAULT_CONFIG}')")
    b.add_argument("--out", default="renders/bench.json", metavar="FILE.json")
    b.add_argument("--duration", type=float, default=10.0, metavar="SECONDS",
                   help="simulated seconds per timed run (default 10)")
    b.add_argument("--repeats", type=int, default=3, help="timed runs per loop (median)")
    b.add_argument("--uncompiled", type=float, default=1.0, metavar="SECONDS",
                   help="simulated seconds of the uncompiled native loop (0: skip)")
    b.add_argument("--contact", choices=("paper", "mujoco"), default="paper",
                   help="paper (default): all four schemes; mujoco: MuJoCo native with the "
                        "MJCF's own contact, against bare mj_step with contact on")
    b.add_argument("--no-compile", action="store_true",
                   help="skip measuring the compile time (a child process with an empty cache)")
    b.add_argument("--parts", action="store_true",
                   help="only where a step's time goes: each part of the default's loop "
                        "timed alone (mj_forward, the controller, eq. 11/12, ...)")
    b.add_argument("--mujoco-timers", action="store_true",
                   help="keep MuJoCo's profiling timers on (taga-mj's engines turn them off: "
                        "about a third of a bare RK4 mj_step)")
    b.set_defaults(func=cmd_bench)

    k = sub.add_parser("config", help="print the resolved configuration (TOML, or --json)")
    _add_config_args(k)
    k.add_argument("--json", action="store_true")
    k.set_defaults(func=cmd_config)
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["sweep"]:              # its own options (taga_mj.studies.sweep.main)
        return sweep.main(argv[1:])
    if argv[:1] == ["tune"]:               # its own options (taga_mj.studies.tune.main)
        return tune.main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as e:
        print(f"taga-mj: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        print(f"taga-mj {args.command}: {e or 'interrupted'}; stopped", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
