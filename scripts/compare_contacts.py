#!/usr/bin/env python3
"""The gait on the paper's contact beside the gait on the MJCF's own contact.

    python scripts/compare_contacts.py [--configs default,default] [--duration 60]
                                       [--out renders/contact_compare]

The comparison of :mod:`taga_mj.studies.contacts` (also ``taga-mj compare-engines --gait
SECONDS``): two walks from list K, a configuration on each contact (by default the
default on both), the scalar metrics, the GRF peaks, the RMS between the two gaits' mean
joint-angle cycles and each against the human data; prints the markdown table and writes
``OUT/compare.json``. docs/contact.md's table is this output.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from taga_mj.files import save_json
from taga_mj.studies import contacts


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
    res = contacts.compare(args.out, tuple(names), args.duration)
    print(contacts.markdown(res), end="")
    save_json(args.out / "compare.json", res)
    print(f"wrote {args.out / 'compare.json'} ({res['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
