"""``taga-mj tune OBJECTIVE --out DIR ...``: the search's command line."""

from __future__ import annotations

import argparse
import dataclasses
import signal
import sys
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Sequence

from ...config.params import STEPS, SWITCHING
from ...errors import ConfigError
from ...files import writable_dir
from ...sim.engines.mujoco import INTEGRATORS
from ..pool import add_execution_args
from .. import initiation, stopping
from .objectives import OBJECTIVES
from .protocol import (PROTOCOL_DURATION, PROTOCOL_OBJECTIVES, PROTOCOL_TASKS,
                       SEARCH_TIMINGS, check, protocol_task, write_toml)
from .search import (DEFAULT_EVALUATIONS, DEFAULT_SIGMA0, EXIT_INTERRUPTED, REGIMES,
                     RESTART_FROM, STALL_GENERATIONS, STALL_IMPROVEMENT, tune)
from .space import DEFAULT_GROUPS, PAPER_LISTS
from .task import DEFAULT_DURATION


def main(argv: Sequence[str] | None = None) -> int:
    """``taga-mj tune OBJECTIVE --out DIR ...``; returns the exit status: 0, 2 for a
    refused input, 1 when a worker died, 130 after Ctrl-C or SIGTERM (a ``kill``, a
    batch system's end of a job: the checkpoint is kept as after Ctrl-C)."""
    ap = argparse.ArgumentParser(
        prog="taga-mj tune",
        description="CMA-ES search of the model's parameters from list K: 'paper', the "
                    "configuration nearest the published values that walks; 'human', the "
                    "walking gait nearest the human data; or of a protocol of descending "
                    "commands over seeded spreads: 'initiation', from quiet standing to the "
                    "default's cycle, 'stop', from the cycle back to standing (--check and "
                    "--toml: a protocol's check over spreads and its experiment file; see "
                    "taga_mj/studies/tune/).")
    ap.add_argument("objective", choices=OBJECTIVES + PROTOCOL_OBJECTIVES)
    ap.add_argument("--out", required=True, metavar="DIR")
    ap.add_argument("--evaluations", type=int, default=DEFAULT_EVALUATIONS, metavar="N",
                    help=f"budget: whole generations while they fit (default "
                         f"{DEFAULT_EVALUATIONS})")
    ap.add_argument("--seed", type=int, default=1, metavar="S",
                    help="seed of CMA-ES's random numbers (default 1)")
    ap.add_argument("--groups", default=DEFAULT_GROUPS, metavar="G,G",
                    help=f"searched values: the paper's lists {', '.join(PAPER_LISTS)}, "
                         f"configuration groups or group.name (default {DEFAULT_GROUPS})")
    add_execution_args(ap)
    ap.add_argument("--resume", action="store_true", help="continue the search in DIR")
    ap.add_argument("--popsize", type=int, default=None, metavar="P",
                    help="candidates per generation (default 4 + 3 ln n)")
    ap.add_argument("--sigma0", type=float, default=DEFAULT_SIGMA0, metavar="X",
                    help=f"initial step in log-factor units (default {DEFAULT_SIGMA0:g})")
    ap.add_argument("--integrator", choices=tuple(INTEGRATORS), default="rk4",
                    help="MuJoCo's integrator for the candidates (default rk4; implicitfast "
                         "is about 2.5x faster a step: check the best on rk4)")
    ap.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                    help=f"each candidate's walk from list K (default {DEFAULT_DURATION:g} s; "
                         f"a protocol's runs {PROTOCOL_DURATION['initiation']:g} s, a stop's "
                         f"{PROTOCOL_DURATION['stop']:g} s after its onset)")
    ap.add_argument("--start", default=None, metavar="NAME|FILE",
                    help="configuration whose searched values are the initial mean "
                         "(default paper); for a protocol, a JSON of its numbers or a "
                         "search's tune.json (default the box's centre)")
    ap.add_argument("--switching", choices=SWITCHING, default="located",
                    help="the candidates' sim.switching (taga_mj.sim.switching; default located)")
    ap.add_argument("--step", choices=STEPS, default="fixed",
                    help="the candidates' sim.step: the paper's fixed step (default) or the "
                         "error-controlled one at the configuration's sim.rtol, sim.atol "
                         "(taga_mj.sim.adaptive)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--converge", action="store_true",
                    help=f"end a run when its best fell by at most "
                         f"{100 * STALL_IMPROVEMENT:g} %% over {STALL_GENERATIONS} generations, "
                         f"and the search when a restart does not lower the best by as much")
    ap.add_argument("--restarts", type=int, default=0, metavar="N",
                    help="restarts where a run ends (default 0)")
    ap.add_argument("--restart-regime", choices=REGIMES, default="ipop",
                    help="ipop: each restart doubles the population; bipop: that, "
                         "alternating with small populations and steps (default ipop)")
    ap.add_argument("--restart-from", choices=RESTART_FROM, default="start",
                    help="where each restart starts: the --start mean (default, as cma's "
                         "fmin) or the best so far")
    ap.add_argument("--robust", action="store_true",
                    help="human: add the robustness terms (pushes, perturbed starts; "
                         "tune/robust.py), about twice a walker's cost")
    pg = ap.add_argument_group("protocol objectives (initiation, stop; tune/protocol.py)")
    pg.add_argument("--setting", choices=tuple(dict.fromkeys([*initiation.SETTINGS,
                                                              *stopping.SETTINGS])),
                    default="coupled",
                    help="scheme, step and configuration of the runs (default coupled)")
    pg.add_argument("--spreads", type=int, default=None, metavar="N",
                    help="spreads per candidate, or of a --check (default 5; a stop's 4)")
    pg.add_argument("--spread-seed", type=int, default=2026, metavar="S")
    pg.add_argument("--time-spread", type=float, default=None, metavar="F",
                    help=f"relative SD of every protocol number (a stop's: but its phase; "
                         f"default {initiation.TIME_SPREAD:g})")
    pg.add_argument("--resample", action="store_true",
                    help="new spreads each generation (no fixed set is fitted)")
    pg.add_argument("--cog-spread", type=float, default=None, metavar="M",
                    help=f"initiation: half-width of the standing posture's cog_ahead spread "
                         f"[m] (default {initiation.COG_SPREAD:g})")
    pg.add_argument("--lean-from", choices=("own", "nominal"), default=None,
                    help="initiation: the lean relative to a spread's own set angle (default), "
                         "or an absolute target")
    pg.add_argument("--rest", action="store_true",
                    help="initiation: start from the closed loop's rest (initiation.REST_S)")
    pg.add_argument("--wide", action="store_true", help="initiation: the protocol's wider box")
    pg.add_argument("--stride-goal", type=int, default=None, metavar="G",
                    help="initiation: a run reaching the cycle within G strides of the first "
                         "toe-off scores the full 3, one beyond it at most 2.5 "
                         "(initiation.cycle_score; default: 2 + (1 - k / 15) for k strides)"),
    pg.add_argument("--stride-tolerance", type=float, default=None, metavar="F",
                    help=f"initiation search: the cycle is reached when the periods are "
                         f"within F of its period (default {initiation.TOLERANCE:g}, the "
                         "check's); a tighter F asks for a margin"),
    pg.add_argument("--timing", choices=SEARCH_TIMINGS, default=None,
                    help="initiation: the numbers spread, every time from t = 0 (default), "
                         "the release and inputs from the rhythm's onset (relative), or, in "
                         "a search, the one and the other spread by spread (both)")
    pg.add_argument("--phase-spread", type=float, default=None, metavar="CYCLES",
                    help=f"stop: half-width of the onset phase's spread (default "
                         f"{stopping.PHASE_SPREAD:g})")
    pg.add_argument("--tiebreak", action="store_true",
                    help="stop: standing sooner at rest with the feet closer scores more")
    pg.add_argument("--feet", action="store_true",
                    help=f"stop: the trailing leg's last step searched too, and a spread "
                         f"reaches when it stands with the feet together (within "
                         f"{stopping.FEET_TOGETHER:g} m, in at most {stopping.FEET_MAX_STEPS} "
                         "steps); the stance scored (stopping.judge)")
    cg = ap.add_argument_group("a protocol's check and experiment file (instead of a search)")
    cg.add_argument("--check", default=None, metavar="PROTOCOL",
                    help="run the protocol (a JSON of its numbers, or a search's tune.json) "
                         "over --spreads spreads of --spread-seed on each of --settings; "
                         "writes OUT/check.json")
    cg.add_argument("--settings", default=None, metavar="S,S",
                    help="--check's settings (default: initiation coupled,reference,fine; "
                         "stop coupled,reference)")
    cg.add_argument("--without", default="", metavar="PARTS",
                    help=f"stop --check: the protocol without these parts (comma-separated: "
                         f"{', '.join(stopping.PARTS)}; an ablation)")
    cg.add_argument("--toml", default=None, metavar="PROTOCOL",
                    help="write the protocol as the experiment file OUT/NAME.toml on --setting")
    cg.add_argument("--name", default=None, help="--toml: the experiment's name (default the "
                                                 "objective)")
    cg.add_argument("--note", default="", help="--toml: its head comment")
    args = ap.parse_args(argv)
    protocol = None
    if args.objective in PROTOCOL_OBJECTIVES:
        try:
            protocol = protocol_options(args)
            if args.check or args.toml:
                return _protocol_file(args, protocol)
        except (ConfigError, ValueError) as e:
            print(f"taga-mj tune: error: {e}", file=sys.stderr)
            return 2
    elif args.check or args.toml:
        print(f"taga-mj tune: error: --check and --toml are for a protocol objective "
              f"({', '.join(PROTOCOL_OBJECTIVES)})", file=sys.stderr)
        return 2
    try:
        with _sigterm_as_ctrl_c():
            s = tune(args.objective, args.out, groups=args.groups, evaluations=args.evaluations,
                     seed=args.seed, jobs=args.jobs, dask=args.dask, resume=args.resume,
                     popsize=args.popsize, sigma0=args.sigma0, duration=args.duration,
                     integrator=args.integrator, switching=args.switching, step=args.step,
                     start=args.start, progress=not args.quiet, protocol=protocol,
                     converge=args.converge, restarts=args.restarts, regime=args.restart_regime,
                     robust=args.robust, restart_from=args.restart_from)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except (ConfigError, ValueError) as e:
        print(f"taga-mj tune: error: {e}", file=sys.stderr)
        return 2
    except (RuntimeError, ImportError) as e:
        print(f"taga-mj tune: {e}", file=sys.stderr)
        return 1
    b = s.get("best") or {}
    if protocol is not None:
        reaching = protocol_task(args.objective, **{k: v for k, v in protocol.items()
                                                    if k != "wide"}).reaching
        print(f"tune done: {s['n_evaluations']} evaluations in {s['n_generations']} "
              f"generations, {s['wall_s']:.1f} s; best {b.get('id')} objective "
              f"{b.get('objective', float('nan')):.6g} ({b.get('reached')} of "
              f"{b.get('n_spreads')} spreads {reaching}); wrote "
              f"{Path(args.out) / 'best.toml'} (an experiment file), history.csv")
        return 0
    print(f"tune done: {s['n_evaluations']} evaluations in {s['n_generations']} generations, "
          f"{s['n_walking']} walking, {s['wall_s']:.1f} s; best {b.get('id')} objective "
          f"{b.get('objective', float('nan')):.6g} ({'walks' if b.get('walks') else 'does not walk'}"
          f", distance {b.get('distance', float('nan')):.4g}); wrote "
          f"{Path(args.out) / 'best.toml'}, history.csv, convergence.png")
    return 0


@contextmanager
def _sigterm_as_ctrl_c():
    """SIGTERM raises KeyboardInterrupt for the duration, as Ctrl-C does (main thread
    only): a search ended by ``kill`` or its batch system stops its workers and keeps
    its checkpoint."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


#: The protocol options of the command line, by the task field they set.
_OPTIONS = {"spreads": "--spreads", "time_spread": "--time-spread", "cog_spread": "--cog-spread",
            "lean_from": "--lean-from", "rest": "--rest", "phase_spread": "--phase-spread",
            "tiebreak": "--tiebreak", "feet": "--feet", "stride_goal": "--stride-goal",
            "stride_tolerance": "--stride-tolerance", "timing": "--timing"}


def protocol_options(args) -> dict:
    """The protocol task's fields of the command line: those given, each refused by name
    when the objective has no such option."""
    fields = {f.name for f in dataclasses.fields(PROTOCOL_TASKS[args.objective])}
    opts = {"setting": args.setting, "spread_seed": args.spread_seed,
            "resample": args.resample, "wide": args.wide}
    for field, option in _OPTIONS.items():
        v = getattr(args, field)
        if v is None or v is False:
            continue
        if field not in fields:
            raise ConfigError(f"tune {args.objective} {option}: not an option of this "
                              f"objective (it is the "
                              f"{'stop' if args.objective == 'initiation' else 'initiation'}'s)")
        opts[field] = v
    if args.wide and args.objective != "initiation":
        raise ConfigError(f"tune {args.objective} --wide: only the initiation has a wider box")
    if args.objective != "initiation" or not args.wide:
        opts.pop("wide")
    return opts


def _protocol_file(args, protocol: dict) -> int:
    """``--check`` or ``--toml`` of a protocol (tune/protocol.py)."""
    opts = dict(protocol)
    opts.pop("wide", None)
    timing = opts.pop("timing", "absolute")     # the check's, not its task's
    if "stride_tolerance" in opts:
        raise ConfigError(f"tune initiation --stride-tolerance: a search's option; a check "
                          f"counts the cycle at initiation.TOLERANCE ({initiation.TOLERANCE:g})")
    if timing not in initiation.TIMINGS:
        raise ConfigError(f"tune initiation --check --timing: {timing!r}; allowed: "
                          f"{', '.join(initiation.TIMINGS)} (both: a search's spreads)")
    task = protocol_task(args.objective, **opts)
    out = writable_dir(args.out)
    if args.toml:
        path = write_toml(task, args.toml, out, args.name or args.objective, args.note)
        print(f"wrote {path}")
        return 0
    default = "coupled,reference,fine" if args.objective == "initiation" else "coupled,reference"
    settings = [x.strip() for x in (args.settings or default).split(",") if x.strip()]
    extra = {"timing": timing} if args.objective == "initiation" else {"without": args.without}
    if args.objective == "initiation" and args.without:
        raise ConfigError("tune initiation --without: an option of the stop's --check")
    say = (lambda line: None) if args.quiet else (lambda line: print(line, flush=True))
    res = check(task, args.check, out, settings, say, **extra)
    key = "reached" if args.objective == "initiation" else "stood"
    print(f"check of {args.check}: " + "; ".join(
        f"{row['setting']} {row[key]}/{task.spreads}" for row in res["settings"])
        + f"; wrote {out / 'check.json'}")
    return 0
