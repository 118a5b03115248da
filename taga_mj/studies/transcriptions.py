"""Every transcription doubt of lists J and K: ``taga-mj experiment transcriptions``.

The appendix of Taga (1995) that taga-mj reads is a text transcription. For every printed number of lists J(a)-(f) and K(a)-(b) this runs the
published values (configuration ``paper``) with that one number misread in each way
a transcription misreads a number, and reports which misreadings make the published
values walk 60 s from list K, then which pairs of the leading candidates do.

**The table** (:data:`TOKENS`, the one home of it): each printed number as the token
string printed in the paper (``"1.1399"``, ``"0.0933"``, ``"1/32"``, ``"-2.0"``), the
list it is printed in, the symbol printed beside it, the configuration keys
(``group.name`` of :mod:`taga_mj.config.params`) it sets and how the token becomes the value
(``value``: the number itself; ``reciprocal``: the time constants, printed ``1/x``,
of which only ``x`` is misread). The errata decide the keys: J(a)'s second "l_t" is
``body.I_t`` (reading thigh_inertia), J(b)'s second "tau_i" is ``oscillator.tau_prime_limb``
(reading tau_limb_line), e1-e3 are ``muscle.eps1..3`` (reading epsilons). A number printed once for
several connections sets every field that holds it: J(c)'s ``w0 = -1.0`` of the
eight hip and knee connections sets ``connections.w_hip_lr`` and
``connections.w_knee_lr`` together (a misreading of that one printed number changes
both). ``paper_config()`` is reproduced exactly by the table (tested). The numbers of
the equations (0.5760 of eq. 12, 0.9948 of eq. 28) and the index ranges ("i = 3, 14")
are not in lists J and K and are not misread here.

**The misreadings** of a token string (:func:`misreadings`): each digit one up or one
down (0..9 only), each digit dropped, each digit doubled, each two neighbouring digits
(adjacent characters, not across the decimal point) swapped, the decimal point moved
one place left or right (a leading or trailing 0 added where needed; a token without
a point has it after its last digit), the sign lost or gained. They are deduplicated
by value (one run per distinct value, every kind that gives it recorded) and the
printed value itself is left out (dropping the last 0 of "1000.0" reads the same
number). A value that the configuration refuses (:class:`~taga_mj.errors.ConfigError`:
a negative mass, a foot angle beyond pi, 1/0) is listed as refused, not run.

**The campaign**, each stage a sweep (:func:`taga_mj.studies.sweep.run_sweep`: every run
written atomically as it finishes, ``--jobs``, ``--resume``; Ctrl-C keeps the finished
runs and exits with status 130) in its own folder under ``OUT``:

1. ``OUT/stage1``: every misreading that is not refused, ``paper`` plus that one
   change, walked :data:`SHORT_S` s from list K (the published values fall at
   t = 1.233 s). A *survivor* neither fell nor diverged.
2. ``OUT/stage2``: every survivor walked :data:`LONG_S` s. A *walker* is a run of
   status ``walking`` (:func:`taga_mj.analysis.gait.gait_metrics`: no fall in 60 s, not
   stalled, strides after the 10 s transient).
3. ``OUT/stage3``: every pair of two of the :data:`N_LEAD` leading candidates (the
   stage-2 runs ranked by :func:`lead_rank`: walkers first, then the longest
   survivors; two misreadings of the same number excluded) walked 60 s.

The engine is the default one (MuJoCo native, RK4, the paper's contact) unless
:func:`run` is given another. ``sets`` (``--set group.name=value`` on the command
line) are applied to every run of every stage before the misreading (e.g.
``--set sim.dt=0.000125``, or a later ``sim.*`` setting), so the whole campaign
can be rerun under other simulation settings; they are part of each stage's task,
so a resume under other settings is refused.

Outputs: ``OUT/transcriptions.json`` (the table, every misreading and its outcomes,
the pairs, the counts, the wall time), ``OUT/transcriptions.csv`` (one row per
misreading), ``OUT/transcriptions_pairs.csv`` and ``OUT/transcriptions.md`` (the
counts, every 60 s walker, the pairs).
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..config.load import load_config
from ..config.params import Config, apply_overrides
from ..errors import ConfigError
from ..files import save_json, write_text
from ..sim.engines.factory import Scheme
from .pool import Point
from .sweep import EXIT_INTERRUPTED, Sweep, WalkTask, read_run, run_sweep

#: Stage 1 walk [s] (the published values fall at 1.233 s).
SHORT_S = 4.0
#: Stage 2 and 3 walk [s].
LONG_S = 60.0
#: How many of the stage-2 runs lead to stage 3 (their pairs).
N_LEAD = 10

# -- the printed numbers of lists J and K -------------------------------------------


@dataclass(frozen=True)
class Printed:
    """One printed number of lists J and K.

    ``text`` is the number as printed (``"1/32"`` for a time constant), ``keys`` the
    configuration keys it sets, ``how`` how the token becomes the value
    (``"value"`` or ``"reciprocal"``: ``1/x``, only ``x`` misread)."""

    list: str
    symbol: str
    text: str
    keys: tuple[str, ...]
    how: str = "value"

    @property
    def part(self) -> str:
        """The misread part of the token (``"32"`` of ``"1/32"``)."""
        return self.text[2:] if self.how == "reciprocal" else self.text

    def full(self, part: str) -> str:
        """The printed token with ``part`` in place of :attr:`part`."""
        return f"1/{part}" if self.how == "reciprocal" else part

    def value_of(self, part: str) -> float:
        """The configuration value that the token part ``part`` reads as; ZeroDivisionError
        for ``1/0``."""
        x = float(part)
        return 1.0 / x if self.how == "reciprocal" else x

    @property
    def value(self) -> float:
        """The printed value."""
        return self.value_of(self.part)


def _j(lst: str, pairs: Iterable[tuple[str, str, Any]], how: str = "value") -> list[Printed]:
    out = []
    for symbol, text, keys in pairs:
        keys = (keys,) if isinstance(keys, str) else tuple(keys)
        out.append(Printed(lst, symbol, text, keys, how))
    return out


#: Every printed number of lists J(a)-(f) and K(a)-(b), in the order printed.
TOKENS: tuple[Printed, ...] = tuple(
    _j("J(a)", [
        ("m_H", "38.0", "body.m_H"), ("l_H1", "0.4", "body.l_H1"),
        ("l_H2", "0.3", "body.l_H2"), ("I_H", "1.1399", "body.I_H"),
        ("m_p", "10.0", "body.m_p"), ("l_p", "0.1", "body.l_p"), ("I_p", "0.05", "body.I_p"),
        ("m_t", "7.0", "body.m_t"), ("l_t", "0.2", "body.l_t"),
        ("l_t (I_t, reading thigh_inertia)", "0.0933", "body.I_t"), ("m_s", "3.0", "body.m_s"),
        ("l_s", "0.2", "body.l_s"), ("I_s", "0.0399", "body.I_s"),
        ("m_f", "1.0", "body.m_f"), ("l_f1", "0.08", "body.l_f1"),
        ("l_f2", "0.12", "body.l_f2"), ("l_f3", "0.10", "body.l_f3"),
        ("alpha_1", "1.22", "body.alpha1"), ("alpha_2", "2.44", "body.alpha2"),
        ("I_f", "0.0032", "body.I_f"),
        ("k_1", "1000.0", "passive.k1"), ("k_2", "500.0", "passive.k2"),
        ("b_1", "10.0", "passive.b1"), ("b_2", "1.0", "passive.b2"),
        ("b_3", "100.0", "passive.b3"), ("b_4", "1000.0", "passive.b4"),
        ("e_1 (eps_1, reading epsilons)", "1.0", "muscle.eps1"),
        ("e_2 (eps_2, reading epsilons)", "0.5", "muscle.eps2"),
        ("e_3 (eps_3, reading epsilons)", "1.0", "muscle.eps3"),
        ("g", "9.8", "body.g"), ("k_g", "30000.0", "ground.k_g"),
        ("b_g", "1000.0", "ground.b_g"),
    ])
    + _j("J(b)", [
        ("tau_1 = tau_2", "1/32", "oscillator.tau_trunk"),
        ("tau_i (i = 3, 14)", "1/18", "oscillator.tau_limb"),
        ("tau'_1 = tau'_2", "1/2.656", "oscillator.tau_prime_trunk"),
        ("tau_i (tau'_i, reading tau_limb_line)", "1/1.494", "oscillator.tau_prime_limb"),
    ], how="reciprocal")
    + _j("J(b)", [
        ("w0_{2i-1,2i} = w0_{2i,2i-1}", "-2.0", "oscillator.w_flex_ext"),
        ("beta", "2.5", "oscillator.beta"), ("u_0", "6.0", "oscillator.u0"),
    ])
    + _j("J(c)", [
        ("w0_35 = ... = w0_108 (hips and knees)", "-1.0",
         ("connections.w_hip_lr", "connections.w_knee_lr")),
        ("w0_1113 = ... = w0_1412 (ankles)", "-0.2", "connections.w_ankle_lr"),
        ("w0_24 = w0_26", "1.0", "connections.w_trunk_hip"),
        ("w_1", "0.1", "connections.w1"), ("w_2", "0.2", "connections.w2"),
    ])
    + _j("J(d)", [(f"p_{i}", t, f"rhythmic.p{i}") for i, t in enumerate(
        ("5.0", "10.0", "4.0", "2.0", "15.0", "4.0", "3.0", "2.0", "15.0", "8.0", "2.0",
         "3.0", "2.0", "8.0", "1.5", "12.0", "1.0", "7.0"), 1)])
    + _j("J(e)", [(f"q_{i}", t, f"sensory.q{i}") for i, t in enumerate(
        ("6.0", "0.9", "1.5", "1.5", "3.0", "3.0", "0.1", "0.2"), 1)])
    + _j("J(f)", [(f"p_i{i}", t, f"impedance.pi{i}") for i, t in enumerate(
        ("500.0", "10.0", "800.0", "20.0", "150.0", "10.0", "10.0"), 1)])
    + _j("K(a)", [
        ("x_2", "1.000", "initial.x2"), ("y_2", "0.984", "initial.y2"),
        ("xdot_2", "0.7", "initial.dx2"), ("ydot_2", "0.0", "initial.dy2"),
        ("theta_1", "1.714", "initial.theta1"), ("theta_2", "1.588", "initial.theta2"),
        ("theta_3", "0.653", "initial.theta3"), ("theta_4", "1.618", "initial.theta4"),
        ("theta_5", "1.418", "initial.theta5"), ("theta_6", "1.623", "initial.theta6"),
        ("theta_7", "0.543", "initial.theta7"), ("theta_8", "0.984", "initial.theta8"),
        ("thetadot_1", "0.0", "initial.dtheta1"), ("thetadot_2", "0.0", "initial.dtheta2"),
        ("thetadot_3", "-1.0", "initial.dtheta3"), ("thetadot_4", "1.0", "initial.dtheta4"),
        ("thetadot_5", "-5.0", "initial.dtheta5"), ("thetadot_6", "2.0", "initial.dtheta6"),
        ("thetadot_7", "-8.0", "initial.dtheta7"), ("thetadot_8", "0.0", "initial.dtheta8"),
    ])
    + _j("K(b)", [(f"u_{i}", t, f"initial.u{i}") for i, t in enumerate(
        ("1.0", "-1.0", "-1.0", "1.0", "1.0", "1.0", "1.0", "-1.0", "-1.0", "1.0", "1.0",
         "-1.0", "1.0", "-1.0"), 1)]
       + [("v_i (i = 1, 14)", "1.0", "initial.v")])
)


# -- the misreadings of a token -------------------------------------------------------

def _split(text: str) -> tuple[str, str, int, bool]:
    """(sign, digits, point, has_point) of a number string: ``"-0.0933"`` ->
    ``("-", "00933", 1, True)``; ``point`` is the number of digits before the point."""
    sign = "-" if text.startswith("-") else ""
    body = text[1:] if sign else text
    if body.count(".") > 1 or not body.replace(".", "").isdigit():
        raise ValueError(f"{text!r} is not a printed number (digits, at most one point, "
                         "an optional leading minus)")
    if "." in body:
        return sign, body.replace(".", ""), body.index("."), True
    return sign, body, len(body), False


def _join(sign: str, digits: str, point: int, has_point: bool) -> str:
    """The string of a sign, digits and a point position (a leading or trailing 0 where
    the point would stand at an end)."""
    if not has_point:
        return sign + digits
    whole, frac = digits[:point], digits[point:]
    return f"{sign}{whole or '0'}.{frac or '0'}"


def _raw(text: str) -> list[tuple[str, str]]:
    """Every misreading of ``text`` as (string, kind), before deduplication."""
    sign, d, p, has_point = _split(text)
    out: list[tuple[str, str]] = []
    n = len(d)
    for i in range(n):
        k = int(d[i])
        for step, name in ((1, "+1"), (-1, "-1")):
            if 0 <= k + step <= 9:
                out.append((_join(sign, d[:i] + str(k + step) + d[i + 1:], p, has_point),
                            f"digit {i + 1} {name}"))
    for i in range(n):                          # a digit dropped
        if n == 1:
            continue
        out.append((_join(sign, d[:i] + d[i + 1:], p - (i < p), has_point),
                    f"digit {i + 1} dropped"))
    for i in range(n):                          # a digit doubled
        out.append((_join(sign, d[:i] + d[i] + d[i:], p + (i < p), has_point),
                    f"digit {i + 1} doubled"))
    for i in range(n - 1):                      # neighbours swapped, not across the point
        if has_point and i + 1 == p:
            continue
        out.append((_join(sign, d[:i] + d[i + 1] + d[i] + d[i + 2:], p, has_point),
                    f"digits {i + 1}-{i + 2} swapped"))
    # the decimal point one place left / right (a leading / trailing 0 where needed)
    dl, pl = (d, p - 1) if p >= 1 else ("0" + d, 0)
    out.append((_join(sign, dl, pl, True), "point left"))
    dr, pr = (d, p + 1) if p + 1 <= n else (d + "0", p + 1)
    whole = dr[:pr].lstrip("0")                 # "0.984" -> "9.84", not "09.84"
    dr, pr = whole + dr[pr:], len(whole)
    out.append((_join(sign, dr, pr, has_point or pr < len(dr)), "point right"))
    out.append((text[1:] if sign else "-" + text, "sign lost" if sign else "sign gained"))
    return out


def misreadings(text: str) -> list[tuple[str, tuple[str, ...]]]:
    """Every distinct misreading of the number string ``text``: (the misread string,
    every kind of misreading that gives its value), in the order first found; the
    printed value itself left out. See the module docstring for the kinds."""
    printed = float(text)
    seen: dict[float, tuple[str, list[str]]] = {}
    for s, kind in _raw(text):
        v = float(s)
        if v == printed:                        # also -0.0 == 0.0
            continue
        if v in seen:
            seen[v][1].append(kind)
        else:
            seen[v] = (s, [kind])
    return [(s, tuple(kinds)) for s, kinds in seen.values()]


@dataclass(frozen=True)
class Misreading:
    """One misreading of a printed number: the token, the misread token string
    (``"1/23"``), its kinds, the value it sets every key of the token to, and why the
    configuration refuses it (None if it runs)."""

    token: Printed
    text: str
    kinds: tuple[str, ...]
    value: float | None
    refused: str | None

    @property
    def params(self) -> dict[str, float]:
        """The configuration overrides of this misreading."""
        return {k: self.value for k in self.token.keys}

    def describe(self) -> str:
        return f"{self.token.list} {self.token.symbol} {self.token.text} -> {self.text}"


def all_misreadings(base: Config | None = None,
                    tokens: Sequence[Printed] | None = None) -> list[Misreading]:
    """Every misreading of every printed number of ``tokens`` (default :data:`TOKENS`),
    in table order, each checked against ``base`` (default the published values)."""
    cfg = load_config("paper") if base is None else base
    out = []
    for tok in (TOKENS if tokens is None else tokens):
        for part, kinds in misreadings(tok.part):
            text = tok.full(part)
            try:
                value = tok.value_of(part)
            except ZeroDivisionError:
                out.append(Misreading(tok, text, kinds, None, f"{text} is 1/0"))
                continue
            try:
                apply_overrides(cfg, {k: value for k in tok.keys}, source=text)
                refused = None
            except ConfigError as e:
                refused = str(e)
            out.append(Misreading(tok, text, kinds, value, refused))
    return out


# -- the campaign ---------------------------------------------------------------------

def _walk_task(duration: float, sets: Sequence[str], engine: Mapping[str, str]):
    return WalkTask(config="paper", duration=duration, sets=tuple(sets),
                    scheme=Scheme.from_dict(engine, "engine"))


def _sweep(stage: str, points: list[tuple[str, dict[str, float]]], meta: Mapping[str, Any]):
    """A :class:`taga_mj.studies.sweep.Sweep` of named points (``stage-0007``)."""
    width = max(4, len(str(len(points) - 1)))
    pts = tuple(Point(f"{stage}-{i:0{width}d}", i, params) for i, (_, params) in
                enumerate(points))
    return Sweep({"transcriptions": dict(meta, stage=stage,
                                         labels=[label for label, _ in points])}, pts)


def _stage(name: str, task, points, out: Path, meta, *, jobs, dask, resume, progress,
           say) -> dict[str, dict]:
    """Run one stage (a sweep in ``out/name``); the run records by point label."""
    sweep = _sweep(name, points, meta)
    t0 = time.perf_counter()
    if points:
        run_sweep(task, sweep, out / name, jobs=jobs, dask=dask, resume=resume,
                  progress=progress)
    recs = {}
    for (label, _), p in zip(points, sweep.points):
        recs[label] = read_run(out / name / "runs" / f"{p.id}.json")
    say(f"transcriptions {name}: {len(points)} runs in {time.perf_counter() - t0:.0f} s")
    return recs


def _outcome(rec: dict | None) -> dict[str, Any]:
    """The fields of a run record that the tables show."""
    if rec is None:
        return {"status": None}
    if rec["status"] == "error":
        return {"status": "error", "error": rec.get("error"), "wall_s": rec.get("wall_s")}
    r = rec["result"]
    keep = ("status", "t_fall", "t_end", "speed_mps", "cycle_period_s", "cycle_period_cv",
            "n_strides", "heel_first", "state_sequence_ok", "message")
    return {**{k: r.get(k) for k in keep}, "wall_s": rec.get("wall_s")}


def survived(o: Mapping[str, Any]) -> bool:
    """A stage-1 survivor: the short walk ran without a fall or a divergence."""
    return o.get("status") in ("walking", "stalled", "completed")


def walker(o: Mapping[str, Any]) -> bool:
    """A walker: a 60 s walk of status ``walking``."""
    return o.get("status") == "walking"


def lead_rank(o: Mapping[str, Any]) -> tuple:
    """Sort key of the stage-2 runs, best first: walkers, then heel-first strikes and
    the Fig. 3 state order, then the longest run, then the smallest cycle CV."""
    cv = o.get("cycle_period_cv")
    return (not walker(o), not (o.get("heel_first") and o.get("state_sequence_ok")),
            -(o.get("t_fall") or o.get("t_end") or 0.0),
            cv if cv is not None else math.inf)


def _label(m: Misreading) -> str:
    return f"{'+'.join(m.token.keys)}={m.text}"


def run(out: str | Path, *, jobs: int | None = None, dask: Any = None, resume: bool = False,
        sets: Sequence[str] = (), engine: Mapping[str, str] | None = None,
        short_s: float = SHORT_S, long_s: float = LONG_S, n_lead: int = N_LEAD,
        tokens: Sequence[Printed] | None = None, progress: bool = True) -> dict[str, Any]:
    """Run (or resume) the campaign in ``out``; returns what ``transcriptions.json``
    holds. ``sets``: ``group.name=value`` applied to every run; ``engine``: the keys of
    the runs' :class:`~taga_mj.sim.engines.factory.Scheme` (default the default scheme); ``tokens``: a subset of :data:`TOKENS` (tests)."""
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)
    out = Path(out)
    t0 = time.perf_counter()
    engine = dict(engine or {})
    sets = tuple(sets)
    base = load_config("paper", sets)             # a bad --set is refused here, before any run
    toks = TOKENS if tokens is None else tuple(tokens)
    allm = all_misreadings(base, toks)
    runnable = [m for m in allm if m.refused is None]
    meta = {"sets": list(sets), "engine": engine}
    say(f"transcriptions: {len(toks)} printed numbers, {len(allm)} misreadings, "
        f"{len(allm) - len(runnable)} refused by the configuration, {len(runnable)} to run "
        f"{short_s:g} s from list K")

    s1 = _stage("stage1", _walk_task(short_s, sets, engine),
                [(_label(m), m.params) for m in runnable], out, meta,
                jobs=jobs, dask=dask, resume=resume, progress=progress, say=say)
    o1 = {_label(m): _outcome(s1[_label(m)]) for m in runnable}
    surv = [m for m in runnable if survived(o1[_label(m)])]
    say(f"transcriptions: {len(surv)} survive {short_s:g} s; walking them {long_s:g} s")

    s2 = _stage("stage2", _walk_task(long_s, sets, engine),
                [(_label(m), m.params) for m in surv], out, meta,
                jobs=jobs, dask=dask, resume=resume, progress=progress, say=say)
    o2 = {_label(m): _outcome(s2[_label(m)]) for m in surv}
    walkers = [m for m in surv if walker(o2[_label(m)])]
    lead = sorted(surv, key=lambda m: lead_rank(o2[_label(m)]))[:n_lead]
    pairs = [(a, b) for a, b in itertools.combinations(lead, 2) if a.token != b.token]
    say(f"transcriptions: {len(walkers)} walk {long_s:g} s; {len(pairs)} pairs of the "
        f"{len(lead)} leading candidates")

    s3 = _stage("stage3", _walk_task(long_s, sets, engine),
                [(f"{_label(a)},{_label(b)}", {**a.params, **b.params}) for a, b in pairs],
                out, meta, jobs=jobs, dask=dask, resume=resume, progress=progress, say=say)

    def row(m: Misreading) -> dict[str, Any]:
        lab = _label(m)
        return {"list": m.token.list, "symbol": m.token.symbol, "keys": list(m.token.keys),
                "printed": m.token.text, "printed_value": m.token.value, "misread": m.text,
                "value": m.value, "kinds": list(m.kinds), "refused": m.refused,
                "stage1": o1.get(lab), "stage2": o2.get(lab)}

    def side(m: Misreading) -> dict[str, Any]:
        r = row(m)
        return {k: r[k] for k in ("list", "symbol", "keys", "printed", "misread", "value",
                                  "kinds", "stage2")}

    pair_rows = [{"a": side(a), "b": side(b),
                  "outcome": _outcome(s3[f"{_label(a)},{_label(b)}"])} for a, b in pairs]
    walls = [r.get("wall_s") or 0.0 for s in (s1, s2, s3) for r in s.values() if r]
    errors = [o for o in list(o1.values()) + list(o2.values())
              + [p["outcome"] for p in pair_rows] if o.get("status") == "error"]
    counts = {"tokens": len(toks), "misreadings": len(allm),
              "refused": len(allm) - len(runnable), "run": len(runnable),
              "stage1_survivors": len(surv), "walkers_60s": len(walkers),
              "leading": len(lead), "pairs": len(pairs),
              "pair_walkers_60s": sum(walker(p["outcome"]) for p in pair_rows),
              "errors": len(errors)}
    task = _walk_task(short_s, sets, engine)
    return {"engine": task.scheme.as_dict(),
            "sets": list(sets), "short_s": short_s, "long_s": long_s, "n_lead": n_lead,
            "counts": counts, "misreadings": [row(m) for m in allm],
            "leading": [_label(m) for m in lead], "pairs": pair_rows,
            "run_wall_s": sum(walls), "session_wall_s": time.perf_counter() - t0}


# -- tables -----------------------------------------------------------------------------

def _f(x: Any, fmt: str) -> str:
    return "" if x is None else format(x, fmt)


def _pct(cv: float | None) -> str:
    return "" if cv is None else f"{100 * cv:.3f} %"


def _keys(keys: Sequence[str]) -> str:
    return ", ".join(f"`{k}`" for k in keys)


def markdown(res: Mapping[str, Any]) -> str:
    """The counts, every 60 s walker and the pairs, as markdown."""
    c = res["counts"]
    lines = [
        f"{c['tokens']} printed numbers of lists J and K; {c['misreadings']} distinct "
        f"misreadings, {c['refused']} refused by the configuration, {c['run']} run "
        f"{res['short_s']:g} s from list K; {c['stage1_survivors']} survive "
        f"{res['short_s']:g} s; **{c['walkers_60s']} walk {res['long_s']:g} s**; "
        f"{c['pairs']} pairs of the {c['leading']} leading candidates, "
        f"{c['pair_walkers_60s']} of which walk {res['long_s']:g} s; {c['errors']} runs "
        f"failed with an error. Engine: {', '.join(f'{k} {v}' for k, v in res['engine'].items())}"
        + (f", --set {' '.join(res['sets'])}" if res["sets"] else "") + "; "
        f"{res['run_wall_s']:.0f} s of runs.", "",
        "| list | symbol | key | printed -> misread | value | misreading | speed [m/s] "
        "| stride period [s] | CV | heel first, states in order |",
        "|---|---|---|---|---|---|---|---|---|---|"]
    walk = [m for m in res["misreadings"] if m["stage2"] and walker(m["stage2"])]
    walk.sort(key=lambda m: lead_rank(m["stage2"]))
    for m in walk:
        o = m["stage2"]
        lines.append(
            f"| {m['list']} | {m['symbol']} | {_keys(m['keys'])} | {m['printed']} -> "
            f"{m['misread']} | {m['value'] + 0.0:.6g} | {'; '.join(m['kinds'])} | "
            f"{_f(o['speed_mps'], '.3f')} | {_f(o['cycle_period_s'], '.4f')} | "
            f"{_pct(o['cycle_period_cv'])} | "
            f"{'yes' if o['heel_first'] else 'no'}, "
            f"{'yes' if o['state_sequence_ok'] else 'no'} |")
    if not walk:
        lines.append("| (none) | | | | | | | | | |")
    surv = [m for m in res["misreadings"] if m["stage2"] and not walker(m["stage2"])]
    if surv:
        lines += ["", f"Survivors of {res['short_s']:g} s that do not walk "
                  f"{res['long_s']:g} s:", "",
                  "| list | symbol | printed -> misread | status | t_fall [s] |",
                  "|---|---|---|---|---|"]
        for m in sorted(surv, key=lambda m: lead_rank(m["stage2"])):
            o = m["stage2"]
            lines.append(f"| {m['list']} | {m['symbol']} | {m['printed']} -> {m['misread']} "
                         f"| {o['status']} | {_f(o.get('t_fall'), '.3f')} |")
    if res["pairs"]:
        lines += ["", f"Pairs of the {c['leading']} leading candidates, {res['long_s']:g} s "
                  "from list K:", "",
                  "| first | second | status | t_fall [s] | speed [m/s] | stride period [s] "
                  "| CV | heel first, states in order |",
                  "|---|---|---|---|---|---|---|---|"]
        for p in sorted(res["pairs"], key=lambda p: lead_rank(p["outcome"])):
            o = p["outcome"]
            a, b = (f"{x['symbol']} {x['printed']} -> {x['misread']}" for x in (p["a"], p["b"]))
            lines.append(
                f"| {a} | {b} | {o['status']} | {_f(o.get('t_fall'), '.3f')} | "
                f"{_f(o.get('speed_mps'), '.3f')} | {_f(o.get('cycle_period_s'), '.4f')} | "
                f"{_pct(o.get('cycle_period_cv'))} | "
                f"{'yes' if o.get('heel_first') else 'no'}, "
                f"{'yes' if o.get('state_sequence_ok') else 'no'} |")
    return "\n".join(lines)


_CSV = ("list", "symbol", "keys", "printed", "misread", "value", "kinds", "refused",
        "stage1_status", "stage1_t_fall", "stage2_status", "stage2_t_fall", "speed_mps",
        "cycle_period_s", "cycle_period_cv", "heel_first", "state_sequence_ok")


def csv_text(res: Mapping[str, Any]) -> str:
    """One row per misreading."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(_CSV)
    for m in res["misreadings"]:
        s1, s2 = m["stage1"] or {}, m["stage2"] or {}
        w.writerow([m["list"], m["symbol"], " ".join(m["keys"]), m["printed"], m["misread"],
                    m["value"], "; ".join(m["kinds"]), m["refused"] or "",
                    s1.get("status") or "", _f(s1.get("t_fall"), ".4f"),
                    s2.get("status") or "", _f(s2.get("t_fall"), ".4f"),
                    _f(s2.get("speed_mps"), ".5f"), _f(s2.get("cycle_period_s"), ".5f"),
                    _f(s2.get("cycle_period_cv"), ".3e"), s2.get("heel_first", ""),
                    s2.get("state_sequence_ok", "")])
    return buf.getvalue()


def pairs_csv_text(res: Mapping[str, Any]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("first_keys", "first", "second_keys", "second", "status", "t_fall",
                "speed_mps", "cycle_period_s", "cycle_period_cv", "heel_first",
                "state_sequence_ok"))
    for p in res["pairs"]:
        o = p["outcome"]
        w.writerow([" ".join(p["a"]["keys"]), f"{p['a']['printed']} -> {p['a']['misread']}",
                    " ".join(p["b"]["keys"]), f"{p['b']['printed']} -> {p['b']['misread']}",
                    o.get("status"), _f(o.get("t_fall"), ".4f"),
                    _f(o.get("speed_mps"), ".5f"), _f(o.get("cycle_period_s"), ".5f"),
                    _f(o.get("cycle_period_cv"), ".3e"), o.get("heel_first", ""),
                    o.get("state_sequence_ok", "")])
    return buf.getvalue()


def main(out: Path, *, jobs: int | None = None, dask: Any = None, resume: bool = False,
         sets: Sequence[str] = ()) -> int:
    """``taga-mj experiment transcriptions``: run (or resume) the campaign, write
    OUT/transcriptions.json, .csv, _pairs.csv and .md. Exit status 130 after Ctrl-C
    (the finished runs kept; rerun with --resume)."""
    try:
        res = run(out, jobs=jobs, dask=dask, resume=resume, sets=sets)
    except KeyboardInterrupt:
        print(f"taga-mj experiment transcriptions: interrupted; the finished runs are in "
              f"{out}; run it again with --resume to finish", file=sys.stderr)
        return EXIT_INTERRUPTED
    save_json(out / "transcriptions.json", res)
    write_text(out / "transcriptions.csv", csv_text(res))
    write_text(out / "transcriptions_pairs.csv", pairs_csv_text(res))
    md = markdown(res)
    write_text(out / "transcriptions.md", md + "\n")
    print(md)
    print(f"wrote {out / 'transcriptions.json'}, {out / 'transcriptions.csv'}, "
          f"{out / 'transcriptions_pairs.csv'}, {out / 'transcriptions.md'} "
          f"({res['session_wall_s']:.0f} s)")
    return 0
