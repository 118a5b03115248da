"""A robust initiation protocol from quiet standing, by CMA-ES over a spread score
(issue 19, item 2; docs/results.md, "Quiet standing").

    python scripts/initiation_robust.py --seed 1 --random 40 --generations 200 \
        --budget-min 36 --out renders/init-robust          # a search (x0: --x0 FILE.json)
    python scripts/initiation_robust.py --check renders/init-robust/search.json \
        --spreads 20 --spread-seed 99 --cog-spread 0.002 --out renders/init-check

How docs/initiation-robust.toml was found (docs/results.md, "A robust initiation
search"): ``--seed 1 --random 40`` (stopped; the first walker), ``--seed 1 --x0`` that
walker (stopped after 15 generations), then ``--wide --seed 3 --x0`` the best of that
``--popsize 8 --spreads 5 --sigma 0.15 --budget-min 30`` (93 generations); its
search.json "best" is the file. Each search is reproducible from its seed and x0 (one
process; the evaluations do not depend on the wall clock except where --budget-min
stops it).

Only descending commands (issue 19): no push. A protocol, from t = 0 (after STAND_S s
of quiet standing with the posture term of standing.POSTURE):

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
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

from taga_mj.config.load import load_config
from taga_mj.files import save_json, write_text
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.schedule import ParameterChange, PeriodicInput, Schedule
from taga_mj.sim.simulate import simulate
from taga_mj.studies import protocols as P
from taga_mj.studies import standing as S
from taga_mj.analysis.gait import recovery, right_heel_strikes
from taga_mj.studies.initiation import apa, first_toe_off, steady_period, step_strikes, steps


NAMES = ("lean", "t_lean", "lean_len", "k_frac", "t_u", "u_len", "u_peak", "u_dec",
         "t_rel", "rel_len", "amp1", "amp2", "amp3", "t_in", "len_in")
LO = np.array([0.0, 0.0, 0.05, 0.1, 0.0, 0.05, 6.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0,
               0.0, 0.05])
HI = np.array([0.25, 1.0, 1.0, 1.0, 2.0, 2.0, 9.0, 3.0, 3.0, 1.0, 4.0, 4.0, 4.0,
               3.0, 1.0])
NEURONS = ("hip_flex_l", "hip_ext_r", "knee_flex_l")
U0 = 6.0                   # the default's tonic input
LEAN_STEPS = 5
REL_STEPS = 5
DURATION = 15.0            # search; --check runs CHECK_DURATION
CHECK_DURATION = 20.0
STAND_S = 3.0
COG_SPREAD = 0.005         # [m], uniform
TIME_SPREAD = 0.01         # relative, normal, on every protocol number
TOL = 0.01
K_SCALE = 15.0


# -- the protocol ---------------------------------------------------------------------

#: The protocol's box (HI is widened in place by --wide).
BOX = P.Box(NAMES, LO, HI)


def params(x: np.ndarray) -> dict[str, float]:
    return BOX.params(x)


def events(p: dict[str, float], a0: float) -> tuple[list, list, list]:
    """(u0 course, changes [(t, key, value)], inputs [(neuron, amp, t_on, t_off)])."""
    k0, b0 = S.POSTURE["k_ankle"], S.POSTURE["b_ankle"]
    t1 = p["t_u"] + p["u_len"]
    u0 = [(0.0, 0.0)] + ([(p["t_u"], 0.0)] if p["t_u"] > 1e-9 else []) + [
        (t1, p["u_peak"]), (t1 + p["u_dec"], U0)]
    ch: list[tuple[float, str, float]] = []
    for i in range(LEAN_STEPS):
        f = (i + 1) / LEAN_STEPS
        t = p["t_lean"] + p["lean_len"] * i / (LEAN_STEPS - 1)
        ch.append((t, "posture.ankle_angle", a0 + f * p["lean"]))
        if t < p["t_rel"]:          # the release below sets k from t_rel on
            ch.append((t, "posture.k_ankle", k0 * (1 - f * (1 - p["k_frac"]))))
    for i in range(REL_STEPS):
        f = 1.0 - (i + 1) / REL_STEPS
        t = p["t_rel"] + p["rel_len"] * i / (REL_STEPS - 1)
        ch.append((t, "posture.k_ankle", k0 * p["k_frac"] * f))
        ch.append((t, "posture.b_ankle", b0 * f))
    ins = [(n, p[a], p["t_in"], p["t_in"] + p["len_in"])
           for n, a in zip(NEURONS, ("amp1", "amp2", "amp3"))]
    return u0, ch, ins


def schedule(p: dict[str, float], a0: float) -> Schedule:
    u0, ch, ins = events(p, a0)
    # equal times: the loop applies changes sorted by time (stable), release rows last
    return Schedule(u0=tuple(u0),
                    changes=tuple(ParameterChange(t, k, v) for t, k, v in ch),
                    periodic=tuple(PeriodicInput((n,), a, 0.0, math.pi / 2, on, off)
                                   for n, a, on, off in ins))


def experiment_toml(p: dict[str, float], a0: float, name: str, note: str = "",
                    duration: float = CHECK_DURATION) -> str:
    u0, ch, ins = events(p, a0)
    r = repr
    head = "".join(f"# {line}\n" for line in note.splitlines())
    rows = [head + S.experiment_head(
        name, "quiet standing to the default's walking: a forward lean, a u0 course, brief "
        "inputs, the posture term released (scripts/initiation_robust.py)", duration,
        STAND_S) + f'''
[u0]
course = [{", ".join(f"[{r(t)}, {r(v)}]" for t, v in u0)}]''']
    for n, a, on, off in ins:
        rows.append(f'[[input]]\nneurons = ["{n}"]\namplitude = {r(a)}\nt_on = {r(on)}\n'
                    f't_off = {r(off)}')
    for t, k, v in sorted(ch, key=lambda c: c[0]):
        rows.append(f'[[change]]\nkey = "{k}"\nvalue = {r(v)}\nt = {r(t)}')
    return "\n".join(rows) + "\n"


# -- the standing starts and the reference cycle ----------------------------------------

def base_config(dt: float | None = None, config: str = "default"):
    cfg = load_config(config)
    cfg = dataclasses.replace(cfg, oscillator=dataclasses.replace(cfg.oscillator, u0=0.0),
                              posture=dataclasses.replace(cfg.posture, **S.POSTURE))
    if dt is not None:
        cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, dt=dt))
    return cfg


def standing_start(scheme: Scheme, cog_ahead: float = 0.0, dt: float | None = None,
                   stand_s: float = STAND_S, config: str = "default"):
    """(engine, controller, state after stand_s s of standing, its ankle set angle)."""
    cfg = base_config(dt, config)
    q, qd = S.standing_posture(cfg, cog_ahead)
    cfg = scheme.configure(S.standing_config(cfg, q, 0.0, S.POSTURE))
    eng, ctl = scheme.make_engine(cfg), NeuralController(cfg)
    st, _ = S.quiet_standing_state(cfg, eng, ctl, q, qd)
    r = simulate(eng, ctl, stand_s, state=st)
    if not r.success:
        raise RuntimeError(f"does not stand: {r.message}")
    st = r.final
    st.t, st.n_steps = 0.0, 0
    return eng, ctl, st, cfg.posture.ankle_angle


# -- one run and its score ---------------------------------------------------------------

def run_one(start, p, duration, ref, record_dt=0.01):
    eng, ctl, st, a0 = start
    r = simulate(eng, ctl, duration, state=st.copy(), schedule=schedule(p, a0),
                 record_dt=record_dt)
    return r, judge(r, duration, ref)


def judge(r, duration, ref) -> dict:
    """The run's score: progress (half the time up, half the steps up to 12) in [0, 1];
    2 + (1 - k / 15) when it is up at the end with the cycle reached k strides after the
    first toe-off (its periods within TOL of ``ref`` and staying there)."""
    t_end = float(r.t_fall) if r.t_fall is not None else float(r.t[-1])
    out = {"status": r.status, "t_end": t_end}
    t0 = first_toe_off(r) if len(r.contact_events) else math.nan
    out["t_first_toe_off"] = t0
    n = len(step_strikes(r, t0)) if math.isfinite(t0) else 0
    out["strikes"] = n
    score = 0.5 * t_end / duration + 0.5 * min(1.0, n / 12.0)
    if r.status == "completed":
        s = right_heel_strikes(r)
        periods = np.diff(s)
        k = (recovery(s[:-1], periods, t0, ref, TOL)
             if len(periods) and math.isfinite(t0) else None)
        out["strides_to_cycle"] = k
        out["last_period"] = float(periods[-1]) if len(periods) else None
        if k is not None:
            score = 2.0 + max(0.0, 1.0 - k / K_SCALE)
            after = s[:-1][s[:-1] >= t0]
            out["t_cycle_from_toe_off"] = float(after[k] - t0) if k < len(after) else None
    out["score"] = score
    return out


class Spreads:
    """N fixed spreads (common random numbers): cog_ahead and a relative factor per
    protocol number; spread 0 is the nominal one when ``nominal``."""

    def __init__(self, n: int, seed: int, nominal: bool = True):
        rng = np.random.default_rng(seed)
        self.cog = rng.uniform(-COG_SPREAD, COG_SPREAD, n)
        self.fac = 1.0 + rng.normal(0.0, TIME_SPREAD, (n, len(NAMES)))
        if nominal:
            self.cog[0], self.fac[0] = 0.0, 1.0
        self.n = n

    def apply(self, i: int, p: dict[str, float]) -> dict[str, float]:
        return {k: v * f for (k, v), f in zip(p.items(), self.fac[i])}


#: The settings of a check: name -> (scheme, dt, configuration, the standing start's lean
#: cog_ahead about which the spreads are drawn). MuJoCo's own contact (the ``mujoco``
#: configuration) does not stand 10 s from cog_ahead 0 or -10 mm with the posture term of
#: standing.POSTURE (it falls forward at 2.1-2.5 s, the knee term added or not); from -20 mm
#: it stands, swaying +-4 cm.
SETTINGS = {
    "coupled": ("mujoco coupled", Scheme(mode="coupled"), None, "default", 0.0),
    "reference": ("reference", Scheme(engine="reference"), None, "default", 0.0),
    "fine": ("mujoco coupled dt 0.125 ms", Scheme(mode="coupled"), 1.25e-4, "default", 0.0),
    "mujoco-contact": ("mujoco contact (config mujoco, cog_ahead -20 mm)",
                       Scheme(contact="mujoco"), None, "mujoco", -0.02),
    "mujoco-contact-fine": ("mujoco contact (config mujoco, cog_ahead -20 mm), dt 0.125 ms",
                            Scheme(contact="mujoco"), 1.25e-4, "mujoco", -0.02),
}


def check(p: dict[str, float], n: int, seed: int, out: Path,
          settings: tuple[str, ...] = ("coupled", "reference", "fine")) -> dict:
    """The protocol ``p`` over ``n`` spreads (seed ``seed``, no nominal among them) on
    each of ``settings`` (:data:`SETTINGS`), CHECK_DURATION s each; the nominal run's
    steps and APA on each."""
    sp = Spreads(n, seed, nominal=False)
    result = {"protocol": p, "spreads": {"n": n, "seed": seed, "cog_ahead_m": sp.cog.tolist(),
                                         "cog_spread_m": COG_SPREAD,
                                         "time_spread": TIME_SPREAD},
              "settings": []}
    for name, scheme, dt, config, cog0 in (SETTINGS[s] for s in settings):
        t0 = time.time()
        ref = steady_period(config, scheme, dt)
        nom_start = standing_start(scheme, cog0, dt, config=config)
        r, j = run_one(nom_start, p, CHECK_DURATION, ref)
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
            _, ji = run_one(standing_start(scheme, cog0 + sp.cog[i], dt, config=config),
                            sp.apply(i, p),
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
    args = ap.parse_args(argv)
    globals()["COG_SPREAD"] = args.cog_spread
    if args.wide:
        for k, v in (("u_peak", 12.0), ("u_dec", 6.0), ("amp1", 8.0), ("amp2", 8.0),
                     ("amp3", 8.0), ("rel_len", 2.0)):
            HI[NAMES.index(k)] = v
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.check:
        check(P.protocol_of(args.check), args.spreads, args.spread_seed, out,
              tuple(args.settings.split(",")))
        return 0
    label, scheme, dt, config, cog0 = SETTINGS[args.setting]
    ref = steady_period(config, scheme, dt)
    print(f"{config}'s steady period on {label}: {ref:.5f} s", flush=True)
    sp = Spreads(args.spreads, args.spread_seed)
    starts = [standing_start(scheme, cog0 + c, dt, config=config) for c in sp.cog]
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
            sp = Spreads(args.spreads, args.spread_seed + 1000 * g, nominal=False)
            starts = [standing_start(scheme, cog0 + c, dt, config=config) for c in sp.cog]

    def score(x, n=None):
        """Mean spread score; a protocol whose nominal run falls within 3 s is not spread
        (every spread is counted at the nominal's score: it saves 4 runs of a loser)."""
        if args.resample and n is None:
            redraw(len(evals))
        p = params(x)
        n = sp.n if n is None else n
        rows = []
        for i in range(n):
            _, j = run_one(starts[i], sp.apply(i, p), DURATION, ref, record_dt=0.05)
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
                                        "names": NAMES, "lo": LO.tolist(), "hi": HI.tolist(),
                                        "history": history,
                                        "best": {"score": best[0], "protocol": params(best[1])},
                                        "evaluations": evals})

    x0 = BOX.x_of(P.protocol_of(args.x0)) if args.x0 else np.full(len(NAMES), 0.5)
    best, history = P.search(score, BOX, x0, seed=args.seed, sigma=args.sigma,
                             popsize=args.popsize, generations=args.generations,
                             random=args.random, budget_min=args.budget_min,
                             on_random=on_random, on_generation=dump)
    p = params(best[1])
    write_text(out / "best.toml", experiment_toml(p, starts[0][3], "initiation-robust-found"))
    dump(best, history)
    print(f"best score {best[0]:.3f}: {p}; wrote {out / 'search.json'}, {out / 'best.toml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
