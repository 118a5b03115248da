"""Write taga_mj/config/experiments/start-walk-stop.toml: quiet standing,
the shipped initiation protocol, walking, the shipped stop protocol, standing again, as one
experiment.

    python scripts/start_walk_stop.py --walk 8 --stand 12

The two protocols are the shipped files' own (``taga-mj experiment initiation`` and
``taga-mj experiment stop``), unchanged but for the stop's clock. The stop protocol is timed
from its onset t_0, a fixed time after a right heel strike (17.6 % of the cycle in
stop.toml). Here the onset is set the same time after the first right heel strike at or
after ``--walk`` s of the initiation run on MuJoCo coupled (the experiment's own scheme). The
run is deterministic, so the onset lands at the same phase in the combined run: up to the
onset the two runs are the same. Every time of stop.toml moves by (new t_0 - its t_0).
On another scheme the strikes move by a few tenths of a millisecond (the engines agree to
1e-6 in the stop check), so the file holds there too.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tomllib
from importlib import resources
from pathlib import Path

from taga_mj.analysis.gait import right_heel_strikes
from taga_mj.files import write_text
from taga_mj.studies import experiment as E

OUT = Path(__file__).resolve().parents[1] / "taga_mj" / "config" / "experiments" / \
    "start-walk-stop.toml"


def shipped(name: str) -> dict:
    return tomllib.loads((resources.files("taga_mj.config") / "experiments" /
                          f"{name}.toml").read_text())


def onset_offset(stop: dict) -> tuple[float, float]:
    """(t_0 of stop.toml, the time from the right heel strike before it to t_0), the strike
    from the stop experiment's own unperturbed run."""
    exp = E.load("stop")
    t0 = float(stop["u0"]["course"][1][0])              # u0 held at 6 until the onset
    r = E.run(dataclasses.replace(exp, duration=t0 + 0.1)).baseline
    s = right_heel_strikes(r)
    return t0, t0 - float(s[s <= t0][-1])


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walk", type=float, default=8.0,
                    help="walk at least this long [s] from the standing start before the stop")
    ap.add_argument("--stand", type=float, default=12.0,
                    help="the run goes on this long [s] after the stop's onset")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    init, stop = shipped("initiation"), shipped("stop")
    t0_stop, offset = onset_offset(stop)
    exp = E.load("initiation")
    r = E.run(dataclasses.replace(exp, duration=args.walk + 2.0)).perturbed
    s = right_heel_strikes(r)
    t_hs = float(s[s >= args.walk][0])
    t0 = t_hs + offset
    shift = t0 - t0_stop
    print(f"stop.toml: onset {t0_stop:.4f} s, {offset:.4f} s after a right heel strike; "
          f"here the strike at {t_hs:.4f} s, onset {t0:.4f} s (shift {shift:+.4f} s)")
    u0 = [list(p) for p in init["u0"]["course"]]
    if abs(u0[-1][1] - stop["u0"]["course"][0][1]) > 0:
        raise SystemExit("the initiation's last u0 is not the stop's first")
    u0 += [[t + shift, v] for t, v in stop["u0"]["course"] if t + shift > u0[-1][0]]
    inputs = init.get("input", []) + [
        {**i, "t_on": i["t_on"] + shift, "t_off": i["t_off"] + shift} for i in stop.get("input", [])]
    changes = init.get("change", []) + [{**c, "t": c["t"] + shift} for c in stop.get("change", [])]
    duration = t0 + args.stand
    head = (f"# Start, walk, stop: quiet standing, the shipped initiation\n"
            f"# protocol (initiation.toml), walking, the shipped stop protocol (stop.toml) with its\n"
            f"# onset {offset:.4f} s after the first right heel strike at or after {args.walk:g} s\n"
            f"# ({t_hs:.4f} s on MuJoCo coupled: onset {t0:.4f} s, every stop time {shift:+.4f} s),\n"
            f"# and {args.stand:g} s after it. Made by\n#\n"
            f"#   python scripts/start_walk_stop.py --walk {args.walk:g} --stand {args.stand:g}\n#\n"
            f"# Run it with `taga-mj experiment start-walk-stop`; measure = \"initiation+stop\" adds\n"
            f"# both protocols' measures to experiment.json.\n")
    rows = [head,
            'name = "start-walk-stop"',
            'description = "quiet standing, the initiation protocol, walking, the stop protocol, '
            'standing again (scripts/start_walk_stop.py)"',
            f'config = "{init["config"]}"',
            'measure = "initiation+stop"',
            f"stop_at = {t0!r}",
            f"duration = {duration!r}",
            "[set]"]
    rows += [f'"{k}" = {toml_value(v)}' for k, v in init["set"].items()]
    rows += ["[start]"] + [f"{k} = {toml_value(v)}" for k, v in init["start"].items()]
    rows += ["[u0]", f"course = {toml_value(u0)}"]
    for i in inputs:
        rows += ["[[input]]"] + [f"{k} = {toml_value(i[k])}" for k in ("neurons", "amplitude",
                                                                        "t_on", "t_off")]
    for c in sorted(changes, key=lambda c: c["t"]):
        rows += ["[[change]]"] + [f"{k} = {toml_value(c[k])}" for k in ("key", "value", "t")]
    write_text(Path(args.out), "\n".join(rows) + "\n")
    E.load(args.out)                        # the file it wrote is a valid experiment
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
