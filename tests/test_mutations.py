"""No input reaches a traceback: seeded random mutations of the shipped
configuration, experiment and sweep files (keys removed, renamed, retyped, values out of
range, NaN, huge, negative, wrong nesting) go through the real command line
(``taga_mj.entry.main``: ``config --config FILE``, ``experiment FILE --check``,
``sweep FILE --check``); each must end in exit status 0 or 2, never in an exception."""

from __future__ import annotations

import json
import math
import random
import tomllib
import traceback
from importlib import resources
from pathlib import Path

import pytest

from taga_mj.entry import main

N_FILES = 520
SEED = 20261221

SWEEP_BASE = {"sweep": {"grid": {"oscillator.u0": [5.5, 6.0], "sensory.q6": [2.7, 3.0]}},
              "task": {"config": "default", "duration": 2.0, "engine": "mujoco",
                       "mode": "coupled"}}


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(d: dict, prefix: str = "") -> str:
    """A small TOML writer for these files: scalars and lists of scalars first, then
    tables ([a.b]) and arrays of tables ([[a]])."""
    out, tables = [], []
    for k, v in d.items():
        key = json.dumps(k)
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v))
        else:
            out.append(f"{key} = {_toml_value(v)}")
    for k, v in tables:
        name = f"{prefix}{json.dumps(k)}"
        if isinstance(v, dict):
            out.append(f"\n[{name}]")
            out.append(to_toml(v, name + "."))
        else:
            for row in v:
                out.append(f"\n[[{name}]]")
                out.append("\n".join(f"{json.dumps(a)} = {_toml_value(b)}" for a, b in row.items()))
    return "\n".join(x for x in out if x != "")


def _paths(d, here=()):
    """Every (path, value) of a nested dict/list."""
    for k, v in (d.items() if isinstance(d, dict) else enumerate(d)):
        yield here + (k,), v
        if isinstance(v, (dict, list)) and not (isinstance(v, list) and v
                                                and not isinstance(v[0], dict)):
            yield from _paths(v, here + (k,))


_ODD = [float("nan"), float("inf"), -1.0, 0.0, 1e300, -1e300, 1e-300, "x", "", True, [],
        [1, 2, 3], {"a": 1}, 10**30, -7, "nan", [[1, 2]], 3.5]


def mutate(d: dict, rng: random.Random) -> dict:
    """One to three random mutations of a deep copy of ``d``."""
    d = json.loads(json.dumps(d))
    for _ in range(rng.randint(1, 3)):
        paths = list(_paths(d))
        if not paths:
            break
        path, value = rng.choice(paths)
        parent = d
        for k in path[:-1]:
            parent = parent[k]
        last = path[-1]
        op = rng.choice(("remove", "rename", "retype", "odd", "nest", "wrap", "scale"))
        if op == "remove":
            del parent[last]
        elif op == "rename" and isinstance(parent, dict):
            parent[str(last) + rng.choice(("x", "_", "2"))] = parent.pop(last)
        elif op == "retype":
            parent[last] = (str(value) if not isinstance(value, str)
                            else (rng.random() * 10 if rng.random() < 0.5 else [value]))
        elif op == "odd":
            parent[last] = rng.choice(_ODD)
        elif op == "nest" and isinstance(parent, dict):
            parent[last] = {"value": value}
        elif op == "wrap":
            parent[last] = [value, value]
        elif op == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
            parent[last] = value * rng.choice((-1.0, 1e6, -1e6, 0.0, 1e-9))
    return d


def _sources():
    cfg_dir = resources.files("taga_mj.config") / "configs"
    exp_dir = resources.files("taga_mj.config") / "experiments"
    out = []
    for p in sorted(cfg_dir.iterdir()):
        if p.name.endswith(".toml"):
            out.append(("config", tomllib.loads(p.read_text())))
    for p in sorted(exp_dir.iterdir()):
        if p.name.endswith(".toml"):
            out.append(("experiment", tomllib.loads(p.read_text())))
    out.append(("experiment", tomllib.loads((Path(__file__).parent.parent / "docs" / "data" /
                                              "initiation" / "initiation-first-found.toml").read_text())))
    out.append(("sweep", SWEEP_BASE))
    return out


def _argv(kind: str, path: Path, out: Path) -> list[str]:
    if kind == "config":
        return ["config", "--config", str(path)]
    if kind == "experiment":
        return ["experiment", str(path), "--check"]
    return ["sweep", str(path), "--check"]


def test_the_writer_round_trips_every_source():
    for kind, d in _sources():
        assert tomllib.loads(to_toml(d)) == d, kind


@pytest.mark.filterwarnings("ignore")
def test_mutated_files_end_in_status_0_or_2_never_a_traceback(tmp_path, capsys):
    rng = random.Random(SEED)
    sources = _sources()
    statuses = {0: 0, 2: 0}
    failures = []
    for i in range(N_FILES):
        kind, base = sources[i % len(sources)]
        data = mutate(base, rng)
        path = tmp_path / f"m{i:03d}.toml"
        try:
            path.write_text(to_toml(data))
        except TypeError:
            continue
        out = tmp_path / f"out{i:03d}"
        try:
            rc = main(_argv(kind, path, out))
        except SystemExit as e:          # argparse's own refusals
            rc = e.code
        except BaseException:            # noqa: BLE001 - any exception is the failure
            failures.append(f"{path.name} ({kind}):\n{path.read_text()}\n"
                            f"{traceback.format_exc()}")
            continue
        if rc not in (0, 2):
            failures.append(f"{path.name} ({kind}): exit status {rc}\n{path.read_text()}")
        else:
            statuses[rc] += 1
        assert not out.exists(), f"{path.name}: a check wrote {out}"
    capsys.readouterr()
    assert not failures, f"{len(failures)} of {N_FILES} files:\n\n" + "\n\n".join(failures[:5])
    assert statuses[2] > 0.5 * N_FILES and sum(statuses.values()) >= 500
