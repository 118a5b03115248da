"""Shared fixtures: the paper configuration, its geometry, its coordinate map, and
seeded random MuJoCo states."""

from __future__ import annotations

import dataclasses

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
    loop of before issue 17, which MuJoCo's own contact needs."""
    return dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, switching="held"))


@pytest.fixture(scope="session")
def default_held_cfg(default_cfg) -> Config:
    """The default configuration with the switches held."""
    return dataclasses.replace(default_cfg, sim=dataclasses.replace(default_cfg.sim,
                                                                    switching="held"))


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
