"""A stop protocol from the default's limit cycle back to quiet standing, by CMA-ES over a
spread score (taga_mj/config/experiments/stop.toml).

    python scripts/stop_search.py --seed 1 --generations 60 --budget-min 40 \
        --out renders/stop-search                       # a search (x0: --x0 FILE.json)
    python scripts/stop_search.py --check renders/stop-search/search.json \
        --spreads 20 --spread-seed 99 --out renders/stop-check
    python scripts/stop_search.py --toml renders/stop-search/search.json   # stop.toml

Only descending commands: no push. The start: the default configuration
walked SETTLE s from list K on the scheme (the experiment's ``[start] from =
"limit_cycle"``); t = 0 there. The protocol is timed from t_0 = t_hs + ``phase`` T,
t_hs the first right heel strike after HS_AFTER s of the unperturbed walk from that
start and T its cycle period (both measured once per scheme):

- **u0 down**: u0 from the default's 6 at t_0 linearly to ``u_end`` at t_0 + ``u_len``,
  then held;
- **the posture term on** (:class:`taga_mj.config.params.PostureParams`, acting on each
  knee and ankle while its foot is on the ground): its set angles ``ankle_angle`` (an
  offset ``a_ankle`` from the quiet-standing ankle angle of studies/standing.py) and
  ``knee_angle`` at t_0, its gains k_ankle, b_ankle, k_knee, b_knee up to their values in
  P_STEPS equal steps from t_0 + ``t_post`` over ``post_len`` s;
- **brief constant inputs** ``amp_r``, ``amp_l`` (signed) to hip_flex_r and hip_flex_l
  over [t_0 + ``t_in``, t_0 + ``t_in`` + ``len_in``) (a command to shorten or lengthen
  the last swing, or bring the trailing foot alongside).

**The objective** (maximised; CMA-ES minimises its negative): the mean over N spreads
(the same N for every candidate, common random numbers from ``--spread-seed``) of a
per-run score, the run RUN_AFTER s long after t_0, read by
:func:`taga_mj.studies.stopping.measure`:

- it falls: 0.5 (t_fall - t_0) / RUN_AFTER, in [0, 0.5];
- it is up at the end: 1 + 0.5 / (1 + v / 0.05), v the pelvis's mean speed over the last
  2 s (walking on at 1.1 m/s scores about 1.02, at rest about 1.4), + 0.5 min(1, stood /
  10 s) (stood: from the last step to the end);
- it stands (``measure``'s ``stands``: no fall, 10 s after the last step, the pelvis
  below 0.02 m/s from a time on to the end): 2 + max(0, 1 - steps / 12) (steps after
  t_0; 6 steps, 3 strides, scores 2.5);
- with ``--tiebreak`` (the many protocols that stand in 2 steps tie at 2.83): a standing
  run scores TIEBREAK (1 - time to rest / RUN_AFTER) + TIEBREAK (1 - min(1, |stance| /
  1 m)) more (stance: the feet's mean x distance while it stands; sooner at rest, feet
  closer together).

A spread: ``phase`` + U(-PHASE_SPREAD, PHASE_SPREAD) (the stop onset's phase), every
other protocol number times (1 + N(0, TIME_SPREAD)). The nominal protocol is spread 0.
OUT/search.json keeps every evaluation; each search is reproducible from its seed and x0
(one process; only --budget-min depends on the wall clock).
"""

from __future__ import annotations

import argparse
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
from taga_mj.sim.simulate import settled_state, simulate
from taga_mj.studies import standing as S
from taga_mj.studies import protocols as P
from taga_mj.studies import stopping
from taga_mj.analysis.gait import cycle_period, right_heel_strikes

NAMES = ("phase", "u_len", "u_end", "t_post", "post_len", "k_ankle", "b_ankle", "a_ankle",
         "k_knee", "b_knee", "knee_angle", "amp_r", "amp_l", "t_in", "len_in")
LO = np.array([0.0, 0.05, -1.0, 0.0, 0.0, 0.0, 0.0, -0.3, 0.0, 0.0, -0.4, -6.0, -6.0,
               0.0, 0.05])
HI = np.array([1.0, 3.0, 3.0, 3.0, 1.0, 3000.0, 80.0, 0.3, 3000.0, 80.0, 0.0, 6.0, 6.0,
               2.0, 1.0])
NEURONS = ("hip_flex_r", "hip_flex_l")
U0 = 6.0                   # the default's tonic input
SETTLE = 20.0              # [s] from list K to the limit cycle (the experiment's settle)
HS_AFTER = 0.3             # [s]: t_hs is the first right heel strike after this
P_STEPS = 4
RUN_AFTER = 13.0           # [s] after t_0, search; --check runs CHECK_AFTER
CHECK_AFTER = 15.0
TIEBREAK = 0.05            # --tiebreak: the weight of each tie-breaking term
PHASE_SPREAD = 0.05        # [cycles], uniform
TIME_SPREAD = 0.01         # relative, normal, on every other protocol number


# -- the protocol ---------------------------------------------------------------------

#: The protocol's box.
BOX = P.Box(NAMES, LO, HI)


def params(x: np.ndarray) -> dict[str, float]:
    return BOX.params(x)


def stand_ankle_angle() -> float:
    """The quiet-standing ankle angle theta_shank - theta_foot of studies/standing.py."""
    q, _ = S.standing_posture(load_config("default"))
    th = q[S.B.TH]
    return float(th[S.B.SHANK_R] - th[S.B.FOOT_R])


def t_zero(p: dict[str, float], ref: dict) -> float:
    return ref["t_hs"] + p["phase"] * ref["period"]


def events(p: dict[str, float], ref: dict) -> tuple[list, list, list]:
    """(u0 course, changes [(t, key, value)], inputs [(neuron, amp, t_on, t_off)]),
    absolute times from the start."""
    t0 = t_zero(p, ref)
    u0 = [(0.0, U0), (t0, U0), (t0 + p["u_len"], p["u_end"])]
    ch: list[tuple[float, str, float]] = [
        (t0, "posture.ankle_angle", ref["a0"] + p["a_ankle"]),
        (t0, "posture.knee_angle", p["knee_angle"])]
    for i in range(P_STEPS):
        f = (i + 1) / P_STEPS
        t = t0 + p["t_post"] + (p["post_len"] * i / (P_STEPS - 1) if P_STEPS > 1 else 0.0)
        for k in ("k_ankle", "b_ankle", "k_knee", "b_knee"):
            ch.append((t, f"posture.{k}", f * p[k]))
    on = t0 + p["t_in"]
    ins = [(n, p[a], on, on + p["len_in"]) for n, a in zip(NEURONS, ("amp_r", "amp_l"))]
    return u0, ch, ins


def schedule(p: dict[str, float], ref: dict) -> Schedule:
    u0, ch, ins = events(p, ref)
    return Schedule(u0=tuple(u0),
                    changes=tuple(ParameterChange(t, k, v) for t, k, v in ch),
                    periodic=tuple(PeriodicInput((n,), a, 0.0, math.pi / 2, on, off)
                                   for n, a, on, off in ins if a != 0.0))


#: Where a stop is searched (--setting): name -> (scheme, configuration, the experiment
#: file's [engine] rows).
SETTINGS = {"coupled": (Scheme(mode="coupled"), "default", ""),
            "mujoco-contact": (Scheme(contact="mujoco"), "mujoco", '[engine]\ncontact = "mujoco"\n')}


def experiment_toml(p: dict[str, float], ref: dict, name: str = "stop", note: str = "",
                    duration: float | None = None, setting: str = "coupled") -> str:
    u0, ch, ins = events(p, ref)
    t0 = t_zero(p, ref)
    duration = float(round(t0 + CHECK_AFTER + 1.0)) if duration is None else duration
    r = repr
    head = "".join(f"# {line}\n" for line in note.splitlines())
    rows = [head + f'''name = "{name}"
description = "the {SETTINGS[setting][1]} configuration's limit cycle back to quiet standing: u0 down, the posture term on, brief hip inputs (scripts/stop_search.py)"
config = "{SETTINGS[setting][1]}"
duration = {duration!r}
measure = "stop"
{SETTINGS[setting][2]}[start]
from = "limit_cycle"
settle = {SETTLE!r}
[u0]
course = [{", ".join(f"[{r(t)}, {r(v)}]" for t, v in u0)}]''']
    for n, a, on, off in ins:
        if a != 0.0:
            rows.append(f'[[input]]\nneurons = ["{n}"]\namplitude = {r(a)}\nt_on = {r(on)}\n'
                        f't_off = {r(off)}')
    for t, k, v in sorted(ch, key=lambda c: c[0]):
        rows.append(f'[[change]]\nkey = "{k}"\nvalue = {r(v)}\nt = {r(t)}')
    return "\n".join(rows) + "\n"


# -- the start and its timing -----------------------------------------------------------

def limit_cycle_start(scheme: Scheme, dt: float | None = None,
                      config: str = "default") -> dict:
    """The engine, controller and state SETTLE s from list K of ``config`` on ``scheme``
    (the clock set to 0), and the timing of the walk on from there: t_hs, the cycle
    period."""
    cfg = load_config(config)
    if dt is not None:
        cfg = cfg.with_sim(dt=dt)
    cfg = scheme.configure(cfg)
    eng, ctl = scheme.make_engine(cfg), NeuralController(cfg)
    st = settled_state(eng, ctl, SETTLE, "default")
    st = st.copy()
    st.t, st.n_steps = 0.0, 0
    r = simulate(eng, ctl, 8.0, state=st.copy(), record_dt=0.05)
    s = right_heel_strikes(r)
    period = cycle_period(s)
    t_hs = float(s[s > HS_AFTER][0])
    return {"eng": eng, "ctl": ctl, "state": st, "t_hs": t_hs, "period": period,
            "a0": stand_ankle_angle()}


# -- one run and its score ---------------------------------------------------------------

def run_one(ref: dict, p: dict[str, float], after: float, record_dt: float = 0.02,
            tiebreak: bool = False):
    t0 = t_zero(p, ref)
    r = simulate(ref["eng"], ref["ctl"], t0 + after, state=ref["state"].copy(),
                 schedule=schedule(p, ref), record_dt=record_dt)
    return r, judge(r, t0, after, tiebreak)


def judge(r, t0: float, after: float, tiebreak: bool = False) -> dict:
    """The run's score (the module docstring) and its measures."""
    m = stopping.measure(r, t0)
    out = {k: m[k] for k in ("status", "t_end", "steps", "strides", "t_last_step", "t_rest",
                             "stood_s", "stands")}
    out["t0"] = t0
    if m["fell"]:
        score = 0.5 * min(1.0, max(0.0, m["t_end"] - t0) / after)
    else:
        sp = stopping.pelvis_speed(r)
        v = float(np.mean(sp[r.t >= r.t[-1] - 2.0]))
        out["v_end"] = v
        score = 1.0 + 0.5 / (1.0 + v / 0.05) + 0.5 * min(1.0, m["stood_s"] / stopping.STAND_S)
        if m["stands"]:
            score = 2.0 + max(0.0, 1.0 - m["steps"] / 12.0)
            out["standing"] = m.get("standing")
            out["time_to_rest_s"] = m["time_to_rest_s"]
            if tiebreak:
                stance = abs((m.get("standing") or {}).get("stance_m", 1.0))
                score += TIEBREAK * (max(0.0, 1.0 - m["time_to_rest_s"] / after)
                                     + max(0.0, 1.0 - stance))
    out["score"] = score
    return out


class Spreads:
    """N fixed spreads (common random numbers): a phase shift and a relative factor per
    other protocol number; spread 0 is the nominal one when ``nominal``."""

    def __init__(self, n: int, seed: int, nominal: bool = True):
        rng = np.random.default_rng(seed)
        self.dphase = rng.uniform(-PHASE_SPREAD, PHASE_SPREAD, n)
        self.fac = 1.0 + rng.normal(0.0, TIME_SPREAD, (n, len(NAMES)))
        if nominal:
            self.dphase[0], self.fac[0] = 0.0, 1.0
        self.n = n

    def apply(self, i: int, p: dict[str, float]) -> dict[str, float]:
        out = {k: v * f for (k, v), f in zip(p.items(), self.fac[i])}
        out["phase"] = p["phase"] + self.dphase[i]
        return out


def check(p: dict[str, float], n: int, seed: int, out: Path, mujoco_contact: bool,
          only_coupled: bool = False, dt: float | None = None) -> dict:
    """The protocol ``p`` over ``n`` spreads (seed ``seed``, no nominal among them), and
    nominal, on MuJoCo coupled, the reference engine and (``mujoco_contact``) MuJoCo's own
    contact (native, the "mujoco" configuration), CHECK_AFTER s after t_0 each; on each,
    t_0 is timed from that walk's own right heel strike and period."""
    sp = Spreads(n, seed, nominal=False)
    result = {"protocol": p, "spreads": {"n": n, "seed": seed, "dphase": sp.dphase.tolist(),
                                         "phase_spread": PHASE_SPREAD,
                                         "time_spread": TIME_SPREAD},
              "check_after_s": CHECK_AFTER, "settings": []}
    settings = [("mujoco coupled", Scheme(mode="coupled"), "default"),
                ("reference", Scheme(engine="reference"), "default")]
    if only_coupled:
        settings = settings[:1]
    if mujoco_contact:      # the configuration whose walk MuJoCo's own contact carries
        settings.append(("mujoco contact, config mujoco", Scheme(contact="mujoco"), "mujoco"))
    for name, scheme, config in settings:
        t_start = time.time()
        ref = limit_cycle_start(scheme, dt, config=config)
        name = name if dt is None else f"{name}, dt {dt * 1e3:g} ms"
        _, nominal = run_one(ref, p, CHECK_AFTER)
        runs = []
        for i in range(n):
            _, ji = run_one(ref, sp.apply(i, p), CHECK_AFTER, record_dt=0.05)
            runs.append(ji)
            print(f"  {name} spread {i}: {ji['status']} {ji['t_end']:.2f} s, steps "
                  f"{ji['steps']}, stands {ji['stands']}", flush=True)
        ok = [x["stands"] for x in runs]
        row = {"setting": name, "scheme": scheme.as_dict(), "config": config, "t_hs": ref["t_hs"],
               "period_s": ref["period"], "nominal": nominal, "runs": runs,
               "stood": int(sum(ok)), "fraction": float(np.mean(ok)),
               "fell": int(sum(x["status"] != "completed" for x in runs)),
               "steps_of_standing": [x["steps"] for x in runs if x["stands"]],
               "wall_s": time.time() - t_start}
        result["settings"].append(row)
        print(f"{name}: nominal {nominal['status']} {nominal['t_end']:.2f} s steps "
              f"{nominal['steps']} stands {nominal['stands']}; spreads stand {sum(ok)}/{n}",
              flush=True)
        save_json(out / "stop-check.json", result)
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    P.add_arguments(ap, sigma=0.25, spreads=4, out="renders/stop-search",
                    check_file="stop-check.json")
    ap.add_argument("--mujoco-contact", action="store_true",
                    help="--check: MuJoCo's own contact too")
    ap.add_argument("--phase-spread", type=float, default=PHASE_SPREAD,
                    help="half-width of the uniform onset phase spread [cycles]")
    ap.add_argument("--time-spread", type=float, default=TIME_SPREAD,
                    help="SD of the relative spread of every other protocol number")
    ap.add_argument("--dt", type=float, default=None,
                    help="--check at this step [s] (a finer step: is it the model's result?)")
    ap.add_argument("--only-coupled", action="store_true",
                    help="--check: MuJoCo coupled only")
    ap.add_argument("--without", default="", metavar="PARTS",
                    help="--check: the protocol without these parts (comma-separated: "
                         "inputs, knee, ankle; an ablation)")
    ap.add_argument("--toml", default=None, metavar="SEARCH_JSON",
                    help="write the best protocol of a search.json as OUT/stop.toml")
    ap.add_argument("--note", default="", help="--toml: the comment header")
    ap.add_argument("--setting", choices=tuple(SETTINGS), default="coupled",
                    help="the search's (and --toml's) scheme and configuration: MuJoCo "
                         "coupled with the default, or MuJoCo's own contact with mujoco")
    ap.add_argument("--tiebreak", action="store_true",
                    help="add the tie-breaking terms to standing runs (sooner at rest, feet "
                         "closer together; the module docstring)")
    args = ap.parse_args(argv)
    globals()["PHASE_SPREAD"], globals()["TIME_SPREAD"] = args.phase_spread, args.time_spread
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    if args.check:
        p = dict(P.protocol_of(args.check))
        for part in filter(None, args.without.split(",")):
            zero = {"inputs": ("amp_r", "amp_l"), "knee": ("k_knee", "b_knee"),
                    "ankle": ("k_ankle", "b_ankle")}[part]
            p.update(dict.fromkeys(zero, 0.0))
        check(p, args.spreads, args.spread_seed, out, args.mujoco_contact, args.only_coupled,
              args.dt)
        return 0
    if args.toml:
        scheme, config, _ = SETTINGS[args.setting]
        ref = limit_cycle_start(scheme, config=config)
        write_text(out / "stop.toml", experiment_toml(P.protocol_of(args.toml), ref,
                                                      note=args.note, setting=args.setting))
        print(f"wrote {out / 'stop.toml'}")
        return 0
    scheme, config, _ = SETTINGS[args.setting]
    ref = limit_cycle_start(scheme, config=config)
    print(f"limit cycle of {config} on {scheme.words()}: t_hs {ref['t_hs']:.4f} s, period "
          f"{ref['period']:.5f} s", flush=True)
    sp = Spreads(args.spreads, args.spread_seed)
    evals: list[dict] = []

    def score(x, n=None):
        """Mean spread score; a protocol whose nominal run falls within 2 s of t_0 is
        not spread (every spread counted at the nominal's score)."""
        p = params(x)
        n = sp.n if n is None else n
        rows = []
        for i in range(n):
            _, j = run_one(ref, sp.apply(i, p), RUN_AFTER, tiebreak=args.tiebreak)
            rows.append(j)
            if i == 0 and j["status"] != "completed" and j["t_end"] - j["t0"] < 2.0:
                break
        f = float(np.mean([j["score"] for j in rows] + [rows[0]["score"]] * (n - len(rows))))
        evals.append({"protocol": p, "score": f, "runs": rows})
        return f

    def dump(best, history):
        save_json(out / "search.json", {
            "seed": args.seed, "spreads": args.spreads, "spread_seed": args.spread_seed,
            "sigma": args.sigma, "popsize": args.popsize, "x0": args.x0,
            "tiebreak": args.tiebreak,
            "random": args.random, "t_hs": ref["t_hs"], "period": ref["period"],
            "names": NAMES, "lo": LO.tolist(), "hi": HI.tolist(), "history": history,
            "best": {"score": best[0], "protocol": params(best[1])}, "evaluations": evals})

    def on_random(k, f, best):
        j = evals[-1]["runs"][0]
        print(f"random {k}: {f:.3f} ({j['status']} {j['t_end']:.2f} s, steps "
              f"{j['steps']}) best {best:.3f}", flush=True)

    x0 = BOX.x_of(P.protocol_of(args.x0)) if args.x0 else np.full(len(NAMES), 0.5)
    best, history = P.search(score, BOX, x0, seed=args.seed, sigma=args.sigma,
                             popsize=args.popsize, generations=args.generations,
                             random=args.random, budget_min=args.budget_min,
                             on_random=on_random, on_generation=dump)
    dump(best, history)
    print(f"best score {best[0]:.3f}: {params(best[1])}; wrote {out / 'search.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
