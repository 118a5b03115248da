"""A robust initiation protocol from quiet standing, by CMA-ES over a spread score
(docs/initiation.md, "Quiet standing").

    python scripts/initiation_robust.py --seed 1 --random 40 --generations 200 \
        --budget-min 36 --out renders/init-robust          # a search (x0: --x0 FILE.json)
    python scripts/initiation_robust.py --check renders/init-robust/search.json \
        --spreads 20 --spread-seed 99 --cog-spread 0.002 --out renders/init-check

How docs/data/initiation/initiation-robust.toml was found (docs/results.md, "A robust initiation
search"): ``--seed 1 --random 40`` (stopped; the first walker), ``--seed 1 --x0`` that
walker (stopped after 15 generations), then ``--wide --seed 3 --x0`` the best of that
``--popsize 8 --spreads 5 --sigma 0.15 --budget-min 30`` (93 generations); its
search.json "best" is the file. Each search is reproducible from its seed and x0 (one
process; the evaluations do not depend on the wall clock except where --budget-min
stops it).

The protocol, its standing starts, spreads and score are taga_mj/studies/initiation.py's
(one home, also of ``taga-mj tune initiation``); this script is their CMA-ES search on
one process (taga_mj/studies/protocols.py) and their check. Only descending commands: no push. A protocol, from t = 0 (after the standing start):

- **a forward lean** (the anticipatory postural adjustment as a command): from
  ``t_lean`` over ``lean_len`` s, in LEAN_STEPS equal steps, the posture term's ankle
  set angle ``posture.ankle_angle`` goes up by ``lean`` rad (dorsiflexion: the shank
  rotates forward over the foot) and its ankle stiffness down to ``k_frac`` of its own;
- **a u0 time course**: 0 until ``t_u``, up to ``u_peak`` over ``u_len`` s, down to the
  default's u0 (6) over ``u_dec`` s, then held (the steady cycle is the default's);
- **brief constant inputs** ``amp1``, ``amp2``, ``amp3`` to hip_flex_l, hip_ext_r and
  knee_flex_l over [t_in, t_in + len_in) (the left leg swings first);
- **the posture term released**: its ankle k and b to 0 in REL_STEPS equal steps from
  ``t_rel`` over ``rel_len`` s.

The score of a protocol is the mean over N spreads (the same N for every candidate:
common random numbers from ``--spread-seed``) of a per-run score in [0, 3]:
- progress: 0.5 t_up / DURATION + 0.5 min(1, steps after the first toe-off / 12)
  (standing still without a fall scores 0.5);
- 2 + max(0, 1 - k / 15) instead when it is up at DURATION with its right-heel-strike
  cycle periods within 1 % of the default's steady period (computed once from list K
  on the same scheme) from k strides after the first toe-off on (and at least 3 of them).
A spread: the standing posture's ``cog_ahead`` uniform in +-COG_SPREAD (its own set
angle: a person standing a little further forward or back) and every protocol number
times (1 + N(0, TIME_SPREAD)). The nominal protocol is spread 0.
CMA-ES minimises minus the score. OUT/search.json keeps every evaluation.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from taga_mj.files import save_json, write_text
from taga_mj.studies import protocols as P
from taga_mj.studies.initiation import (CHECK_DURATION, COG_SPREAD, DURATION, NAMES, REST_S,
                                        SPREAD_REST_S, TIMINGS, absolute, relative,
                                        SETTINGS, Spreading, Spreads, apa, box,
                                        experiment_toml, first_toe_off, run_one,
                                        steady_period, steps)


def check(p: dict[str, float], n: int, seed: int, out: Path,
          settings: tuple[str, ...] = ("coupled", "reference", "fine"),
          spreading: Spreading = Spreading(), timing: str = "absolute") -> dict:
    """The protocol ``p`` over ``n`` spreads (seed ``seed``, no nominal among them) on
    each of ``settings`` (:data:`SETTINGS`), CHECK_DURATION s each; the nominal run's
    steps and APA on each."""
    sp = Spreads(n, seed, nominal=False, spreading=spreading)
    q = relative(p) if timing == "relative" else p      # the numbers that are spread
    result = {"protocol": p, "timing": timing, "spreads": {"n": n, "seed": seed, "cog_ahead_m": sp.cog.tolist(),
                                         "cog_spread_m": spreading.cog_spread,
                                         "time_spread": spreading.time_spread,
                                         "lean_from": spreading.lean_from,
                                         "rest": spreading.rest},
              "settings": []}
    for name, scheme, dt, config, cog0 in (SETTINGS[s] for s in settings):
        t0 = time.time()
        ref = steady_period(config, scheme, dt)
        nom_start = spreading.start(scheme, cog0, 0.0, dt, config)
        r, j = run_one(nom_start, absolute(q, timing), CHECK_DURATION, ref)
        nominal = dict(j)
        if r.status == "completed" and math.isfinite(j.get("t_first_toe_off", math.nan)):
            nominal["steps"] = steps(r, j["t_first_toe_off"])
            nominal["apa"] = apa(r, j["t_first_toe_off"])
        elif len(r.contact_events):
            tt = first_toe_off(r)
            if math.isfinite(tt):
                nominal["t_first_toe_off"] = tt
                nominal["apa"] = apa(r, tt)
        runs = []
        for i in range(n):
            _, ji = run_one(spreading.start(scheme, cog0, sp.cog[i], dt, config),
                            absolute(sp.apply(i, q), timing),
                            CHECK_DURATION, ref, record_dt=0.05)
            runs.append(ji)
            print(f"  {name} spread {i}: {ji['status']} {ji['t_end']:.2f} s, strides "
                  f"{ji.get('strides_to_cycle')}", flush=True)
        ok = [x.get("strides_to_cycle") is not None for x in runs]
        row = {"setting": name, "ref_period_s": ref, "nominal": nominal, "runs": runs,
               "reached": int(sum(ok)), "fraction": float(np.mean(ok)),
               "fell": int(sum(x["status"] != "completed" for x in runs)),
               "wall_s": time.time() - t0}
        result["settings"].append(row)
        print(f"{name}: reference period {ref:.5f} s; nominal {nominal['status']} "
              f"{nominal['t_end']:.2f} s strides {nominal.get('strides_to_cycle')}; spreads "
              f"reach the cycle {sum(ok)}/{n}", flush=True)
        save_json(out / "check.json", result)
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    P.add_arguments(ap, sigma=0.2, spreads=5, out="renders/init-robust", check_file="check.json")
    ap.add_argument("--settings", default="coupled,reference,fine",
                    help=f"--check's settings, comma-separated, of {', '.join(SETTINGS)}")
    ap.add_argument("--setting", default="coupled", choices=tuple(SETTINGS),
                    help="the search's scheme, configuration and standing lean (SETTINGS)")
    ap.add_argument("--resample", action="store_true",
                    help="new spreads each generation (seeded), instead of fixed ones")
    ap.add_argument("--wide", action="store_true",
                    help="wider bounds: u_peak to 12, u_dec to 6 s, inputs to 8, rel_len to 2 s")
    ap.add_argument("--cog-spread", type=float, default=COG_SPREAD,
                    help="half-width of the uniform cog_ahead spread [m] (quiet standing "
                         "itself falls within 3 s from cog_ahead >= +3 mm)")
    ap.add_argument("--lean-from", choices=("own", "nominal"), default="own",
                    help="a spread's lean from its own standing set angle (a relative "
                         "command) or from the nominal one (an absolute target; "
                         "initiation.Spreading)")
    ap.add_argument("--timing", choices=TIMINGS, default="absolute",
                    help="the protocol's times from t = 0, or the release and inputs from "
                         "the rhythm's onset (initiation.TIMINGS): which numbers are spread "
                         "and searched; --x0, --check and best.toml are absolute protocols")
    ap.add_argument("--rest", action="store_true",
                    help=f"start from the closed loop's rest (the nominal stands {REST_S:g} "
                         f"s, a spread {SPREAD_REST_S:g} s more with its own set angle)")
    args = ap.parse_args(argv)
    spreading = Spreading(cog_spread=args.cog_spread, lean_from=args.lean_from,
                          rest=args.rest)
    BOX = box(args.wide, args.timing)
    timing = args.timing
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.check:
        check(P.protocol_of(args.check), args.spreads, args.spread_seed, out,
              tuple(args.settings.split(",")), spreading, args.timing)
        return 0
    label, scheme, dt, config, cog0 = SETTINGS[args.setting]
    ref = steady_period(config, scheme, dt)
    print(f"{config}'s steady period on {label}: {ref:.5f} s", flush=True)
    sp = Spreads(args.spreads, args.spread_seed, spreading=spreading)
    starts = [spreading.start(scheme, cog0, c, dt, config) for c in sp.cog]
    print(f"{sp.n} standing starts (cog_ahead mm: "
          f"{', '.join(f'{1e3 * (cog0 + c):+.2f}' for c in sp.cog)})", flush=True)
    evals: list[dict] = []
    drawn = {"generation": 0}

    def redraw(n_done: int) -> None:
        """--resample: new spreads (no nominal) for each generation, seeded by the spread
        seed and the generation, so that no fixed set of spreads is fitted."""
        nonlocal sp, starts
        g = max(0, n_done - args.random) // args.popsize
        if g != drawn["generation"]:
            drawn["generation"] = g
            sp = Spreads(args.spreads, args.spread_seed + 1000 * g, nominal=False,
                         spreading=spreading)
            starts = [spreading.start(scheme, cog0, c, dt, config) for c in sp.cog]

    def score(x, n=None):
        """Mean spread score; a protocol whose nominal run falls within 3 s is not spread
        (every spread is counted at the nominal's score: it saves 4 runs of a loser)."""
        if args.resample and n is None:
            redraw(len(evals))
        p = BOX.params(x)
        n = sp.n if n is None else n
        rows = []
        for i in range(n):
            _, j = run_one(starts[i], absolute(sp.apply(i, p), timing), DURATION, ref,
                           record_dt=0.05)
            rows.append(j)
            if i == 0 and j["status"] != "completed" and j["t_end"] < 3.0:
                break
        f = float(np.mean([j["score"] for j in rows] + [rows[0]["score"]] * (n - len(rows))))
        evals.append({"protocol": p, "score": f, "runs": rows})
        return f

    def on_random(k, f, best):
        j = evals[-1]["runs"][0]
        print(f"random {k}: {f:.3f} ({j['status']} {j['t_end']:.2f} s) best {best:.3f}",
              flush=True)

    def dump(best, history):
        save_json(out / "search.json", {"seed": args.seed, "spreads": args.spreads,
                                        "spread_seed": args.spread_seed, "ref_period": ref,
                                        "names": NAMES, "lo": BOX.lo.tolist(),
                                        "hi": BOX.hi.tolist(),
                                        "history": history,
                                        "timing": timing,
                                        "best": {"score": best[0],
                                                 "protocol": absolute(BOX.params(best[1]),
                                                                      timing)},
                                        "evaluations": evals})

    x0 = (BOX.x_of((relative if timing == "relative" else dict)(P.protocol_of(args.x0)))
          if args.x0 else np.full(len(NAMES), 0.5))
    best, history = P.search(score, BOX, x0, seed=args.seed, sigma=args.sigma,
                             popsize=args.popsize, generations=args.generations,
                             random=args.random, budget_min=args.budget_min,
                             on_random=on_random, on_generation=dump)
    p = absolute(BOX.params(best[1]), timing)
    a0 = spreading.start(scheme, cog0, 0.0, dt, config)[3]     # the nominal's set angle
    write_text(out / "best.toml", experiment_toml(p, a0, "initiation-robust-found",
                                                  settle=spreading.settle,
                                                  rest=spreading.rest))
    dump(best, history)
    print(f"best score {best[0]:.3f}: {p}; wrote {out / 'search.json'}, {out / 'best.toml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
