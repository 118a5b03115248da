"""CMA-ES over an 11-number initiation protocol from quiet standing (exploration).

How docs/data/initiation/initiation-first-found.toml was found (docs/initiation.md, "Quiet standing")::

    python scripts/initiation_search.py --seed 7 --generations 11 --out renders/initiation
    python scripts/initiation_search.py --seed 11 --spread 4 --start docs/... (robust score)

The standing start is taga_mj.studies.standing's, with the posture term's ankles
(standing.POSTURE), stood 3 s. A protocol, from t = 0:
- u0 ramped linearly from 0 to ``u_end`` over ``t_ramp`` s;
- the posture term released in three equal steps from ``t_rel`` over ``rel_len`` s;
- constant inputs ``amp``, ``amp2``, ``amp3`` to hip_flex_l, hip_ext_r and knee_flex_l
  over [t_in, t_in + len_in);
- a forward push of ``push`` N s on the HAT over 0.2 s from ``t_push``.

Each candidate walks 20 s on MuJoCo coupled (the default scheme). Its score is minus
the time it stood up, less 10 for a completed run with a stride CV below 1e-3 (less 5
otherwise). With ``--spread N`` the score is the mean over the candidate and N copies
with a 1 % normal spread of its numbers (the same spread for every candidate).

The search is seeded from the best of a random search (``X0``). It writes OUT/search.json
(every generation's best) and OUT/best.toml (the best protocol as an experiment file).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import cma
import numpy as np

from taga_mj.analysis.gait import run_metrics
from taga_mj.config.load import load_config
from taga_mj.files import save_json, write_text
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.schedule import ParameterChange, PeriodicInput, Pulse, Schedule
from taga_mj.sim.simulate import simulate
from taga_mj.studies import standing as S

NAMES = ("t_ramp", "t_rel", "rel_len", "amp", "t_in", "len_in", "push", "t_push", "u_end",
         "amp2", "amp3")
LO = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0, 5.0, 0.0, 0.0])
HI = np.array([2.0, 2.0, 1.5, 6.0, 1.0, 0.6, 40.0, 1.0, 7.0, 6.0, 6.0])
#: The best of about 100 random protocols (walked 4 strides, fell at 5.07 s).
X0 = np.array([0.991, 1.503, 0.138, 0.828, 0.932, 0.484, 8.02, 0.016, 6.276, 0.5, 0.5])
NEURONS = ("hip_flex_l", "hip_ext_r", "knee_flex_l")
PUSH_S = 0.2
DURATION = 20.0
STAND_S = 3.0


def standing_start():
    """The engine, controller and state after STAND_S s of quiet standing (clock at 0)."""
    base = load_config("default")
    cfg = dataclasses.replace(base, oscillator=dataclasses.replace(base.oscillator, u0=0.0),
                              posture=dataclasses.replace(base.posture, **S.POSTURE))
    q, qd = S.standing_posture(cfg)
    cfg = S.standing_config(cfg, q, 0.0, S.POSTURE)
    eng, ctl = Scheme(mode="coupled").make_engine(cfg), NeuralController(cfg)
    st, _ = S.quiet_standing_state(cfg, eng, ctl, q, qd)
    st = simulate(eng, ctl, STAND_S, state=st).final
    st.t, st.n_steps = 0.0, 0
    return eng, ctl, st


def protocol(x: np.ndarray) -> tuple[dict[str, float], Schedule]:
    """The protocol of the normalised numbers ``x`` (each in [0, 1])."""
    p = dict(zip(NAMES, (LO + np.clip(x, 0, 1) * (HI - LO)).tolist()))
    ch = []
    for k in range(3):
        f = 1.0 - (k + 1) / 3
        t = p["t_rel"] + p["rel_len"] * k / 2
        ch += [ParameterChange(t, "posture.k_ankle", S.POSTURE["k_ankle"] * f),
               ParameterChange(t, "posture.b_ankle", S.POSTURE["b_ankle"] * f)]
    inputs = tuple(PeriodicInput((n,), p[a], 0.0, math.pi / 2, p["t_in"], p["t_in"] + p["len_in"])
                   for n, a in zip(NEURONS, ("amp", "amp2", "amp3")))
    return p, Schedule(u0=((0.0, 0.0), (p["t_ramp"], p["u_end"])), changes=tuple(ch),
                       periodic=inputs,
                       pulses=(Pulse("hat", p["t_push"], p["t_push"] + PUSH_S,
                                     p["push"] / PUSH_S, 0.0, 0.0),))


def score(start, x: np.ndarray) -> tuple[float, str, dict]:
    eng, ctl, st = start
    _, sch = protocol(x)
    r = simulate(eng, ctl, DURATION, state=st.copy(), schedule=sch)
    m = run_metrics(r, transient=10.0)
    f = -float(r.t[-1])
    if r.status == "completed":
        cv = m.get("cycle_period_cv")
        f -= 10.0 if (cv is not None and cv < 1e-3) else 5.0
    return f, r.status, {k: m.get(k) for k in ("speed_mps", "cycle_period_s",
                                               "cycle_period_cv")}


def experiment_toml(p: dict[str, float]) -> str:
    """The protocol as an experiment file (start.from = "standing")."""
    r = repr
    rows = [S.experiment_head("initiation-found", "quiet standing to walking with a protocol "
                              "of scripts/initiation_search.py", DURATION, STAND_S) + f'''
[u0]
course = [[0.0, 0.0], [{r(p["t_ramp"])}, {r(p["u_end"])}]]
[[push]]
segment = "hat"
force = [{r(p["push"] / PUSH_S)}, 0.0]
length = {PUSH_S!r}
at = {r(p["t_push"])}''']
    for n, a in zip(NEURONS, ("amp", "amp2", "amp3")):
        rows.append(f'''[[input]]
neurons = ["{n}"]
amplitude = {r(p[a])}
t_on = {r(p["t_in"])}
t_off = {r(p["t_in"] + p["len_in"])}''')
    for k in range(3):
        f = 1.0 - (k + 1) / 3
        t = p["t_rel"] + p["rel_len"] * k / 2
        for key, v in (("posture.k_ankle", S.POSTURE["k_ankle"] * f),
                       ("posture.b_ankle", S.POSTURE["b_ankle"] * f)):
            rows.append(f'[[change]]\nkey = "{key}"\nvalue = {r(v)}\nt = {r(t)}')
    return "\n".join(rows) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--generations", type=int, default=11)
    ap.add_argument("--popsize", type=int, default=10)
    ap.add_argument("--sigma", type=float, default=0.15)
    ap.add_argument("--spread", type=int, default=0, help="score over N 1 %% spread copies too")
    ap.add_argument("--out", default="renders/initiation", metavar="DIR")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = standing_start()

    def f(x):
        rng = np.random.default_rng(12345)
        fs = [score(start, x)[0]] + [score(start, x * (1 + rng.normal(0, 0.01, x.size)))[0]
                                     for _ in range(args.spread)]
        return float(np.mean(fs))

    es = cma.CMAEvolutionStrategy((X0 - LO) / (HI - LO), args.sigma,
                                  {"bounds": [0, 1], "popsize": args.popsize,
                                   "seed": args.seed, "verbose": -9})
    history, best = [], (math.inf, None)
    for g in range(args.generations):
        xs = es.ask()
        fs = [f(x) for x in xs]
        es.tell(xs, fs)
        i = int(np.argmin(fs))
        if fs[i] < best[0]:
            best = (fs[i], xs[i])
        p, _ = protocol(xs[i])
        history.append({"generation": g, "best_score": fs[i], "protocol": p})
        print(f"generation {g}: best {fs[i]:.3f} (overall {best[0]:.3f})", flush=True)
    p, _ = protocol(best[1])
    s, status, m = score(start, best[1])
    save_json(out / "search.json", {"seed": args.seed, "spread": args.spread,
                                    "history": history, "best": {"score": best[0],
                                                                 "protocol": p,
                                                                 "status": status, **m}})
    write_text(out / "best.toml", experiment_toml(p))
    print(f"best: {status}, {m}; wrote {out / 'search.json'}, {out / 'best.toml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
