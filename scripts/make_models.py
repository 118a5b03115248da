#!/usr/bin/env python
"""Regenerate models/taga8.xml, models/scene.xml and models/scene_paper.xml.

    .venv/bin/python scripts/make_models.py            # the default configuration
    .venv/bin/python scripts/make_models.py --config my.toml --out /tmp/models

The committed files are this script's output for the default configuration: the
paper's body, list K as the keyframe, and the MuJoCo contact and limit parameters
with which the MJCF's own contact carries the default's gait (models/README.md). The
body is the paper's; the contact and limit attributes are what the paper-exact mode
disables; scene_paper.xml declares eq. 11 and eq. 12 for mj_step
(taga_mj.model.body.in_step). tests/test_mjcf.py fails when the files are out of date.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from taga_mj.model.body.mjcf import write_models
from taga_mj.config.load import load_config

ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=None, help="named configuration or TOML file (default: default)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="GROUP.NAME=VALUE",
                    help="parameter override, repeatable")
    ap.add_argument("--out", type=Path, default=ROOT / "models", help="output folder (default: models/)")
    args = ap.parse_args(argv)
    cfg = load_config(args.config if args.config else "default", args.sets)
    for path in write_models(cfg, args.out):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
