#!/usr/bin/env python3
"""The default configuration beside the two tuned ones, and what bounds the fit.

    python scripts/compare_tuned.py [--duration 60] [--out renders/tune/compare]
                                    [--searches renders/tune]

1. Walks ``default``, ``tuned-paper`` and ``tuned-human`` 60 s from list K (MuJoCo native
   RK4, the ``taga-mj tune`` evaluation) into ``OUT/<name>`` with the fine (0.25 ms) GRF
   analysis (:func:`taga_mj.studies.tune.config_summary`) and writes each one's report there
   (``taga-mj report``), so the three reports sit side by side.
2. Prints a markdown table: distance to the published values (sum of squared
   log-ratios), both objectives, the scalar metrics against the human normative ranges,
   and each joint angle's and the vertical GRF's RMS, r and (angles) the fraction of the
   cycle within one SD of the human group mean (Fukuchi et al. 2018).
3. Where in the cycle each joint angle leaves the human band (one SD), stance and
   swing apart, and what holds the joints there: the stance knee's flexion and eq. 12's
   passive knee torque over 0-15 % of the cycle (loading response), the swing ankle's
   plantarflexion and the muscle torque at the ankle in swing.
4. With the searches' outputs in ``--searches`` (``renders/tune/{paper,human}``, made by
   the commands in the tuned configurations' headers), reads every walking candidate's
   terms from ``runs/*.json`` and prints each term's best value over all of them: the
   closest any walker of the searched groups came to the human data, term by term.

Writes ``OUT/compare.json``. The tables in README.md ("Tuning") are this output.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from taga_mj.analysis.gait_analysis import analyse
from taga_mj.analysis.run import load_run
from taga_mj.analysis import human
from taga_mj.studies import tune
from taga_mj.cli import main as cli
from taga_mj.files import save_json

CONFIGS = ("default", "tuned-paper", "tuned-human")
SCALARS = (("speed_mps", "speed [m/s]", 3), ("cadence_steps_per_min", "cadence [steps/min]", 1),
           ("stride_length_m", "stride [m]", 3), ("stance_fraction", "stance [cycle]", 3),
           ("double_support_fraction", "double support [cycle]", 3),
           ("hip_rom_deg", "hip range [deg]", 1), ("ankle_rom_deg", "ankle range [deg]", 1),
           ("knee_loading_flexion_deg", "knee loading flexion [deg]", 1),
           ("knee_peak_swing_flexion_deg", "knee peak swing flexion [deg]", 1),
           ("grf_first_peak_bw", "vertical GRF first peak [BW]", 2),
           ("ankle_peak_plantarflexor_moment_Nm_kg", "ankle plantarflexor moment [N m/kg]", 2))
JOINTS = ("hip", "knee", "ankle")
SEARCHES = ("paper", "human")


def _fmt(v, nd: int) -> str:
    return "-" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.{nd}f}"


def table(summaries: dict[str, dict]) -> list[str]:
    names = list(summaries)
    rows = [["", *names], ["---"] * (len(names) + 1)]

    def row(label, values):
        rows.append([label, *values])

    row("walks 60 s from list K", [str(s["walks"]) for s in summaries.values()])
    row("distance sum(log^2) to the published values",
        [_fmt(s["distance"], 4) for s in summaries.values()])
    row("objective human", [_fmt(s.get("objective_human"), 2) for s in summaries.values()])
    row("cycle period [s]", [_fmt(s["metrics"]["cycle_period_s"], 4) for s in summaries.values()])
    for key, label, nd in SCALARS:
        cells = []
        for s in summaries.values():
            sc = s.get("scalars", {}).get(key)
            cells.append("-" if sc is None else f"{_fmt(sc['model'], nd)} "
                         f"({_fmt(sc['low'], nd)}-{_fmt(sc['high'], nd)})")
        row(f"{label} (human range)", cells)
    for j in JOINTS:
        row(f"{j}: RMS [deg] / r / within 1 SD",
            [f"{s['terms'][f'{j}_rms_deg']:.1f} / {s['terms'][f'{j}_r']:.2f} / "
             f"{100 * s['terms'][f'{j}_within_1sd']:.0f} %" if "terms" in s else "-"
             for s in summaries.values()])
    row("vertical GRF: RMS [BW] / r",
        [f"{s['terms']['grf_vertical_rms_bw']:.3f} / {s['terms']['grf_vertical_r']:.2f}"
         if "terms" in s else "-" for s in summaries.values()])
    return ["| " + " | ".join(r) + " |" for r in rows]


def evidence(run_dir: Path) -> dict[str, float]:
    """Where the right side's mean cycle leaves the human band, and the torques there."""
    ga = analyse(load_run(run_dir))
    H = human.curves()
    stance = ga.phases["stance_r"]
    pct = ga.profiles["knee_r"].pct
    st = pct < stance
    out: dict[str, float] = {"stance_pct": stance}
    for j in JOINTS:
        m, h = ga.profiles[f"{j}_r"].mean, H[j]
        z = h.sd_units(m)
        out[f"{j}_out_stance"] = float(np.mean(np.abs(z[st]) > 1.0))
        out[f"{j}_out_swing"] = float(np.mean(np.abs(z[~st]) > 1.0))
        out[f"{j}_z_stance"], out[f"{j}_z_swing"] = float(np.mean(z[st])), float(np.mean(z[~st]))
    load = pct <= 15.0
    knee, tp = ga.profiles["knee_r"].mean[load], ga.profiles["T_p_knee_r"].mean[load]
    out["knee_strike_deg"], out["knee_loading_min_deg"] = float(knee[0]), float(knee.min())
    out["knee_loading_T_p_peak_Nm"] = float(tp[np.argmax(np.abs(tp))])
    ankle = ga.profiles["ankle_r"].mean
    out["ankle_swing_min_deg"] = float(ankle[~st].min())
    out["ankle_swing_min_pct"] = float(pct[~st][np.argmin(ankle[~st])])
    out["ankle_swing_T_a_mean_Nm"] = float(ga.profiles["T_a_ankle_r"].mean[~st].mean())
    out["hip_swing_max_deg"] = float(ga.profiles["hip_r"].mean[~st].max())
    out["hip_human_max_deg"] = float(H["hip"].mean.max())
    return out


def evidence_table(ev: dict[str, dict]) -> list[str]:
    rows = [["", *ev], ["---"] * (len(ev) + 1)]
    for j in JOINTS:
        rows.append([f"{j}: outside 1 SD in stance / in swing (mean z)",
                     *[f"{100 * e[f'{j}_out_stance']:.0f} % ({e[f'{j}_z_stance']:+.1f}) / "
                       f"{100 * e[f'{j}_out_swing']:.0f} % ({e[f'{j}_z_swing']:+.1f})"
                       for e in ev.values()]])
    rows.append(["knee 0-15 %: flexion at the strike -> least / peak eq. 12 knee torque",
                 *[f"{e['knee_strike_deg']:.1f} -> {e['knee_loading_min_deg']:.1f} deg / "
                   f"{e['knee_loading_T_p_peak_Nm']:.0f} N m"
                   for e in ev.values()]])
    rows.append(["swing ankle: least angle (at % cycle) / mean muscle torque",
                 *[f"{e['ankle_swing_min_deg']:.1f} deg ({e['ankle_swing_min_pct']:.0f} %) / "
                   f"{e['ankle_swing_T_a_mean_Nm']:.2f} N m" for e in ev.values()]])
    rows.append(["swing hip: greatest flexion (human mean's)",
                 *[f"{e['hip_swing_max_deg']:.1f} deg ({e['hip_human_max_deg']:.1f})"
                   for e in ev.values()]])
    return ["| " + " | ".join(r) + " |" for r in rows]


def search_bounds(searches: Path) -> dict[str, dict]:
    """For each search found: the number of walkers and each term's best over them."""
    out: dict[str, dict] = {}
    for name in SEARCHES:
        runs = sorted((searches / name / "runs").glob("*.json"))
        terms = []
        for p in runs:
            res = json.loads(p.read_text()).get("result") or {}
            if res.get("walks") and res.get("terms"):
                terms.append(res["terms"])
        if not terms:
            continue
        best = {}
        for j in JOINTS:
            best[f"{j}_rms_deg"] = min(t[f"{j}_rms_deg"] for t in terms)
            best[f"{j}_sd_rms"] = min(t[j] for t in terms)
            best[f"{j}_within_1sd"] = max(t[f"{j}_within_1sd"] for t in terms)
        best["grf_vertical_rms_bw"] = min(t["grf_vertical_rms_bw"] for t in terms)
        out[name] = {"evaluations": len(runs), "walking_with_terms": len(terms), "best": best}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--out", type=Path, default=Path("renders/tune/compare"))
    ap.add_argument("--searches", type=Path, default=Path("renders/tune"))
    args = ap.parse_args()
    t0 = time.perf_counter()
    task = tune.TuneTask("human", duration=args.duration)
    summaries = {}
    for name in CONFIGS:
        d = args.out / name
        summaries[name] = tune.config_summary(name, task, out=d)
        if summaries[name]["walks"] and cli(["report", "--run", str(d)]) != 0:
            raise SystemExit(f"taga-mj report {d} failed")
    lines = table(summaries)
    print("\n".join(lines))
    ev = {n: evidence(args.out / n) for n in CONFIGS if summaries[n]["walks"]}
    ev_lines = evidence_table(ev)
    print("\nwhere the angles leave the human band, and the torques there:\n")
    print("\n".join(ev_lines))
    bounds = search_bounds(args.searches)
    if bounds:
        print("\nbest of each term over every walking candidate of the searches:\n")
        print("| search | walkers | " + " | ".join(
            f"{j} RMS [deg] / in SD units / max within 1 SD" for j in JOINTS)
            + " | vertical GRF RMS [BW] |")
        print("|---" * (3 + len(JOINTS)) + "|")
        for name, b in bounds.items():
            x = b["best"]
            print(f"| {name} | {b['walking_with_terms']} of {b['evaluations']} | " + " | ".join(
                f"{x[f'{j}_rms_deg']:.1f} / {x[f'{j}_sd_rms']:.2f} / "
                f"{100 * x[f'{j}_within_1sd']:.0f} %" for j in JOINTS)
                + f" | {x['grf_vertical_rms_bw']:.3f} |")
    save_json(args.out / "compare.json", {"summaries": summaries, "evidence": ev,
                                          "search_bounds": bounds, "table": lines,
                                          "evidence_table": ev_lines})
    print(f"\nwrote {args.out / 'compare.json'} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
