"""``taga-mj tune OBJECTIVE --out DIR ...``: the search's command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from ...config.params import STEPS, SWITCHING
from ...errors import ConfigError
from ...sim.engines.mujoco import INTEGRATORS
from ..pool import add_execution_args
from .. import initiation
from .objectives import OBJECTIVES
from .protocol import PROTOCOL_DURATION, PROTOCOL_OBJECTIVES
from .search import DEFAULT_EVALUATIONS, DEFAULT_SIGMA0, EXIT_INTERRUPTED, tune
from .space import DEFAULT_GROUPS, PAPER_LISTS
from .task import DEFAULT_DURATION


def main(argv: Sequence[str] | None = None) -> int:
    """``taga-mj tune OBJECTIVE --out DIR ...``; returns the exit status: 0, 2 for a
    refused input, 1 when a worker died, 130 after Ctrl-C."""
    ap = argparse.ArgumentParser(
        prog="taga-mj tune",
        description="CMA-ES search of the model's parameters from list K: 'paper', the "
                    "configuration nearest the published values that walks; 'human', the "
                    "walking gait nearest the human data; or of a protocol of descending "
                    "commands: 'initiation', from quiet standing to the default's cycle "
                    "over seeded spreads (see taga_mj/studies/tune/).")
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
                         f"a protocol's runs {PROTOCOL_DURATION:g} s)")
    ap.add_argument("--start", default=None, metavar="NAME|FILE",
                    help="configuration whose searched values are the initial mean "
                         "(default paper); for a protocol, a JSON of its numbers or a "
                         "search's search.json (default the box's centre)")
    ap.add_argument("--switching", choices=SWITCHING, default="located",
                    help="the candidates' sim.switching (taga_mj.sim.switching; default located)")
    ap.add_argument("--step", choices=STEPS, default="fixed",
                    help="the candidates' sim.step: the paper's fixed step (default) or the "
                         "error-controlled one at the configuration's sim.rtol, sim.atol "
                         "(taga_mj.sim.adaptive)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    pg = ap.add_argument_group("protocol objectives (initiation; tune/protocol.py)")
    pg.add_argument("--setting", choices=tuple(initiation.SETTINGS), default="coupled",
                    help="scheme, step and configuration of the runs (default coupled)")
    pg.add_argument("--spreads", type=int, default=5, metavar="N",
                    help="spreads per candidate (default 5)")
    pg.add_argument("--spread-seed", type=int, default=2026, metavar="S")
    pg.add_argument("--cog-spread", type=float, default=initiation.COG_SPREAD, metavar="M",
                    help=f"half-width of the standing posture's cog_ahead spread [m] "
                         f"(default {initiation.COG_SPREAD:g})")
    pg.add_argument("--time-spread", type=float, default=initiation.TIME_SPREAD, metavar="F",
                    help=f"relative SD of every protocol number (default "
                         f"{initiation.TIME_SPREAD:g})")
    pg.add_argument("--lean-from", choices=("own", "nominal"), default="own",
                    help="the lean relative to a spread's own set angle, or an absolute target")
    pg.add_argument("--rest", action="store_true",
                    help="start from the closed loop's rest (initiation.REST_S)")
    pg.add_argument("--resample", action="store_true",
                    help="new spreads each generation (no fixed set is fitted)")
    pg.add_argument("--wide", action="store_true", help="the protocol's wider box")
    args = ap.parse_args(argv)
    protocol = None
    if args.objective in PROTOCOL_OBJECTIVES:
        protocol = {"setting": args.setting, "spreads": args.spreads,
                    "spread_seed": args.spread_seed, "cog_spread": args.cog_spread,
                    "time_spread": args.time_spread, "lean_from": args.lean_from,
                    "rest": args.rest, "resample": args.resample, "wide": args.wide}
    try:
        s = tune(args.objective, args.out, groups=args.groups, evaluations=args.evaluations,
                 seed=args.seed, jobs=args.jobs, dask=args.dask, resume=args.resume,
                 popsize=args.popsize, sigma0=args.sigma0, duration=args.duration,
                 integrator=args.integrator, switching=args.switching, step=args.step,
                 start=args.start, progress=not args.quiet, protocol=protocol)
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
        print(f"tune done: {s['n_evaluations']} evaluations in {s['n_generations']} "
              f"generations, {s['wall_s']:.1f} s; best {b.get('id')} objective "
              f"{b.get('objective', float('nan')):.6g} ({b.get('reached')} of "
              f"{b.get('n_spreads')} spreads reach the cycle); wrote "
              f"{Path(args.out) / 'best.toml'} (an experiment file), history.csv")
        return 0
    print(f"tune done: {s['n_evaluations']} evaluations in {s['n_generations']} generations, "
          f"{s['n_walking']} walking, {s['wall_s']:.1f} s; best {b.get('id')} objective "
          f"{b.get('objective', float('nan')):.6g} ({'walks' if b.get('walks') else 'does not walk'}"
          f", distance {b.get('distance', float('nan')):.4g}); wrote "
          f"{Path(args.out) / 'best.toml'}, history.csv, convergence.png")
    return 0
