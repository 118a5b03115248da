"""A stored run: the files of a run folder (:data:`RUN_FILES`: ``metrics.json``,
``trajectory.npz``, ``state.npz``), written by :func:`write_run` (``taga-mj walk``) and
read back by :func:`load_run` as a :class:`Run`, the record every analysis reads."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..config.load import config_of_run
from ..config.params import Config
from ..errors import ConfigError
from ..files import save_json, save_npz
from ..model.body import segments as B
from ..sim.simulate import SimResult, save_state
from .gait import nan_to_none, run_metrics


#: The files of a run folder (:func:`write_run`, read by :func:`taga_mj.analysis.run.load_run`).
RUN_FILES = ("metrics.json", "trajectory.npz", "state.npz")
#: The arrays every trajectory holds (:func:`load_run` refuses a file without one).
REQUIRED_ARRAYS = ("t", "q", "qd", "F_g")


def write_run(out, res: SimResult, cfg: Config, **info) -> dict:
    """``out``/metrics.json, trajectory.npz and state.npz of a run (:data:`RUN_FILES`, the
    files of ``taga-mj walk``): the gait metrics (:func:`taga_mj.analysis.gait.run_metrics`), the
    run's status, timing and configuration, and ``info`` (engine options, controller,
    ...). Returns the metrics as written."""
    out = Path(out)
    m = run_metrics(res)
    metrics = {
        "status": "interrupted" if res.status == "interrupted" else m["status"],
        "message": res.message, "t_end": float(res.t[-1]), "t_fall": res.t_fall,
        **{k: v for k, v in m.items() if k not in ("status", "t_end")},
        "engine": res.engine, **info, "wall_s": res.wall_s,
        "realtime_factor": (res.t[-1] - res.t[0]) / res.wall_s if res.wall_s > 0 else None,
        "record_dt": res.record_dt, "config": cfg.to_dict()}
    metrics = nan_to_none(metrics)
    save_npz(out / "trajectory.npz", res.arrays())
    save_state(out / "state.npz", res.final)
    save_json(out / "metrics.json", metrics)
    return metrics


@dataclass(frozen=True, eq=False)
class Run:
    """A run's record: the arrays of ``trajectory.npz`` and its ``metrics.json``.

    Attributes:
      arrays: name -> array (see :meth:`taga_mj.sim.simulate.SimResult.arrays`).
      metrics: the metrics dict; cfg: its configuration; path: the run folder.
    """

    arrays: Mapping[str, np.ndarray]
    metrics: Mapping
    cfg: Config
    path: Path | None = None

    def __getitem__(self, k: str) -> np.ndarray:
        return self.arrays[k]

    def __contains__(self, k: str) -> bool:
        return k in self.arrays

    def get(self, k: str) -> np.ndarray | None:
        """The array ``k``, or None where the run has none (``u``, ``s_g``: no neural
        controller)."""
        return self.arrays.get(k)

    @property
    def t(self) -> np.ndarray:
        return self.arrays["t"]

    @property
    def q(self) -> np.ndarray:
        """(n, 24) inertial coordinates (x, y, theta of the 8 segments)."""
        return self.arrays["q"]

    @property
    def F_g(self) -> np.ndarray:
        """(n, 4, 2) ground forces, order :data:`taga_mj.model.body.segments.CONTACTS`."""
        return self.arrays["F_g"]

    @property
    def theta(self) -> np.ndarray:
        """(n, 8) inertial angles."""
        return self.arrays["q"][:, B.TH]

    @property
    def dtheta(self) -> np.ndarray:
        return self.arrays["qd"][:, B.TH]

    @property
    def mass(self) -> float:
        """Total body mass [kg] (sum of the segments, list J(a))."""
        return B.Geometry.from_params(self.cfg.body).total_mass

    @property
    def weight(self) -> float:
        """Body weight [N]."""
        return self.mass * self.cfg.body.g

    @property
    def dt(self) -> float:
        return self.cfg.sim.dt


def load_run(run_dir: str | Path, keys: Sequence[str] | None = None) -> Run:
    """Read ``run_dir/trajectory.npz`` and ``run_dir/metrics.json``: every array, or only
    those of ``keys`` that the file holds (a video reads a few of them); the file must
    hold :data:`REQUIRED_ARRAYS` either way."""
    run_dir = Path(run_dir)
    for f in ("trajectory.npz", "metrics.json"):
        if not (run_dir / f).exists():
            raise FileNotFoundError(f"{run_dir / f} not found; make it with "
                                    f"`taga-mj walk --out {run_dir}`")
    try:
        with np.load(run_dir / "trajectory.npz") as z:
            names = z.files
            arrays = {k: z[k] for k in names if keys is None or k in keys}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ConfigError(f"{run_dir / 'trajectory.npz'}: not a readable .npz file (truncated "
                          f"or damaged? {e})") from None
    for k in REQUIRED_ARRAYS:
        if k not in names:
            raise ConfigError(f"{run_dir / 'trajectory.npz'}: not a taga-mj trajectory (no "
                              f"'{k}'; write one with taga-mj walk)")
    try:
        metrics = json.loads((run_dir / "metrics.json").read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(f"{run_dir / 'metrics.json'}: not valid JSON ({e})") from None
    if not isinstance(metrics, dict):
        raise ConfigError(f"{run_dir / 'metrics.json'}: not a taga-mj metrics file")
    return Run(arrays, metrics, config_of_run(metrics), run_dir)
