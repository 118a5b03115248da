"""The paper's claims, scored and ranked: ``taga-mj experiment scorecard``.

Every candidate configuration is run in each of :data:`SETTINGS` (MuJoCo native RK4 with
the switches held, first order at a switch, and the converged scheme, MuJoCo coupled RK4
with the switches located, the default) and scored on the claims of Taga (1995)
section 5 that a run can test, each fixed here before any run:

1. it walks :data:`WALK_S` s from list K (no fall; ``gait.run_metrics`` status walking);
2. every strike heel first (section 4.3: "heel strike", Fig. 3);
3. the global states in the order of Fig. 3;
4. it converges to a limit cycle: the stride-period CV of the steady strides below
   :data:`CV_MAX` (a limit cycle's strides repeat to 1e-4 on the located scheme; the held
   loop's grid jitter is about 0.05 %);
5. "robust against a small change in the initial conditions": at least
   :data:`PERTURBED_MIN` of :data:`IC_SEEDS` seeded perturbations of list K (sigma
   :data:`IC_SIGMA` rad on the angles, 10 sigma rad/s on the rates; the draws of
   :func:`taga_mj.studies.robustness.ic_run`) reach the same cycle (walk and a period within
   1 % of list K's); run in rounds of :data:`IC_ROUND` seeds, stopped for a candidate
   once the claim is out of reach (more than :data:`IC_FAILS_MAX` failed), except for
   the named and the ranged candidates, which run all seeds;
6-15. the five group ranges of section 5 (connections -50..+100 %, sensory inputs
   -15..+35 %, impedance -20..+50 %, rhythmic coefficients and time constants +-10 %),
   from list K and from the limit cycle, each met when the bisection of
   :func:`taga_mj.studies.robustness.bisect_side` walks at both of the paper's bounds.

The candidates: the default configuration of before (``q6-tuned``: q6 -10 %; the table
moved the default to the pair p_i3 = 8000, p_12 = 0.30, one of its walkers), the printed values (list K, and
each single change of list K known to reach their gait: u7 -1.0, y2 0.9884, theta1
1.741), and every configuration that walks 60 s in the readings and transcription
campaigns (:data:`WALKERS`: single misreadings and pairs, on either scheme; made by
:func:`walkers_from` from the campaigns' results, the commands in the file). Claims
1-5 are scored for every candidate in every setting (1-4 from one 60 s walk, 5 only
for a candidate that walks); the ranges (6-15), about 160 walks each, for the named
candidates and the :data:`N_RANGED` best of the rest by claims 1-5 (then the
perturbed fraction), and for :data:`EXTRA_RANGED` in :data:`EXTRA_SETTINGS`.
Candidates are ranked by the claims met, then the perturbed fraction, then how much of
the paper's ranges is covered.

Each job's result is written to OUT/runs/ as it finishes; ``--resume`` reads those
back. OUT/scorecard.json, .md and .csv hold the table.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from . import robustness as R
from ..analysis.gait import run_metrics
from ..files import save_json, write_text
from ..model.neural.controller import NeuralController
from ..sim.engines.factory import Scheme
from ..sim.simulate import simulate
from .pool import Workers
from .readings import READINGS
from .sweep import EXIT_INTERRUPTED

#: (name, words, scheme) of the settings: the scheme of every run of a candidate
#: (robustness.Setup's).
SETTINGS: tuple[tuple[str, str, Scheme], ...] = tuple(
    (name, scheme.words() + note, scheme) for name, note, scheme in (
        ("held", "", Scheme(mode="native", switching="held")),
        ("located", "", Scheme(mode="coupled", switching="located"))))
WALK_S = 60.0
CV_MAX = 1e-4
IC_SIGMA = 0.01
IC_SEEDS = 20
PERTURBED_MIN = 0.9
#: Claim 5 runs in rounds of IC_ROUND seeds and stops for a candidate once more than
#: IC_FAILS_MAX of them failed (the claim can no longer be met; the named and the
#: ranged candidates run all IC_SEEDS).
IC_ROUND = 5
IC_FAILS_MAX = round((1 - PERTURBED_MIN) * IC_SEEDS)
N_RANGED = 2
#: Also ranged, in the located setting only: the robust candidates (at least 18 of 20
#: perturbed starts) of other mechanisms than the two best (p_i3 = 8000, 8800), chosen
#: after the first run had scored claims 1-5 (docs/data/claims/scorecard.md).
EXTRA_RANGED: tuple[str, ...] = (
    "p_i4 20.0 -> 200.0", "p_i4 20.0 -> 220.0", "I_H 1.1399 -> 0.11399",
    "I_H 1.1399 -> 0.1399", "u_0 6.0 -> 5.0", "q_7 0.1 -> 1.0, thetadot_2 0.0 -> 1.0",
    "q_7 0.1 -> 1.1, thetadot_2 0.0 -> 1.0", "u_10 1.0 -> 11.0, q_7 0.1 -> 1.1",
    "q_7 0.1 -> 1.0, u_10 1.0 -> 11.0")
EXTRA_SETTINGS = ("located",)
#: The campaigns' walkers (single misreadings and pairs that walk 60 s).
WALKERS = Path(__file__).parent.parent / "data" / "scorecard_walkers.json"


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A configuration to score: ``config`` with ``sets``; ``origin`` says where it
    comes from (``q6-tuned``: the single change of q6 that walks, ``printed``, ``transcription``, ``transcription pair``,
    ``reading``) and ``found_by`` the settings whose campaign found it."""

    label: str
    config: str
    sets: tuple[str, ...]
    origin: str
    found_by: tuple[str, ...] = ()


NAMED: tuple[Candidate, ...] = (
    Candidate("q6-tuned (q6 = 2.7, -10 %)", "q6-tuned", (), "q6-tuned"),
    Candidate("printed values, list K", "paper", (), "printed"),
    Candidate("printed values, list K with u7 = -1.0", "paper", ("initial.u7=-1.0",),
              "printed"),
    Candidate("printed values, list K with y2 = 0.9884", "paper", ("initial.y2=0.9884",),
              "printed"),
    Candidate("printed values, list K with theta1 = 1.741", "paper",
              ("initial.theta1=1.741",), "printed"),
)


def walkers(path: Path = WALKERS) -> tuple[Candidate, ...]:
    """The campaigns' walkers of :data:`WALKERS`."""
    d = json.loads(Path(path).read_text())
    return tuple(Candidate(w["label"], "paper", tuple(w["sets"]), w["origin"],
                           tuple(w["found_by"])) for w in d["walkers"])


def walkers_from(results: Mapping[str, Path]) -> list[dict[str, Any]]:
    """The 60 s walkers of transcription (``transcriptions.json``) and readings
    (``readings.json``) results, by setting name: {setting: result file}. Each walker
    once, with the settings that found it."""
    found: dict[tuple[str, ...], dict[str, Any]] = {}

    def add(label, sets, origin, setting):
        key = tuple(sorted(sets))          # a pair in either order is one configuration
        w = found.setdefault(key, {"label": label, "sets": list(sets), "origin": origin,
                                   "found_by": []})
        w["found_by"].append(setting)

    def sets_of(m):
        return [f"{k}={m['value']!r}" for k in m["keys"]]

    for setting, path in results.items():
        d = json.loads(Path(path).read_text())
        if "misreadings" in d:
            for m in d["misreadings"]:
                if (m.get("stage2") or {}).get("status") == "walking":
                    add(f"{m['symbol']} {m['printed']} -> {m['misread']}", sets_of(m),
                        "transcription", setting)
            for p in d["pairs"]:
                if p["outcome"].get("status") == "walking":
                    a, b = p["a"], p["b"]
                    add(f"{a['symbol']} {a['printed']} -> {a['misread']}, "
                        f"{b['symbol']} {b['printed']} -> {b['misread']}",
                        sets_of(a) + sets_of(b), "transcription pair", setting)
        else:                                            # readings.json
            for r in d["rows"]:
                if r.get("confirm_status") == "walking":
                    over: dict[str, Any] = {}
                    for rd in READINGS:
                        over.update(dict(rd.levels)[r[rd.key]])
                    add(r["changed"], [f"{k}={v!r}" if not isinstance(v, str) else f"{k}={v}"
                                       for k, v in over.items()], "reading", setting)
    return list(found.values())


# -- jobs (module level: they run in worker processes) ------------------------------------

def setup_of(c: Candidate, setting: str) -> R.Setup:
    """The robustness setup of a candidate in a setting."""
    _, _, scheme = next(s for s in SETTINGS if s[0] == setting)
    return R.Setup(config=c.config, sets=c.sets, scheme=scheme)


def _walk(setup: R.Setup) -> dict[str, Any]:
    cfg = setup.load()
    res = simulate(setup.engine(cfg), NeuralController(cfg), WALK_S)
    m = run_metrics(res)
    keep = ("status", "speed_mps", "cycle_period_s", "cycle_period_cv", "n_strides",
            "heel_first", "state_sequence_ok")
    return {**{k: m.get(k) for k in keep}, "t_fall": res.t_fall}


def _state(setup: R.Setup):
    try:
        return R.limit_cycle_state(setup)
    except RuntimeError:
        return None


def job(j: tuple) -> Any:
    """One job: ("walk", setup), ("ic", ic_run args), ("state", setup), ("side",
    bisect_side args)."""
    kind, arg = j
    if kind == "walk":
        return _walk(arg)
    if kind == "ic":
        return R.ic_run(arg)
    if kind == "state":
        return _state(arg)
    return R.bisect_side(arg)


def _key(*parts: Any) -> str:
    return hashlib.sha1(json.dumps(parts, default=str).encode()).hexdigest()[:16]


class _Store:
    """The job results in OUT/runs/<key>.json, for --resume."""

    def __init__(self, out: Path, resume: bool):
        self.dir = out / "runs"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.resume = resume

    def get(self, key: str) -> Any:
        p = self.dir / f"{key}.json"
        return json.loads(p.read_text()) if self.resume and p.exists() else None

    def put(self, key: str, value: Any) -> None:
        save_json(self.dir / f"{key}.json", value)


def _phase(name, jobs_by_key, store, workers, say, t0, keep=True):
    """Run the jobs not in the store; returns {key: result}."""
    out = {k: store.get(k) for k in jobs_by_key} if keep else {}
    todo = [(k, j) for k, j in jobs_by_key.items() if out.get(k) is None]
    if todo:
        say(f"scorecard {name}: {len(todo)} jobs ({len(jobs_by_key) - len(todo)} done before)")
    # the generator is run to its end (a zip would leave it open, and closing it early
    # stops the workers)
    for i, r in enumerate(workers.ordered(job, [j for _, j in todo]), 1):
        k = todo[i - 1][0]
        out[k] = r
        if keep:
            store.put(k, r)
        if i % 10 == 0 or i == len(todo):
            say(f"[{time.perf_counter() - t0:6.0f} s] scorecard {name}: {i}/{len(todo)}")
    return out


# -- scoring ---------------------------------------------------------------------------------

def _range_met(row: Mapping[str, Any]) -> bool:
    return row["low"] <= row["paper_low"] and row["high"] >= row["paper_high"]


def _coverage(row: Mapping[str, Any]) -> float:
    """How much of the paper's range [lo, hi] the measured range covers (0..1)."""
    lo, hi = max(row["low"], row["paper_low"]), min(row["high"], row["paper_high"])
    return max(0.0, hi - lo) / (row["paper_high"] - row["paper_low"])


def score(entry: Mapping[str, Any]) -> dict[str, Any]:
    """The claims met by one candidate in one setting (None: not measured)."""
    w = entry["walk"]
    walks = w["status"] == "walking"
    cv = w.get("cycle_period_cv")
    p = entry.get("perturbed")
    claims = {"walks_60s": walks,
              "heel_first": bool(walks and w.get("heel_first")),
              "state_order": bool(walks and w.get("state_sequence_ok")),
              "limit_cycle": bool(walks and cv is not None and math.isfinite(cv)
                                  and cv < CV_MAX),
              # not measured (None) for a walker whose perturbed starts have not run
              "perturbed": (p >= PERTURBED_MIN if p is not None else None) if walks else False}
    ranges = entry.get("ranges")
    cover = None
    if ranges is not None:
        for r in ranges:
            claims[f"{r['start']}: {r['group']}"] = _range_met(r) if r["measured"] else False
        cover = sum(_coverage(r) for r in ranges if r["measured"])
    met = sum(1 for v in claims.values() if v)
    return {"claims": claims, "met": met, "of": len(claims), "coverage": cover}


def rank_key(entry: Mapping[str, Any]) -> tuple:
    s = entry["score"]
    return (-s["met"], -(entry.get("perturbed") or 0.0), -(s["coverage"] or 0.0))


def run(out: str | Path, *, jobs: int | None = None, resume: bool = False,
        candidates: Sequence[Candidate] | None = None, n_ranged: int = N_RANGED,
        settings: Iterable[str] | None = None, ranged: Sequence[str] = EXTRA_RANGED,
        range_settings: Iterable[str] = EXTRA_SETTINGS,
        progress: bool = True) -> dict[str, Any]:
    """Run (or resume) the scorecard in ``out``; returns what scorecard.json holds.
    ``ranged``: labels of candidates whose ranges are measured besides the named and the
    ``n_ranged`` best (in every setting), in the settings ``range_settings``."""
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)
    out = Path(out)
    t0 = time.perf_counter()
    cands = tuple(NAMED + walkers()) if candidates is None else tuple(candidates)
    # each configuration once: a campaign's walker that is a named candidate, or a pair
    # found in both orders, is kept where it first comes
    seen: set = set()
    cands = tuple(c for c in cands if (c.config, tuple(sorted(c.sets))) not in seen
                  and not seen.add((c.config, tuple(sorted(c.sets)))))
    names = tuple(s[0] for s in SETTINGS) if settings is None else tuple(settings)
    for c in cands:                       # a bad override is refused before any run
        for s in names:
            setup_of(c, s).load()
    store = _Store(out, resume)
    pairs = [(c, s) for c in cands for s in names]
    say(f"scorecard: {len(cands)} candidates x {len(names)} settings, {WALK_S:g} s walks "
        "from list K")
    with Workers(jobs) as workers:
        wk = {_key("walk", c.sets, c.config, s): ("walk", setup_of(c, s)) for c, s in pairs}
        walks = _phase("60 s walks", wk, store, workers, say, t0)
        entries = {}
        for c, s in pairs:
            entries[(c, s)] = {"walk": walks[_key("walk", c.sets, c.config, s)]}
        # claim 5 in rounds of IC_ROUND seeds: a candidate stops once more than
        # (1 - PERTURBED_MIN) of IC_SEEDS have failed (it can no longer meet the claim),
        # except the named ones, which run all IC_SEEDS
        ic: dict[str, Any] = {}

        def ic_key(c, s, k):
            return _key("ic", c.sets, c.config, s, IC_SIGMA, k)

        def open_(c, s, full):
            w = entries[(c, s)]["walk"]
            if w["status"] != "walking" or not w.get("cycle_period_s"):
                return False
            done = [ic[ic_key(c, s, k)] for k in range(IC_SEEDS) if ic_key(c, s, k) in ic]
            fails = sum(not r["same_cycle"] for r in done)
            return len(done) < IC_SEEDS and (full or fails <= IC_FAILS_MAX)

        def ic_rounds(which, full_for):
            while True:
                todo = {}
                for c, s in which:
                    if open_(c, s, c in full_for):
                        n = sum(ic_key(c, s, k) in ic for k in range(IC_SEEDS))
                        w = entries[(c, s)]["walk"]
                        for k in range(n, min(n + IC_ROUND, IC_SEEDS)):
                            todo[ic_key(c, s, k)] = ("ic", (IC_SIGMA, k, setup_of(c, s),
                                                           w["cycle_period_s"]))
                if not todo:
                    return
                ic.update(_phase("perturbed starts", todo, store, workers, say, t0))

        def settle_ic(which):
            for c, s in which:
                runs = [ic[ic_key(c, s, k)] for k in range(IC_SEEDS) if ic_key(c, s, k) in ic]
                e = entries[(c, s)]
                e["perturbed_n"] = len(runs)
                e["perturbed"] = (sum(r["same_cycle"] for r in runs) / len(runs)
                                  if runs else None)
                e["perturbed_stopped"] = bool(runs) and len(runs) < IC_SEEDS
                e["score"] = score(e)

        named = [c for c in cands if c in NAMED]
        ic_rounds(pairs, set(named))
        settle_ic(pairs)
        # the ranges: the named candidates and the N best of the rest (by claims 1-5)
        best = {}
        for c in cands:
            best[c] = min(rank_key(entries[(c, s)]) for s in names)
        rest = sorted((c for c in cands if c not in NAMED), key=lambda c: best[c])
        chosen = named + rest[:n_ranged]
        extra = [c for c in cands if c.label in set(ranged) and c not in chosen]
        rnames = tuple(s for s in range_settings if s in names)
        ic_rounds([(c, s) for c in chosen + extra for s in names], set(chosen + extra))
        settle_ic(pairs)
        rpairs = [(c, s) for c in chosen for s in names] + [(c, s) for c in extra
                                                             for s in rnames]
        rpairs = [(c, s) for c, s in rpairs if entries[(c, s)]["walk"]["status"] == "walking"]
        side_keys = {(c, s): {(g, side, start): _key("side", c.sets, c.config, s, g, side, start)
                              for g in R.GROUPS for start in R.STARTS
                              for side in ("low", "high")} for c, s in rpairs}
        need = {(c, s) for c, s in rpairs
                if any(store.get(k) is None for k in side_keys[(c, s)].values())}
        states = _phase("limit-cycle states", {_key("state", c.sets, c.config, s):
                                               ("state", setup_of(c, s)) for c, s in need},
                        store, workers, say, t0, keep=False)
        sj = {}                       # every side; those run before are read back
        for (c, s), keys in side_keys.items():
            st = states.get(_key("state", c.sets, c.config, s))
            for (g, side, start), k in keys.items():
                if (c, s) not in need or start == "list_K" or st is not None:
                    sj[k] = ("side", (g, side, start, setup_of(c, s), st))
        sides = _phase("group ranges", sj, store, workers, say, t0)
        for c, s in rpairs:
            rows = []
            for g in R.GROUPS:
                for start in R.STARTS:
                    lo = sides.get(side_keys[(c, s)][(g, "low", start)])
                    hi = sides.get(side_keys[(c, s)][(g, "high", start)])
                    ok = lo is not None and hi is not None
                    rows.append({"group": g, "start": start, "measured": ok,
                                 "low": lo["bound"] if ok else None,
                                 "high": hi["bound"] if ok else None,
                                 "paper_low": R.GROUPS[g][2][0], "paper_high": R.GROUPS[g][2][1],
                                 "runs": (len(lo["tried"]) + len(hi["tried"])) if ok else 0})
            entries[(c, s)]["ranges"] = rows
            entries[(c, s)]["score"] = score(entries[(c, s)])
    table = []
    for (c, s), e in entries.items():
        table.append({"label": c.label, "config": c.config, "sets": list(c.sets),
                      "origin": c.origin, "found_by": list(c.found_by), "setting": s,
                      **{k: v for k, v in e.items()}})
    table.sort(key=rank_key)
    return {"settings": [{"name": n, "words": w, **sc.as_dict(), "sets": list(sc.sets())}
                         for n, w, sc in SETTINGS if n in names],
            "walk_s": WALK_S, "cv_max": CV_MAX, "ic_sigma": IC_SIGMA, "ic_seeds": IC_SEEDS,
            "perturbed_min": PERTURBED_MIN, "n_ranged": n_ranged, "ranged": list(ranged),
            "range_settings": list(rnames),
            "horizon_s": R.Setup.horizon, "settle_s": R.Setup.settle,
            "candidates": len(cands), "table": table, "wall_s": time.perf_counter() - t0}


# -- tables --------------------------------------------------------------------------------

def _yn(v: Any) -> str:
    return "" if v is None else ("yes" if v else "no")


def _range_cell(e: Mapping[str, Any], start: str) -> str:
    rows = [r for r in e.get("ranges") or () if r["start"] == start]
    if not rows:
        return ""
    letter = {g: g.split("(")[1][0] for g in R.GROUPS}
    return " ".join(f"{letter[r['group']]}{'+' if _range_met(r) else '-'}"
                    if r["measured"] else f"{letter[r['group']]}?" for r in rows)


def _perturbed_cell(e: Mapping[str, Any]) -> str:
    p, n = e.get("perturbed"), e.get("perturbed_n")
    if p is None:
        return ""
    return (f"{round(p * n)} of {n}" + (" (stopped: the claim out of reach)"
                                        if e.get("perturbed_stopped") else ""))


def markdown(res: Mapping[str, Any]) -> str:
    """The ranked table (docs/claims.md, "The paper's claims, scored")."""
    lines = ["| rank | candidate | setting | claims met | walks 60 s | heel first, state order "
             "| stride CV | perturbed starts reaching the cycle | ranges from list K (c e f d b) "
             "| ranges from the cycle |", "|---|---|---|---|---|---|---|---|---|---|"]
    for i, e in enumerate(res["table"], 1):
        w, s = e["walk"], e["score"]
        walk = ("yes, %.3f m/s" % w["speed_mps"] if w["status"] == "walking"
                else f"{w['status']}" + (f" at {w['t_fall']:.3f} s" if w.get("t_fall") else ""))
        cv = w.get("cycle_period_cv")
        lines.append(
            f"| {i} | {e['label']} | {e['setting']} | {s['met']} of {s['of']} | {walk} | "
            f"{_yn(s['claims']['heel_first'])}, {_yn(s['claims']['state_order'])} | "
            f"{'' if cv is None or w['status'] != 'walking' else f'{100 * cv:.2g} %'} | "
            f"{_perturbed_cell(e)} | "
            f"{_range_cell(e, 'list_K')} | {_range_cell(e, 'limit_cycle')} |")
    return "\n".join(lines)


def counts(res: Mapping[str, Any]) -> dict[str, dict[str, int]]:
    """Per setting: candidates, walkers (claim 1), and how many meet each claim."""
    out: dict[str, dict[str, int]] = {}
    for e in res["table"]:
        c = out.setdefault(e["setting"], {"candidates": 0})
        c["candidates"] += 1
        for k, v in e["score"]["claims"].items():
            c[k] = c.get(k, 0) + bool(v)
    return out


def summary_markdown(res: Mapping[str, Any], top: int = 12) -> str:
    """The README's excerpt: the ``top`` best rows and every named candidate's rows
    (ranks as in the whole table), then the counts per setting."""
    named = {c.label for c in NAMED}
    keep = [i for i, e in enumerate(res["table"]) if i < top or e["label"] in named]
    whole = markdown(res).splitlines()
    lines = whole[:2] + [whole[2 + i] for i in keep]
    lines += ["", "| setting | candidates | walk 60 s | heel first | state order | stride CV "
              "< 0.01 % | perturbed >= 90 % |", "|---|---|---|---|---|---|---|"]
    for s, c in counts(res).items():
        lines.append(f"| {s} | {c['candidates']} | {c.get('walks_60s', 0)} | "
                     f"{c.get('heel_first', 0)} | {c.get('state_order', 0)} | "
                     f"{c.get('limit_cycle', 0)} | {c.get('perturbed', 0)} |")
    return "\n".join(lines)


def csv_text(res: Mapping[str, Any]) -> str:
    buf = io.StringIO()
    cols = ["rank", "label", "config", "sets", "origin", "found_by", "setting", "met", "of",
            "status", "t_fall", "speed_mps", "cycle_period_s", "cycle_period_cv", "heel_first",
            "state_sequence_ok", "perturbed", "perturbed_n"]
    wr = csv.writer(buf)
    groups = [(start, g) for g in R.GROUPS for start in R.STARTS]
    wr.writerow(cols + [f"{start} {g} {b}" for start, g in groups for b in ("low", "high")])
    for i, e in enumerate(res["table"], 1):
        w = e["walk"]
        row = [i, e["label"], e["config"], " ".join(e["sets"]), e["origin"],
               " ".join(e["found_by"]), e["setting"], e["score"]["met"], e["score"]["of"],
               w["status"], w.get("t_fall"), w.get("speed_mps"), w.get("cycle_period_s"),
               w.get("cycle_period_cv"), w.get("heel_first"), w.get("state_sequence_ok"),
               e.get("perturbed"), e.get("perturbed_n")]
        rr = {(r["start"], r["group"]): r for r in e.get("ranges") or ()}
        for key in groups:
            r = rr.get(key)
            row += [r["low"], r["high"]] if r else ["", ""]
        wr.writerow(["" if v is None else v for v in row])
    return buf.getvalue()


def main(out: Path, *, jobs: int | None = None, resume: bool = False) -> int:
    """``taga-mj experiment scorecard``: run, write OUT/scorecard.json, .md and .csv."""
    try:
        res = run(out, jobs=jobs, resume=resume)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    save_json(out / "scorecard.json", res)
    md = markdown(res)
    write_text(out / "scorecard.md", md + "\n")
    write_text(out / "scorecard.csv", csv_text(res))
    print(summary_markdown(res))
    print(f"wrote {out / 'scorecard.json'}, .md (the whole table: {len(res['table'])} rows), "
          f".csv ({res['wall_s']:.0f} s)")
    return 0
