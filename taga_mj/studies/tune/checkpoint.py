"""The search's checkpoint (:mod:`taga_mj.studies.tune`, "Resume"): the settings, the
generation, the pickled CMA-ES state and every evaluation, written atomically after
each generation, read back by ``--resume``, and the settings that differ from it."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any, Mapping

from ...errors import ConfigError
from ...files import atomic_write

#: The checkpoint's file in the output folder, and the version of its layout.
CHECKPOINT = "checkpoint.pkl"
CHECKPOINT_VERSION = 1


def load_checkpoint(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            ck = pickle.load(fh)
    except Exception as e:            # a damaged or foreign file, a missing class
        raise ConfigError(f"{path} cannot be read ({type(e).__name__}: {e}); give another "
                          "output folder") from None
    if not isinstance(ck, dict) or ck.get("version") != CHECKPOINT_VERSION:
        raise ConfigError(f"{path} is not a checkpoint of this taga-mj tune; give another "
                          "output folder")
    return ck


def save_checkpoint(path: Path, ck: Mapping[str, Any]) -> None:
    def w(tmp):
        with open(tmp, "wb") as fh:
            pickle.dump(dict(ck), fh, protocol=pickle.HIGHEST_PROTOCOL)
    atomic_write(path, w, suffix=".pkl")


def setting_differences(old: Mapping, new: Mapping) -> list[str]:
    """The settings that differ between a checkpoint's and these, one phrase each."""
    out = []
    for k in list(old) + [k for k in new if k not in old]:
        a, b = old.get(k), new.get(k)
        if json.dumps(a) == json.dumps(b):
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            out += [f"{k}.{d}" for d in setting_differences(a, b)]
        elif isinstance(a, list) and isinstance(b, list) and len(a) + len(b) > 8:
            out.append(f"{k}: {len(a)} values in the checkpoint, {len(b)} now"
                       if len(a) != len(b) else f"{k}: other values than in the checkpoint")
        else:
            out.append(f"{k}: {a!r} in the checkpoint, {b!r} now")
    return out
