#!/usr/bin/env python3
"""The gait on the paper's contact beside the gait on the MJCF's own contact.

    python scripts/compare_contacts.py [--configs default,default] [--duration 60]
                                       [--out renders/contact_compare]

Runs ``taga-mj walk`` twice from list K (the default scheme, 60 s): a configuration on
the paper's contact (eq. 11 and eq. 12 as forces) and one on MuJoCo's own contact and
joint limits (``--contact mujoco``), by default the default configuration on both, each
into ``OUT/<contact>``; analyses both as ``taga-mj report`` does (steady cycles after
the transient, GRF peaks from 0.25 ms fine cycles) and prints a markdown table: the
scalar metrics, the GRF peaks, the RMS difference between the two gaits' mean joint
angle curves, and each gait's RMS and r against the human group mean (Fukuchi et al.
2018). Writes ``OUT/compare.json``. The comparison in README.md is this output.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


from taga_mj.analysis.comparison import human_comparison
from taga_mj.analysis.cycles import rms_difference
from taga_mj.analysis.gait_analysis import analyse
from taga_mj.analysis.run import load_run
from taga_mj.cli import main as cli
from taga_mj.files import save_json

#: The contacts compared, in the table's order.
CONTACTS = ("paper", "mujoco")
SCALARS = (("speed_mps", "speed [m/s]"), ("cycle_period_s", "cycle period [s]"),
           ("cadence_steps_per_min", "cadence [steps/min]"), ("stride_length_m", "stride [m]"),
           ("stance_fraction", "stance [cycle]"), ("double_support_fraction",
                                                   "double support [cycle]"))
ANGLES = (("hip_r", "hip flexion"), ("knee_r", "knee flexion"), ("ankle_r", "ankle dorsiflexion"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", default="default,default", metavar="PAPER,MUJOCO",
                    help="the configuration on eq. 11's contact and the one on MuJoCo's "
                         "(default: default,default)")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--out", type=Path, default=Path("renders/contact_compare"))
    args = ap.parse_args()
    names = args.configs.split(",")
    if len(names) != 2:
        ap.error(f"--configs: two names, PAPER,MUJOCO (got {args.configs!r})")
    RUNS = tuple(zip(CONTACTS, names))
    t0 = time.perf_counter()
    ga = {}
    for contact, config in RUNS:
        d = args.out / contact
        rc = cli(["walk", "--contact", contact, "--config", config, "--duration",
                  f"{args.duration:g}", "--out", str(d)])
        if rc != 0:
            raise SystemExit(f"the walk on the {contact} contact failed (exit {rc})")
        ga[contact] = analyse(load_run(d))
    out: dict = {"runs": {c: {"config": cfg, "dir": str(args.out / c)} for c, cfg in RUNS}}
    rows = []
    for key, label in SCALARS:
        v = {c: float(ga[c].scalars[key]) for c, _ in RUNS}
        rows.append((label, v["paper"], v["mujoco"]))
        out.setdefault("scalars", {})[key] = v
    for key in ga["paper"].peaks:
        v = {c: float(ga[c].peaks[key]) for c, _ in RUNS}
        unit = "% cycle" if key.endswith("_pct") else "BW"
        rows.append((f"GRF {key} [{unit}]", v["paper"], v["mujoco"]))
        out.setdefault("grf_peaks", {})[key] = v
    between = {}
    for key, label in ANGLES:
        a, b = ga["paper"].profiles[key], ga["mujoco"].profiles[key]
        between[key] = rms_difference(a.mean, b.mean)
    out["angle_rms_between_deg"] = between
    human = {c: {r.label: {"rms": r.rms, "r": r.r, "unit": r.unit}
                 for r in human_comparison(ga[c])} for c, _ in RUNS}
    out["human"] = human
    print(f"| metric | paper contact (`{names[0]}`) | MuJoCo contact (`{names[1]}`) |")
    print("|---|---|---|")
    for label, p, m in rows:
        print(f"| {label} | {p:.4g} | {m:.4g} |")
    for key, label in ANGLES:
        print(f"| {label}: RMS between the two gaits [deg] | {between[key]:.1f} (the two "
              "mean curves) | |")
    for label in human["paper"]:
        hp, hm = human["paper"][label], human["mujoco"][label]
        print(f"| {label} vs human: RMS [{hp['unit']}] / r | {hp['rms']:.3g} / {hp['r']:.2f} "
              f"| {hm['rms']:.3g} / {hm['r']:.2f} |")
    out["wall_s"] = time.perf_counter() - t0
    save_json(args.out / "compare.json", out)
    print(f"wrote {args.out / 'compare.json'} ({out['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
