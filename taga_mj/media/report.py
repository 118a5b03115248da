"""The gait report of a run: ``taga-mj report --run DIR`` calls :func:`main`.

Writes DIR/report.md (figures linked from DIR/figures/) and DIR/report.html (the
same content, figures inline as base64 PNG), atomically. Sections: the run and
its gait metrics, the comparison with human data (curves: RMS difference and
Pearson r; scalars against the normative ranges), the largest differences, the
paper's claims measured (:mod:`taga_mj.analysis.claims`), the figures
(:mod:`taga_mj.media.figures`), and the definitions and data attribution.
"""

from __future__ import annotations

import base64
import html
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.comparison import SCALAR_LABELS, human_comparison, scalar_comparison
from ..analysis.cycles import COLLISION_WINDOW_PCT
from ..analysis.gait_analysis import GaitAnalysis, analyse
from ..analysis.export import write_csv
from ..analysis.resim import FINE_CYCLES
from ..analysis.run import load_run
from ..analysis.gait import TRANSIENT_S
from ..analysis import claims as C
from . import figures as F
from ..analysis import human
from ..files import write_text

FIGURE_DIR = "figures"


@dataclass(frozen=True)
class Table:
    headers: tuple[str, ...]
    rows: list[tuple[str, ...]]

    def md(self) -> str:
        esc = [tuple(str(c).replace("|", "\\|") for c in r) for r in self.rows]
        lines = ["| " + " | ".join(self.headers) + " |",
                 "|" + "|".join("---" for _ in self.headers) + "|"]
        lines += ["| " + " | ".join(r) + " |" for r in esc]
        return "\n".join(lines)

    def html(self) -> str:
        head = "".join(f"<th>{html.escape(h)}</th>" for h in self.headers)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                       for r in self.rows)
        return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _f(x, spec: str = ".3g") -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return "-" if not math.isfinite(float(x)) else format(float(x), spec)
    return str(x)


# -- tables ---------------------------------------------------------------------------

def metrics_table(ga: GaitAnalysis) -> Table:
    m, s, ph = ga.run.metrics, ga.scalars, ga.phases
    rows = [
        ("status", _f(m.get("status")), m.get("message", "")),
        ("engine", _f(m.get("engine")), f"controller {m.get('controller')}, dt "
         f"{ga.run.dt * 1e3:g} ms, record every {_f((m.get('record_dt') or np.nan) * 1e3, 'g')} ms"),
        ("duration", f"{_f(m.get('t_end'), '.1f')} s", f"distance {_f(m.get('distance_m'), '.2f')} m"),
        ("steady strides", _f(m.get("n_strides")), "cycles that start after the 10 s transient"),
        ("speed", f"{_f(s['speed_mps'])} m/s", "pelvis, over the steady strides"),
        ("cycle period", f"{_f(s['cycle_period_s'], '.4f')} s",
         f"CV {_f(m.get('cycle_period_cv'), '.2%')} over the last strides"),
        ("cadence", f"{_f(s['cadence_steps_per_min'], '.1f')} steps/min", ""),
        ("stride length", f"{_f(s['stride_length_m'])} m",
         f"{_f(s['stride_per_leg_length'])} leg lengths (L = {s['leg_length_m']:.3f} m)"),
        ("Froude speed", _f(s["froude_speed"]), "speed / sqrt(g L)"),
        ("stance", _f(s["stance_fraction"], ".3f"), f"right toe-off at {ph['toe_off_r']:.1f} %"),
        ("double support", _f(s["double_support_fraction"], ".3f"),
         f"left toe-off at {ph['toe_off_l']:.1f} %, left strike at {ph['strike_l']:.1f} %"),
        ("step asymmetry", _f(m.get("step_asymmetry"), ".2e"), "|t_l - t_r| / mean"),
        ("heel first", _f(m.get("heel_first")), "every steady stance begins with the heel"),
    ]
    return Table(("metric", "value", "note"), rows)


def curve_table(ga: GaitAnalysis) -> Table:
    rows = []
    for r in human_comparison(ga):
        nc = (f"{_f(r.rms_no_collision)} / {_f(r.r_no_collision, '.2f')}"
              if r.rms_no_collision is not None else "")
        rows.append((r.label, r.unit, _f(r.rms), _f(r.r, ".2f"), _f(r.offset),
                     _f(r.rms_centred), nc, _f(r.model_range), _f(r.human_range), r.source))
    return Table(("curve", "unit", "RMS diff.", "r", "mean offset", "RMS offset removed",
                  f"RMS / r after {COLLISION_WINDOW_PCT:g} %", "model range", "human range",
                  "human data"), rows)


def scalar_table(ga: GaitAnalysis) -> Table:
    rows = []
    for r in scalar_comparison(ga):
        rows.append((r.label, r.unit, _f(r.model), _f(r.human), f"{_f(r.low)} - {_f(r.high)}",
                     "yes" if r.within else "NO", r.basis))
    return Table(("metric", "unit", "model", "human", "human range", "within", "range basis"),
                 rows)


def collision_table(ga: GaitAnalysis) -> Table:
    p, pr = ga.peaks, ga.peaks_record
    rec = ga.run.metrics.get("record_dt") or float("nan")
    src = f"{ga.run.dt * 1e3:g} ms" if ga.grf_source == "fine" else f"{rec * 1e3:g} ms"
    rows = []
    for k, label in (("collision_vertical", "vertical, max in the window"),
                     ("collision_fore_aft_max", "fore-aft, max (forward)"),
                     ("collision_fore_aft_min", "fore-aft, min (backward)"),
                     ("first_peak", "vertical 1st human-like peak"),
                     ("second_peak", "vertical 2nd human-like peak")):
        rows.append((label, f"{_f(p.get(k))} BW at {_f(p.get(k + '_pct'), '.1f')} %",
                     f"{_f(pr.get(k))} BW" if ga.grf_source == "fine" else "-"))
    return Table(("GRF landmark (right foot)", f"model ({src} samples)",
                  f"from the {rec * 1e3:g} ms record"), rows)


def claims_table(cl: list[C.Claim]) -> Table:
    return Table(("#", "claim (section)", "figure", "criterion", "measured", "verdict"),
                 [(str(i + 1), f"{c.claim} ({c.section})", c.figure, c.criterion, c.measured,
                   c.verdict) for i, c in enumerate(cl)])


#: Curves whose correlation with the human mean is below this are listed among the
#: largest differences.
LOW_R = 0.7


def largest_differences(ga: GaitAnalysis, n: int = 8) -> Table:
    """The scalar metrics outside their human range, largest relative difference
    first, then the curves whose shape differs most (r < LOW_R)."""
    rows = []
    for r in scalar_comparison(ga):
        if r.within or not math.isfinite(r.model):
            continue
        rel = (r.model - r.human) / abs(r.human) if r.human else float("inf")
        rows.append((abs(rel), ("scalar", r.label,
                                f"{_f(r.model)} vs {_f(r.human)} ({_f(r.low)} - {_f(r.high)}) {r.unit}",
                                f"{rel:+.0%}")))
    rows.sort(key=lambda x: -x[0])
    out = [x[1] for x in rows[:n]]
    for c in sorted(human_comparison(ga), key=lambda c: c.r):
        if c.r < LOW_R:
            out.append(("curve", c.label, f"r = {c.r:.2f}, RMS {_f(c.rms)} {c.unit}",
                        f"model range {_f(c.model_range)} vs human {_f(c.human_range)} {c.unit}"))
    return Table(("kind", "quantity", "model vs human (range)", "difference"), out)


# -- the document -------------------------------------------------------------------------

FIGURE_CAPTIONS = {
    "fig06a": "Fig. 6A: stick figure every 0.2 s over the transient.",
    "fig06b": "Fig. 6B: one steady cycle every 0.01 s.",
    "fig07": "Fig. 7: neuron states.",
    "fig08": "Fig. 8: phase portraits, first and second 10 s.",
    "fig09": "Fig. 9: global angle, its rate and the global state.",
    "fig10": "Fig. 10: u_i against Q_i and S_i.",
    "fig11": "Fig. 11: neuron profiles over the cycle.",
    "fig12": "Fig. 12: muscle torques (rhythmic, impedance, total).",
    "fig13": "Fig. 13: joint torques (active, passive, total), extensor positive.",
    "fig14": "Fig. 14: segment angles and ground reaction forces.",
    "fig15": "Model against human data (angles, moments, GRF).",
    "fig16": "Joint powers.",
}

DEFINITIONS = f"""\
* Gait events and cycles: `taga_mj.analysis.gait` (heel strike = first heel contact after the foot
  was airborne; cycle = right heel strike to the next; steady = cycles after the
  {TRANSIENT_S:g} s transient). Curves are the mean over the steady cycles of the
  right side, 0-100 % from right heel strike.
* Clinical conventions (`taga_mj.analysis.clinical`): hip flexion = theta_pelvis - theta_thigh
  (the thigh against the pelvis, which includes the pelvis tilt, as the human data's
  does); knee flexion = theta_shank - theta_thigh; ankle dorsiflexion = theta_shank -
  theta_foot - 0.5760 (0 = shank vertical, foot at the paper's 0.9948); the human data's
  0 is each subject's neutral standing posture.
* Moments: net internal joint torque T_a + T_p per kg of body mass; the paper's sign is
  extensor positive; here (as in the human data) hip flexor, knee extensor, ankle
  plantarflexor positive. Powers: torque x joint angular velocity per kg, + generation.
* GRF: heel + toe of the right foot in body weights (total mass x g), fore-aft +
  forward. The model's collision window is the first {COLLISION_WINDOW_PCT:g} % of the
  cycle (section 6: a collision-type impact that humans do not show); the human-like
  peaks and the braking peak are taken after it. Where the run has an end state, the
  GRF curves and peaks come from {FINE_CYCLES} cycles continued from it at the
  integration step (its limit cycle), because the recorded samples blunt the spikes.
* RMS difference and Pearson r: over the 101 points of the mean cycles. Human
  angles: a group of 9 (mean +- SD); moments and GRF: one subject (WBDS01, both sides).
"""


def _figure_key(p: Path) -> str:
    return p.name.split("_")[0]


#: The terms of groups that are not in Taga (1995) (the posture term, the extensions), named for the report.
NOT_IN_TAGA = {
    "extensions": ("k_swing_ankle", "b_swing_ankle", "k_swing_hip", "b_swing_hip",
                   "k_stance_knee", "b_stance_knee", "heel_pad_depth"),
    "posture": ("k_knee", "b_knee", "k_ankle", "b_ankle"),
}


def added_terms(cfg) -> list[str]:
    """``group.name = value`` of every term on in ``cfg`` that is not in Taga (1995)."""
    return [f"{g}.{k} = {getattr(getattr(cfg, g), k):g}" for g, ks in NOT_IN_TAGA.items()
            for k in ks if getattr(getattr(cfg, g), k) != 0.0]


def build(ga: GaitAnalysis, fig_paths: list[Path], run_dir: Path) -> tuple[str, str]:
    """(markdown, html) of the report."""
    cl = C.claims(ga)
    m = ga.run.metrics
    title = f"Gait report: {run_dir.name} (config '{ga.run.cfg.name}', {m.get('engine')})"
    n_hold = sum(c.verdict == C.HOLDS for c in cl)
    n_out = sum(not r.within for r in scalar_comparison(ga))
    curves = human_comparison(ga)
    summary = (f"{m.get('status')} at {ga.scalars['speed_mps']:.2f} m/s, cycle "
               f"{ga.scalars['cycle_period_s']:.3f} s, {m.get('n_strides')} steady strides. "
               f"{len(SCALAR_LABELS) - n_out} of {len(SCALAR_LABELS)} scalar metrics lie in "
               f"the human range; curve correlations r = "
               + ", ".join(f"{c.label.split(' (')[0]} {c.r:.2f}" for c in curves[:8])
               + f". {n_hold} of {len(cl)} claims of the paper hold as measured.")
    added = added_terms(ga.run.cfg)
    if added:       # a run that is not the paper's model says so first
        summary = (f"NOT THE MODEL OF TAGA (1995): this configuration switches on terms that "
                   f"the paper does not have ({', '.join(added)}; taga_mj/config/params.py: "
                   f"ExtensionParams, PostureParams). " + summary)
    sections: list[tuple[str, str | Table | list]] = [
        ("Summary", summary),
        ("Gait metrics", metrics_table(ga)),
        ("Comparison with human gait: curves", curve_table(ga)),
        ("Comparison with human gait: scalar metrics", scalar_table(ga)),
        ("The collision spike (reported separately)", collision_table(ga)),
        ("Largest differences from human gait", largest_differences(ga)),
        ("The paper's claims, measured", claims_table(cl)),
        ("Figures", [p for p in fig_paths if p.suffix == ".png"]),
        ("Definitions", DEFINITIONS),
        ("Human data", f"{human.ATTRIBUTION} See taga_mj/data/ATTRIBUTION.md."),
    ]
    md = [f"# {title}", ""]
    ht = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
          "</title><style>body{font-family:sans-serif;max-width:1200px;margin:auto;"
          "font-size:14px}table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid "
          "#bbb;padding:3px 6px;vertical-align:top;font-size:13px}th{background:#eee}"
          "img{max-width:100%;border:1px solid #ddd}</style></head><body>",
          f"<h1>{html.escape(title)}</h1>"]
    for head, body in sections:
        md += [f"## {head}", ""]
        ht.append(f"<h2>{html.escape(head)}</h2>")
        if isinstance(body, Table):
            md += [body.md(), ""]
            ht.append(body.html())
        elif isinstance(body, list):
            for p in body:
                cap = FIGURE_CAPTIONS.get(_figure_key(p), p.stem)
                rel = p.relative_to(run_dir) if p.is_relative_to(run_dir) else p
                md += [f"![{cap}]({rel.as_posix()})", "", f"*{cap}* "
                       f"([SVG]({rel.with_suffix('.svg').as_posix()}))", ""]
                b64 = base64.b64encode(p.read_bytes()).decode("ascii")
                ht.append(f"<figure><img alt='{html.escape(cap)}' src='data:image/png;base64,"
                          f"{b64}'><figcaption>{html.escape(cap)}</figcaption></figure>")
        else:
            md += [body, ""]
            if body.lstrip().startswith("*"):
                items = [x.strip()[1:].strip() for x in body.split("\n* ")]
                ht.append("<ul>" + "".join(f"<li>{html.escape(' '.join(i.split()))}</li>"
                                           for i in items) + "</ul>")
            else:
                ht.append(f"<p>{html.escape(body)}</p>")
    ht.append("</body></html>")
    return "\n".join(md), "\n".join(ht)


def report(run_dir: str | Path, *, fine: bool = True) -> tuple[Path, Path]:
    """Analyse the run in run_dir, write its figures to run_dir/figures, the report to
    run_dir/report.md and run_dir/report.html, and the mean cycle and gait events as CSV
    (:mod:`taga_mj.analysis.export`); returns the two report paths."""
    run_dir = Path(run_dir)
    ga = analyse(load_run(run_dir), fine=fine)
    figs = F.figures(ga, run_dir / FIGURE_DIR)
    md, ht = build(ga, figs, run_dir)
    out_md, out_html = run_dir / "report.md", run_dir / "report.html"
    write_csv(ga, run_dir)
    write_text(out_md, md + "\n")
    write_text(out_html, ht + "\n")
    return out_md, out_html


def main(run_dir: Path, *, fine: bool = True) -> Path:
    """``taga-mj report --run DIR``: write DIR/report.md and DIR/report.html (and the
    figures in DIR/figures); returns the path of report.md."""
    return report(run_dir, fine=fine)[0]
