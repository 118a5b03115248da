"""Write taga_mj/data/scorecard_walkers.json: the 60 s walkers of the readings and
transcription campaigns, the candidates of ``taga-mj experiment scorecard``.

    python scripts/scorecard_walkers.py \
        held=RUNS/transcriptions/transcriptions.json held=RUNS/readings/readings.json \
        located=RUNS/transcriptions-coupled-located/transcriptions.json \
        located=RUNS/readings-coupled-located/readings.json

Each argument is SETTING=FILE, SETTING a name of ``taga_mj.studies.scorecard.SETTINGS`` (the
scheme and switching that campaign ran on).
"""

from __future__ import annotations

import sys
from pathlib import Path

from taga_mj.studies import scorecard as S
from taga_mj.files import save_json


def main(argv: list[str]) -> int:
    if not argv or any("=" not in a for a in argv):
        print(__doc__, file=sys.stderr)
        return 2
    known = {s[0] for s in S.SETTINGS}
    found: dict[tuple, dict] = {}
    for a in argv:
        setting, path = a.split("=", 1)
        if setting not in known:
            print(f"{a}: the setting must be one of {sorted(known)}", file=sys.stderr)
            return 2
        for w in S.walkers_from({setting: Path(path)}):
            old = found.setdefault(tuple(sorted(w["sets"])), {**w, "found_by": []})
            old["found_by"] = sorted(set(old["found_by"]) | set(w["found_by"]))
    walkers = sorted(found.values(), key=lambda w: (w["origin"], w["label"]))
    save_json(S.WALKERS, {
        "command": "python scripts/scorecard_walkers.py " + " ".join(
            f"{a.split('=', 1)[0]}=.../{Path(a.split('=', 1)[1]).parent.name}/"
            f"{Path(a).name}" for a in argv),
        "campaigns": {"held": "taga-mj experiment transcriptions / readings (MuJoCo native "
                              "RK4, held)",
                      "located": "transcriptions.run / readings.run with engine={'mode': "
                                 "'coupled'}, sets=('sim.switching=located',)"},
        "walkers": walkers})
    print(f"wrote {S.WALKERS}: {len(walkers)} walkers")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
