"""Every reading of the printed paper, run: ``taga-mj experiment readings``.

Each place where the printed text of Taga (1995) admits more than one reading that a
careful reader could defend (each correction of docs/readings.md against the text as
printed, and the places that page settles by choice) is a :class:`Reading`:
the configuration values that select each of its readings, the paper's printed line
and why each reading can be defended. The switches themselves live with their
equations (``_choice`` fields of :mod:`taga_mj.config.params`, read by the compiled
kernels of :mod:`taga_mj.model.neural.rhythm`, :mod:`taga_mj.model.body.passive`,
:mod:`taga_mj.model.neural.motor`, :mod:`taga_mj.model.body.ground`,
:mod:`taga_mj.model.neural.sensory`); a reading of a printed *number* (foot_neutral, list
K(b)) is that number's value. The first level of each reading is
taga-mj's, so the design's first point is the ``paper`` configuration bit for bit.

The campaign, from list K with the published values:

1. *screen*: every point of the design for :data:`SCREEN_S` s on the default engine
   (MuJoCo native RK4), enough to see list K's fall at 1.233 s;
2. *confirm*: every point still walking at the end of the screen, for
   :data:`CONFIRM_S` s (a walker, with its speed, cycle period and CV).

The design (:func:`design`): the full factorial when it has at most
:data:`FULL_LIMIT` points; otherwise, when the readings a careful reader could defend
(every one but the ``literal`` ones) have a full factorial of at most FULL_LIMIT points
(as here), that factorial with the literal readings at taga-mj's, together with a
covering design of all readings; otherwise the covering design alone. The covering
design (:func:`covering_design`) is the all-default point, every reading changed alone,
and rows chosen greedily (seeded) until every pair of levels of every two readings
appears in some point. Both stages are sweeps (:mod:`taga_mj.studies.sweep`):
one file per run, ``--jobs``, ``--resume``, Ctrl-C keeps what finished (exit 130).
``--set group.name=value`` overrides apply to every run (e.g. a simulation setting).

Output in OUT: ``screen/`` and ``confirm/`` (the sweeps), ``readings.csv``,
``readings.json`` and ``readings.md`` (the list of readings and the results table).
"""

from __future__ import annotations

import csv
import io
import itertools
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..config.load import load_config
from ..config.params import apply_overrides
from ..files import save_json, write_text
from ..sim.engines.factory import Scheme
from .pool import Point
from .sweep import EXIT_INTERRUPTED, Sweep, WalkTask, run_sweep

#: Simulated seconds of the screen, and of the confirmation of each survivor.
SCREEN_S = 4.0
CONFIRM_S = 60.0
#: The largest design run as a full factorial (2^14); beyond it, a covering design.
FULL_LIMIT = 2 ** 14
#: Seed and candidates per row of the greedy covering design.
DESIGN_SEED = 0
DESIGN_CANDIDATES = 64


@dataclass(frozen=True)
class Reading:
    """One place of the paper with several defensible readings.

    Attributes:
      key: short name (a column of readings.csv).
      where: the equation or list, and its name in docs/readings.md.
      line: the paper's printed text.
      levels: (name, overrides) per reading; the first is taga-mj's (the ``paper``
        configuration's value).
      why: what supports each reading.
      literal: the other readings are the letter of the text only, which no careful
        reader would defend (readings tau_limb_line, second_Ta5 and knee_flex_limit as printed); they are run alone and in
        every pair, but not in the full factorial of the others.
    """

    key: str
    where: str
    line: str
    levels: tuple[tuple[str, Mapping[str, Any]], ...]
    why: str
    literal: bool = False

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.levels)


def _switch(key: str, choices: Sequence[str]) -> tuple[tuple[str, Mapping[str, Any]], ...]:
    return tuple((c, {key: c}) for c in choices)


READINGS: tuple[Reading, ...] = (
    Reading("adaptation", "eq. 8 (reading adaptation)",
            "eq. 8: 'v̇_i = -v_i + f(u_i)'; eq. 4: 'τ_i v̇_i = -v_i + f(u_i)'; text: 'τ_i and "
            "τ'_i are time constants of the inner state and the adaptation effect'",
            _switch("oscillator.adaptation", ("tau_prime", "unit", "tau")),
            "tau_prime: the text and list J(b) give a τ'_i for the adaptation (reading adaptation); "
            "unit: eq. 8 as printed, no time constant (1 s); tau: eq. 4 as printed."),
    Reading("tau_limb_line", "list J(b) (reading tau_limb_line)",
            "'τ_i = 1/18 (i = 3, 14), τ'_1 = τ'_2 = 1/2.656, τ_i = 1/1.494 (i = 3, 14)'",
            _switch("oscillator.tau_limb_line", ("first", "second")),
            "first: the second τ_i is τ'_i (reading tau_limb_line; τ'/τ about 12 as for the trunk); "
            "second: as printed, the later line defines the limbs' τ_i (1/1.494), which "
            "leaves τ'_i to the adaptation reading (its 1/1.494 under tau_prime); literal: the "
            "limbs' oscillators would be 12 times slower than the trunk's, against 4.6's "
            "'adjusted to the ... resonance frequency of ... the lower limb'.", literal=True),
    Reading("second_Ta5", "eq. 15 (reading second_Ta5)",
            "'T_a5 = T_m14 - T_m13 + ε1 T_m9 - ε2 T_m10 - ε3 T_m20, T_a5 = T_m16 - T_m15 + "
            "T_m19' (no T_a6)",
            _switch("muscle.second_Ta5", ("T_a6", "printed")),
            "T_a6: the second T_a5 is the right ankle's, T_a7's mirror (reading second_Ta5); printed: "
            "literal only (the right ankle has no muscles): the first T_a5 kept, no T_a6.",
            literal=True),
    Reading("knee_flex_limit", "eq. 12 T_p4 (reading knee_flex_limit)",
            "T_p4: '... - k_1 f(θ5 - θ3 - 5π/6)'; T_p5: '... + k_1 f(θ6 - θ4 - 5π/6)'",
            _switch("passive.knee_flex_limit", ("plus", "printed")),
            "plus: beyond the flexion limit the torque must be extensor, as in T_p5 "
            "(reading knee_flex_limit); printed: T_p4's sign as printed (the limit, 150 degrees of knee "
            "flexion, is far from a walk's range); literal: a flexor torque beyond the flexion "
            "limit drives the knee further into it.", literal=True),
    Reading("right_contact", "eq. 29 (reading right_contact)",
            "'T_mr3 = (s_lon p3 + s_roff p4) f(u3)', likewise T_mr4, T_mr7, T_mr8, T_mr12, "
            "T_mr15, T_mr16; 'T_mr19 = s_ron p18 f(u12)'",
            _switch("rhythmic.right_contact", ("s_ron", "printed")),
            "s_ron: mirroring the left limb's s_lon with s_loff (reading right_contact; eqs. 27, 28, 30 are "
            "exactly symmetric); printed: s_lon with s_roff as printed."),
    Reading("foot_neutral", "eq. 28 and eq. 12 (reading foot_neutral)",
            "eq. 28: 'q6 (θ7 - 0.9948)'; eq. 12: 'θ5 - θ7 - 0.5760 - 2π/9'",
            (("0.9948/0.5760", {"sensory.theta_f0": 0.9948, "passive.ankle_neutral": 0.5760}),
             ("0.9849/0.5859", {"sensory.theta_f0": 0.9849, "passive.ankle_neutral": 0.5859})),
            "0.9948/0.5760: as printed, used consistently (0.5760 = π/2 - 0.9948); "
            "0.9849/0.5859: the sole is flat at θ = 0.9849 with the printed α1, α2 (a digit "
            "swap)."),
    Reading("cop_x", "eq. 22 (reading cop_x)",
            "'x_cp = Σ F_gyi x_ri / Σ F_gyi'",
            _switch("sensory.cop_x", ("current", "latched")),
            "x_ri: the contact point's current x, or its latched rest x_ft of eq. 11; the "
            "symbol x_r is defined nowhere."),
    Reading("phidot", "eq. 23 (reading phidot)",
            "'φ̇ = {(y_cg - y_cp) ẋ_cg + (x_cp - x_cg) ẏ_cg} / {(x_cp - x_cg)² + (y_cp - "
            "y_cg)²}'",
            _switch("sensory.phidot", ("cop_fixed", "cop_moving")),
            "cop_fixed: eq. 23 as printed, the derivative of eq. 5 with the COP held fixed; "
            "cop_moving: 'the global angular velocity' as the full derivative of eq. 5, "
            "with the COP's motion (its force rates through the penetration; "
            "`taga_mj.model.neural.sensory.cop_velocity`)."),
    Reading("contact_ramp", "eq. 24 (reading ramp)",
            "'s_ron = 1(F_gy1 + F_gy3), ..., s_lon = 1(F_gy2 + F_gy4)'; 1(x) is defined in eq. 11 "
            "as a ramp to 1 at 0.01",
            _switch("sensory.contact_ramp", ("ramp", "step")),
            "ramp: eq. 11's 1(x) applied to a force sum, full at 0.01 N (reading ramp); step: "
            "1(x) as the unit step, its usual meaning in control notation."),
    Reading("ahead_ramp", "eq. 24 (reading ramp)",
            "'s_r = 1(x_f1 - x_f2), s_l = 1(x_f2 - x_f1)'",
            _switch("sensory.ahead_ramp", ("ramp", "step")),
            "ramp: eq. 11's 1(x), full at 1 cm (reading ramp); step: the unit step."),
    Reading("ahead_points", "eq. 24",
            "'s_r = 1(x_f1 - x_f2)'; eq. 11: '(x_fi, y_fi) indicate coordinates of the heels "
            "and toes'",
            _switch("sensory.ahead_points", ("heels", "feet")),
            "heels: x_f1, x_f2 are eq. 11's heel points (F_g1, F_g2); feet: 'the position of "
            "the foot contacting the ground' (Fig. 3) as the feet's centres x_7, x_8."),
    Reading("phase_ramp", "eq. 25 (reading ramp)",
            "'s_g2 = s_ron s_loff 1(π/2 - φ), s_g3 = s_ron s_loff 1(φ - π/2)'",
            _switch("sensory.phase_ramp", ("ramp", "step")),
            "ramp: eq. 11's 1(x), full at 0.01 rad (reading ramp); step: the unit step (Fig. 3: "
            "'when the global angle is less than π/2')."),
    Reading("latch", "eq. 11 (reading latch)",
            "'(x_fii, y_g(x_fii)) indicate the rest position of the elastic forces, which are "
            "reset each time the heels and/or the toes touch the ground'",
            _switch("ground.latch", ("point", "foot")),
            "point: each heel and toe is reset at its own touchdown (reading latch); foot: a rest "
            "point lasts while its foot is on the ground ('heels and/or toes'), reset at a "
            "touchdown after the whole foot was off."),
    Reading("left_hip_start", "list K(b)",
            "'u5 = 1.0, u6 = 1.0' (every other oscillator starts with one neuron at 1.0 and "
            "the other at -1.0)",
            (("printed", {"initial.u5": 1.0, "initial.u6": 1.0}),
             ("u5=-1", {"initial.u5": -1.0, "initial.u6": 1.0}),
             ("u6=-1", {"initial.u5": 1.0, "initial.u6": -1.0})),
            "printed: 'the initial conditions of the neurons were arbitrarily chosen' (4.6); "
            "u5=-1 or u6=-1: the left hip is the only oscillator whose two neurons start "
            "alike, a lost minus sign; u6=-1 also puts the hips in antiphase (u3 = -1, u4 = 1)."),
)


# -- the design ----------------------------------------------------------------------

def full_size(readings: Sequence[Reading] | None = None) -> int:
    """Points of the full factorial design (default: of :data:`READINGS`)."""
    readings = READINGS if readings is None else readings
    return int(np.prod([len(r.levels) for r in readings]))


def _pairs(row: Sequence[int]) -> set[tuple[int, int, int, int]]:
    n = len(row)
    return {(i, row[i], j, row[j]) for i in range(n) for j in range(i + 1, n)}


def all_pairs(levels: Sequence[int]) -> set[tuple[int, int, int, int]]:
    """Every (factor i, level a, factor j > i, level b)."""
    n = len(levels)
    return {(i, a, j, b) for i in range(n) for j in range(i + 1, n)
            for a in range(levels[i]) for b in range(levels[j])}


def covering_design(levels: Sequence[int], seed: int = DESIGN_SEED,
                    candidates: int = DESIGN_CANDIDATES) -> list[tuple[int, ...]]:
    """Rows of level indices: the all-zero row, each factor's other levels alone, then
    greedy rows until every pair of levels of every two factors appears in a row.

    Each new row starts from the first uncovered pair (in sorted order) and fills the
    other factors, in a seeded random order, with the level that covers most new pairs
    with the factors already set (ties to the lowest level); of ``candidates`` such
    rows, the one covering most new pairs is kept. Deterministic for a seed."""
    n = len(levels)
    rows: list[tuple[int, ...]] = [tuple([0] * n)]
    for i in range(n):
        for a in range(1, levels[i]):
            r = [0] * n
            r[i] = a
            rows.append(tuple(r))
    todo = all_pairs(levels)
    for r in rows:
        todo -= _pairs(r)
    rng = np.random.default_rng(seed)
    while todo:
        i0, a0, j0, b0 = min(todo)
        best, best_gain = None, -1
        for _ in range(candidates):
            row = [-1] * n
            row[i0], row[j0] = a0, b0
            for f in rng.permutation(n):
                if row[f] >= 0:
                    continue
                gains = []
                for a in range(levels[f]):
                    g = sum(1 for h in range(n) if row[h] >= 0 and
                            ((min(f, h), a if f < h else row[h], max(f, h),
                              row[h] if f < h else a) in todo))
                    gains.append(g)
                row[f] = int(np.argmax(gains))
            gain = len(_pairs(row) & todo)
            if gain > best_gain:
                best, best_gain = tuple(row), gain
        rows.append(best)
        todo -= _pairs(best)
    return rows


def design(readings: Sequence[Reading] | None = None) -> tuple[str, list[tuple[int, ...]]]:
    """(kind, rows of level indices), see the module notes: ``full`` (every
    combination), ``full+pairwise`` (every combination of the defensible readings, the
    literal ones at taga-mj's, then the covering design's rows not already there; the
    all-default row first) or ``pairwise`` (the covering design)."""
    readings = READINGS if readings is None else readings
    levels = [len(r.levels) for r in readings]
    if full_size(readings) <= FULL_LIMIT:
        return "full", list(itertools.product(*[range(k) for k in levels]))
    cover = covering_design(levels)
    defensible = [r for r in readings if not r.literal]
    if full_size(defensible) > FULL_LIMIT:
        return "pairwise", cover
    ranges = [range(1) if r.literal else range(len(r.levels)) for r in readings]
    rows = list(itertools.product(*ranges))
    seen = set(rows)
    rows += [r for r in cover if r not in seen]
    return "full+pairwise", rows


def overrides_of(row: Sequence[int], readings: Sequence[Reading] | None = None
                 ) -> dict[str, Any]:
    """The configuration overrides of a design row."""
    readings = READINGS if readings is None else readings
    out: dict[str, Any] = {}
    for r, a in zip(readings, row):
        out.update(r.levels[a][1])
    return out


def label_of(row: Sequence[int], readings: Sequence[Reading] | None = None) -> str:
    """The readings of a row that differ from taga-mj's ("as taga-mj" for none)."""
    readings = READINGS if readings is None else readings
    parts = [f"{r.key}={r.levels[a][0]}" for r, a in zip(readings, row) if a]
    return ", ".join(parts) if parts else "as taga-mj (the paper configuration)"


# -- the campaign --------------------------------------------------------------------

#: The campaign's engine unless ``run(engine=...)`` says otherwise (the keys of its
#: WalkTask's :class:`~taga_mj.sim.engines.factory.Scheme`).
#: (factory.DEFAULT_MODE; the configuration's sim.switching, located by default)
ENGINE = {"engine": "mujoco", "mode": "coupled", "integrator": "rk4"}


def _task(duration: float, sets: Sequence[str], engine: Mapping[str, str] | None = None):
    return WalkTask(config="paper", duration=duration, sets=tuple(sets),
                    scheme=Scheme.from_dict({**ENGINE, **dict(engine or {})}, "engine"))


def _engine_words(engine: str) -> str:
    """'mujoco native rk4' -> 'MuJoCo native RK4' (the table's wording)."""
    return engine.replace("mujoco", "MuJoCo").replace("rk4", "RK4")


def run(out: Path, *, jobs: int | None = None, dask: Any = None, resume: bool = False,
        sets: Sequence[str] = (), screen_s: float = SCREEN_S,
        confirm_s: float = CONFIRM_S, readings: Sequence[Reading] | None = None,
        engine: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Screen the design of ``readings`` (default :data:`READINGS`), confirm the
    survivors; returns what readings.json holds. ``engine``: WalkTask's engine fields
    over :data:`ENGINE` (e.g. ``{"mode": "coupled"}`` with ``sets`` holding
    ``sim.switching=located``)."""
    readings = READINGS if readings is None else tuple(readings)
    t0 = time.perf_counter()
    base = load_config("paper", sets)
    kind, rows = design(readings)
    width = max(4, len(str(len(rows) - 1)))
    points = tuple(Point(f"run-{i:0{width}d}", i, overrides_of(r, readings))
                   for i, r in enumerate(rows))
    for p in points:
        apply_overrides(base, p.params, source=f"readings {p.id}")
    spec = {"design": {"kind": kind, "readings": [r.key for r in readings],
                       "levels": [list(r.names) for r in readings], "seed": DESIGN_SEED,
                       "rows": [list(r) for r in rows]}}
    print(f"readings: {len(readings)} readings, full factorial {full_size(readings)} points; "
          f"{kind} design of {len(rows)} points, {screen_s:g} s each", file=sys.stderr)
    screen = run_sweep(_task(screen_s, sets, engine), Sweep(spec, points), out / "screen", jobs=jobs,
                       dask=dask, resume=resume)
    by_id = {r["id"]: r for r in screen["rows"]}
    alive = [p for p in points if by_id.get(p.id, {}).get("result.status") == "walking"]
    print(f"readings: {len(alive)} of {len(points)} points walk {screen_s:g} s; confirming "
          f"each for {confirm_s:g} s", file=sys.stderr)
    confirm_spec = {"confirm": {"of": spec["design"], "survivors": [p.id for p in alive]}}
    confirm = run_sweep(_task(confirm_s, sets, engine), Sweep(confirm_spec, tuple(alive)),
                        out / "confirm", jobs=jobs, dask=dask, resume=resume) if alive \
        else {"rows": []}
    conf = {r["id"]: r for r in confirm["rows"]}
    table = []
    for p, row in zip(points, rows):
        s, c = by_id.get(p.id, {}), conf.get(p.id)
        rec = {"id": p.id, **{r.key: r.levels[a][0] for r, a in zip(readings, row)},
               "changed": label_of(row, readings), "screen_status": s.get("result.status"),
               "screen_t_fall": s.get("result.t_fall"), "screen_message": s.get("result.message")}
        if c is not None:
            rec.update(confirm_status=c.get("result.status"),
                       confirm_t_fall=c.get("result.t_fall"),
                       speed_mps=c.get("result.speed_mps"),
                       cycle_period_s=c.get("result.cycle_period_s"),
                       cycle_period_cv=c.get("result.cycle_period_cv"),
                       heel_first=c.get("result.heel_first"),
                       state_sequence_ok=c.get("result.state_sequence_ok"))
        table.append(rec)
    walkers = [r for r in table if r.get("confirm_status") == "walking"]
    runs_wall = sum(r.get("wall_s") or 0.0 for r in list(screen["rows"]) + list(confirm["rows"]))
    return {"design": kind, "n_readings": len(readings), "full_factorial": full_size(readings),
            "full_defensible": full_size([r for r in readings if not r.literal]),
            "n_points": len(points), "screen_s": screen_s, "confirm_s": confirm_s,
            "sets": list(sets),
            "engine": " ".join({**ENGINE, **dict(engine or {})}.values()),
            "n_screen_walking": len(alive), "n_walkers": len(walkers),
            "pairs_covered": len(set().union(*[_pairs(r) for r in rows])),
            "pairs_total": len(all_pairs([len(r.levels) for r in readings])),
            "readings": [{"key": r.key, "where": r.where, "line": r.line,
                          "levels": [{"name": n, "overrides": dict(o)} for n, o in r.levels],
                          "why": r.why, "literal": r.literal} for r in readings],
            "rows": table, "runs_wall_s": runs_wall, "wall_s": time.perf_counter() - t0}


def readings_markdown(readings: Sequence[Reading] | None = None) -> str:
    """The list of readings (switch, the paper's line, choices), taga-mj's first."""
    readings = READINGS if readings is None else readings
    lines = ["| reading | where | the paper's line | choices (taga-mj's first) | why |",
             "|---|---|---|---|---|"]
    for r in readings:
        keys = sorted({k for _, o in r.levels for k in o})
        ch = " / ".join(f"`{n}`" for n in r.names)
        where = r.where + ("; the other reading literal only" if r.literal else "")
        lines.append(f"| `{r.key}` ({', '.join(f'`{k}`' for k in keys)}) | {where} | "
                     f"{r.line} | {ch} | {r.why} |")
    return "\n".join(lines)


def _num(x: Any, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def _row_line(r: Mapping[str, Any]) -> str:
    walks = r.get("confirm_status") == "walking"      # the gait's figures for a walker only
    cv = r.get("cycle_period_cv") if walks else None
    end = "" if r.get("confirm_t_fall") is None else " at %.2f s" % r["confirm_t_fall"]
    return (f"| {r['id']} | {r['changed']} | {r['screen_status']} | "
            f"{_num(r['screen_t_fall'], '.3f')} | {r.get('confirm_status') or '-'}{end} | "
            f"{_num(r.get('speed_mps') if walks else None, '.3f')} | "
            f"{_num(r.get('cycle_period_s') if walks else None, '.4f')} | "
            f"{'-' if cv is None else f'{100 * cv:.3f} %'} |")


def results_markdown(result: Mapping[str, Any], longest: int = 10) -> str:
    """The results: the counts; for each reading and level, the points, how many walk
    the screen and their fall times; the all-default point and each reading alone; every
    point that walks the screen (else the ``longest`` last to fall)."""
    rows = result["rows"]
    lines = [f"{result['n_readings']} readings, full factorial {result['full_factorial']} "
             f"points ({result['full_defensible']} without the literal ones): "
             f"{result['design']} design of {result['n_points']} points covering "
             f"{result['pairs_covered']} of {result['pairs_total']} level pairs; "
             f"{result['n_screen_walking']} walk {result['screen_s']:g} s, "
             f"{result['n_walkers']} walk {result['confirm_s']:g} s "
             f"({_engine_words(result.get('engine', 'mujoco native rk4'))}"
             f"{', ' + ' '.join(result['sets']) if result['sets'] else ''}; "
             f"{result['runs_wall_s']:.0f} s of runs, one process).", "",
             f"| reading | level | points | walk {result['screen_s']:g} s | t_fall median "
             "[s] | t_fall range [s] |", "|---|---|---|---|---|---|"]
    for r in result["readings"]:
        for lv in r["levels"]:
            sel = [x for x in rows if x[r["key"]] == lv["name"]]
            tf = np.array([x["screen_t_fall"] for x in sel if x["screen_t_fall"] is not None])
            n_walk = sum(x["screen_status"] == "walking" for x in sel)
            lines.append(f"| `{r['key']}` | `{lv['name']}` | {len(sel)} | {n_walk} | "
                         + (f"{np.median(tf):.3f} | {tf.min():.3f} .. {tf.max():.3f} |"
                            if len(tf) else "- | - |"))
    head = (f"| run | readings other than taga-mj's | {result['screen_s']:g} s | t_fall [s] "
            f"| {result['confirm_s']:g} s | speed [m/s] | cycle [s] | CV |\n"
            "|---|---|---|---|---|---|---|---|")
    n_changed = lambda x: sum(  # noqa: E731
        x[r["key"]] != r["levels"][0]["name"] for r in result["readings"])
    lines += ["", "The paper configuration and each reading alone:", "", head]
    lines += [_row_line(x) for x in rows if n_changed(x) <= 1]
    alive = [x for x in rows if x["screen_status"] == "walking"]
    if alive:
        lines += ["", f"Every point that walks {result['screen_s']:g} s:", "", head]
        lines += [_row_line(x) for x in alive]
    else:
        late = sorted((x for x in rows if x["screen_t_fall"] is not None),
                      key=lambda x: -x["screen_t_fall"])[:longest]
        lines += ["", f"No point walks {result['screen_s']:g} s; the {len(late)} last to fall:",
                  "", head]
        lines += [_row_line(x) for x in late]
    return "\n".join(lines)


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    cols = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text(path, buf.getvalue())


def main(out: Path, *, jobs: int | None = None, dask: Any = None, resume: bool = False,
         sets: Sequence[str] = ()) -> int:
    """``taga-mj experiment readings``: run, write OUT/readings.csv, .json and .md."""
    out = Path(out)
    try:
        result = run(out, jobs=jobs, dask=dask, resume=resume, sets=sets)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    save_json(out / "readings.json", result)
    write_csv(out / "readings.csv", result["rows"])
    md = (readings_markdown() + "\n\n" + results_markdown(result)
          + "\n\nEvery point: readings.csv.")
    write_text(out / "readings.md", md + "\n")
    print(results_markdown(result))
    print(f"wrote {out / 'readings.csv'}, {out / 'readings.json'}, {out / 'readings.md'} "
          f"({result['wall_s']:.0f} s)")
    return 0
