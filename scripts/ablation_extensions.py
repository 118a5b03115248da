"""Each extension's share of the extended gait: an ablation table.

    python scripts/ablation_extensions.py --config human-extended \
        --out renders/ablation --retune-evaluations 90

For the fitted configuration ``--config`` (default ``human-extended``) and for each of
the extensions ext. 1-4 (:class:`taga_mj.config.params.ExtensionParams`, not in Taga
1995) in turn:

* **removed**: that extension's gains set to 0 (ext. 4: the heel pad depth to 0, eq. 11),
  every other value as fitted, walked 60 s from list K and analysed as the search's best
  is (:func:`taga_mj.studies.tune.config_summary`: MuJoCo native RK4, the fine GRF);
* **re-tuned**: that configuration searched again by ``taga-mj tune human`` over (d),
  (e), (f) and the remaining extensions (their coordinates, space.RANGES), from it, for
  ``--retune-evaluations`` evaluations (whole generations; seed 1, sigma0 0.1), and its
  best analysed the same way.

The fitted configuration itself and ``default`` and ``tuned-human`` are the table's
first rows. Each row: whether it walks, the human objective, per joint (hip, knee,
ankle) the RMS [deg] and r against the human mean and the fraction of the cycle within
one SD of it, the vertical GRF's first and second peaks and the collision spike [BW].
Writes OUT/ablation.json (every summary), OUT/ablation.csv and OUT/ablation.md (the
table), and each ablated configuration as OUT/<row>.toml (re-tunes in OUT/tune-<ext>/).
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import sys
from pathlib import Path

from taga_mj.config.load import load_config
from taga_mj.files import save_json, write_text
from taga_mj.studies import tune as T

#: The extensions and the values that switch each off.
EXTENSIONS = {
    "ext1_swing_ankle": ("k_swing_ankle", "b_swing_ankle"),
    "ext2_swing_hip": ("k_swing_hip", "b_swing_hip"),
    "ext3_stance_knee": ("k_stance_knee", "b_stance_knee"),
    "ext4_heel_pad": ("heel_pad_depth",),
}
#: The set angle of each extension (searched with it in a re-tune, not when it is off).
ANGLES = {"ext1_swing_ankle": "swing_ankle_angle", "ext2_swing_hip": "swing_hip_angle",
          "ext3_stance_knee": "stance_knee_angle", "ext4_heel_pad": None}
JOINTS = ("hip", "knee", "ankle")


def ablated_toml(config: str, ext: str) -> str:
    off = "\n".join(f"{k} = 0.0" for k in EXTENSIONS[ext])
    return (f"# {config} with {ext} removed (scripts/ablation_extensions.py)\n"
            f'base = "{config}"\n\n[extensions]\n{off}\n')


def row(label: str, s: dict) -> dict:
    m = s.get("metrics") or {}
    out = {"row": label, "walks": s.get("walks"), "objective": s.get("objective_human"),
           "status": m.get("status"), "t_end": m.get("t_end"),
           "misses": " ".join(s.get("misses") or [])}
    terms = s.get("terms") or {}
    for j in JOINTS:
        out[f"{j}_rms_deg"] = terms.get(f"{j}_rms_deg")
        out[f"{j}_r"] = terms.get(f"{j}_r")
        out[f"{j}_within_1sd"] = terms.get(f"{j}_within_1sd")
    sc = s.get("scalars") or {}
    for k in ("grf_first_peak_bw", "grf_second_peak_bw"):
        out[k] = (sc.get(k) or {}).get("model")
    out["grf_collision_bw"] = (s.get("grf_peaks_bw") or {}).get("collision_vertical")
    out["speed_mps"] = (sc.get("speed_mps") or {}).get("model")
    return out


def markdown(rows: list[dict]) -> str:
    def f(v, d=2):
        return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{d}f}"
    head = ("| configuration | walks | objective | " + " | ".join(
        f"{j} RMS deg / r / within 1 SD" for j in JOINTS)
        + " | GRF 1st peak | 2nd peak | collision [BW] | speed |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        joints = " | ".join("-" if r[f"{j}_rms_deg"] is None else
                            f"{f(r[f'{j}_rms_deg'], 1)} / {f(r[f'{j}_r'])} / "
                            f"{f(100 * r[f'{j}_within_1sd'], 0)} %" for j in JOINTS)
        walks = "yes" if r["walks"] else (
            f"no: falls at {r['t_end']:.2f} s" if r.get("status") == "fell" and r.get("t_end")
            else f"no ({r.get('status')}; misses {r.get('misses')})")
        lines.append(f"| {r['row']} | {walks} | {f(r['objective'])} | "
                     f"{joints} | {f(r['grf_first_peak_bw'])} | {f(r['grf_second_peak_bw'])} | "
                     f"{f(r['grf_collision_bw'])} | {f(r['speed_mps'])} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="human-extended")
    ap.add_argument("--out", default="renders/ablation", metavar="DIR")
    ap.add_argument("--retune-evaluations", type=int, default=90,
                    help="the budget of each re-tune (0: no re-tunes)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--table", action="store_true",
                    help="only write OUT/ablation.csv and .md again from OUT/ablation.json")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.table:
        import json
        d = json.loads((out / "ablation.json").read_text())
        return write_tables(out, [row(k, s) for k, s in d["summaries"].items()])
    out.mkdir(parents=True, exist_ok=True)
    load_config(args.config)                     # a bad name fails before anything runs
    summaries: dict[str, dict] = {}
    rows: list[dict] = []

    def add(label: str, config: str) -> None:
        print(f"{label}: {config}", flush=True)
        s = T.config_summary(config)
        summaries[label] = s
        rows.append(row(label, s))
        print("  " + ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                               for k, v in rows[-1].items() if k != "row"), flush=True)
        save_json(out / "ablation.json", {"config": args.config, "summaries": summaries,
                                          "rows": rows,
                                          "retune_evaluations": args.retune_evaluations})

    for name in ("default", "tuned-human", args.config):
        add(name, name)
    for ext in EXTENSIONS:
        path = out / f"{ext}-removed.toml"
        write_text(path, ablated_toml(args.config, ext))
        add(f"{ext} removed", str(path))
        if args.retune_evaluations > 0:
            rest = [f"extensions.{k}" for e, ks in EXTENSIONS.items() if e != ext for k in ks]
            rest += [f"extensions.{ANGLES[e]}" for e in EXTENSIONS if e != ext and ANGLES[e]]
            groups = ",".join(["d", "e", "f"] + rest)
            tdir = out / f"tune-{ext}"
            T.tune("human", tdir, groups=groups, evaluations=args.retune_evaluations,
                   seed=1, jobs=args.jobs, sigma0=0.1, duration=60.0, start=str(path),
                   resume=(tdir / "checkpoint.pkl").exists())
            if (tdir / "best.toml").exists():
                add(f"{ext} removed, re-tuned", str(tdir / "best.toml"))
    return write_tables(out, rows)


def write_tables(out: Path, rows: list[dict]) -> int:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    write_text(out / "ablation.csv", buf.getvalue())
    write_text(out / "ablation.md", markdown(rows))
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
