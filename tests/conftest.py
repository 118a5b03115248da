"""Shared fixtures: the paper configuration, its geometry, its coordinate map, and
seeded random MuJoCo states."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.body import coords as C
from taga_mj.config.load import load_config
from taga_mj.config.params import Config, paper_config


@pytest.fixture(scope="session")
def cfg() -> Config:
    return paper_config()


@pytest.fixture(scope="session")
def default_cfg() -> Config:
    """The default configuration (the paper's values with q6 x 0.9): the one that walks."""
    return load_config("default")


@pytest.fixture(scope="session")
def held_cfg(cfg) -> Config:
    """The paper configuration with the switches held (``sim.switching = "held"``): the
    first-order loop that MuJoCo's own contact needs."""
    return cfg.with_sim(switching="held")


@pytest.fixture(scope="session")
def default_held_cfg(default_cfg) -> Config:
    """The default configuration with the switches held."""
    return default_cfg.with_sim(switching="held")


@pytest.fixture(scope="session")
def geom(cfg) -> B.Geometry:
    return B.Geometry.from_params(cfg.body)


@pytest.fixture(scope="session")
def coords(cfg) -> C.Coordinates:
    return C.Coordinates(cfg.body)


def _random_qpos(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random MuJoCo states (qpos, qvel), each (n, 10): angles and rates of
    either sign, the pelvis anywhere within 2 m along x and 0.3 m in height."""
    qpos = rng.normal(0.0, 0.6, (n, C.NQ))
    qpos[:, C.IX] = rng.uniform(-2, 2, n)
    qpos[:, C.IZ] = rng.uniform(-0.3, 0.3, n)
    return qpos, rng.normal(0.0, 3.0, (n, C.NQ))


@pytest.fixture(scope="session")
def random_qpos():
    """``random_qpos(rng, n)``: ``n`` seeded random (qpos, qvel), each (n, 10)."""
    return _random_qpos


# -- the stored run ----------------------------------------------------------------------
#: tests/data's 4 s walk (tests/data/README.md) as a run folder: stored file -> run file.
DATA = Path(__file__).parent / "data"
SHORT_WALK = {"short_walk.npz": "trajectory.npz", "short_walk_metrics.json": "metrics.json"}


def _stored_run(dest: Path, state: bool = False) -> Path:
    """Copy the stored short walk into ``dest`` as a run folder (``walk --out``'s files;
    with ``state`` its end state too, for what re-simulates from it); returns ``dest``."""
    files = dict(SHORT_WALK, **({"short_walk_state.npz": "state.npz"} if state else {}))
    for src, name in files.items():
        shutil.copy(DATA / src, dest / name)
    return dest


@pytest.fixture()
def short_run_dir(tmp_path) -> Path:
    """The stored short walk as a run folder of this test's own (it may write into it)."""
    return _stored_run(tmp_path)


@pytest.fixture()
def short_run_dir_with_state(tmp_path) -> Path:
    """:func:`short_run_dir` with the run's end state (``state.npz``)."""
    return _stored_run(tmp_path, state=True)


@pytest.fixture(scope="module")
def shared_short_run_dir(tmp_path_factory) -> Path:
    """The stored short walk as a run folder shared by one test module."""
    return _stored_run(tmp_path_factory.mktemp("run"))
