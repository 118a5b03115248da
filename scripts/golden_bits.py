"""Make tests/data/golden_default_bits.json: the exact end state and a hash of the whole
trajectory of a 2 s walk of the default configuration from list K on each engine (the
default scheme), for the test that the extensions at zero (config group ``extensions``,
not in Taga 1995) leave the default's run bit for bit as it was before they existed
(tests/test_extensions.py).

Made on the code before the extensions (commit 908e115) with

    cd /tmp && PYTHONPATH=/path/to/checkout-at-908e115 python /path/to/scripts/golden_bits.py OUT.json

Floats are stored as float.hex() (exact); the hash is sha256 of the float64 bytes of the
recorded q, qd and c, in that order.
"""

from __future__ import annotations

import hashlib
import json
import sys

import numpy as np

from taga_mj.config.load import load_config
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import make_engine
from taga_mj.sim.simulate import simulate

DURATION = 2.0
ENGINES = ("reference", "mujoco")


def trajectory_hash(res) -> str:
    h = hashlib.sha256()
    for a in (res.q, res.qd, res.c):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def record(res) -> dict:
    f = res.final
    return {"t_end": float(f.t).hex(), "n_records": int(res.q.shape[0]),
            "final_q": [float(x).hex() for x in f.q],
            "final_qd": [float(x).hex() for x in f.qd],
            "final_c": [float(x).hex() for x in f.c],
            "trajectory_sha256": trajectory_hash(res)}


def main(out: str) -> int:
    cfg = load_config("default")
    data = {"command": "python scripts/golden_bits.py OUT.json on the code before the "
                       "extensions (commit 908e115)",
            "config": "default", "duration_s": DURATION, "engines": {}}
    for name in ENGINES:
        res = simulate(make_engine(cfg, name), NeuralController(cfg), DURATION)
        data["engines"][name] = record(res)
        print(name, res.message, data["engines"][name]["trajectory_sha256"], flush=True)
    with open(out + ".tmp", "w") as fh:
        json.dump(data, fh, indent=1)
        fh.write("\n")
    import os
    os.replace(out + ".tmp", out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
