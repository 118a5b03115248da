"""A stored run: the files of a run folder (:data:`RUN_FILES`: ``metrics.json``,
``trajectory.npz``, ``state.npz``), written by :func:`write_run` from a run in memory or
by :class:`RunWriter` as the run goes (``taga-mj walk``: memory that does not grow with
the duration), and read back by :func:`load_run` as a :class:`Run`, the record every
analysis reads."""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..config.load import config_of_run
from ..config.params import Config
from ..errors import ConfigError
from ..files import NpzAppender, save_json, save_npz, staged
from ..model.body import segments as B
from ..model.neural.controller import ControllerRecord
from ..sim.simulate import SimResult, save_state
from .gait import current_global_state, nan_to_none, run_metrics


#: The files of a run folder (:func:`write_run`, read by :func:`taga_mj.analysis.run.load_run`).
RUN_FILES = ("metrics.json", "trajectory.npz", "state.npz")
#: The arrays every trajectory holds (:func:`load_run` refuses a file without one), with
#: the shape of one record; they are finite.
REQUIRED_ARRAYS = ("t", "q", "qd", "F_g")
_ROW_SHAPES = {"t": (), "q": (B.N_Q,), "qd": (B.N_Q,), "F_g": (len(B.CONTACTS), 2)}
#: The arrays of a trajectory that are not time series (:meth:`SimResult.arrays`
#: ``series=False``): these, and the final state's ``final_*``.
_NOT_SERIES = ("contact_events", "contact_initial")
#: What the values of metrics.json are, where a reader uses them: text, flags, and
#: numbers (finite; the last two > 0); each may be null.
_TEXT = ("status", "message", "engine", "mode", "integrator", "contact", "controller")
_FLAGS = ("heel_first", "state_sequence_ok")
_NUMBERS = ("t_end", "t_fall", "duration_s", "distance_m", "speed_mps", "n_strides",
            "cadence_steps_per_min", "stride_length_m", "cycle_period_cv", "stance_fraction",
            "double_support_fraction", "step_time_left_s", "step_time_right_s",
            "step_asymmetry", "late_speed_mps", "wall_s", "realtime_factor",
            "cycle_period_s", "record_dt")


def write_run(out, res: SimResult, cfg: Config, **info) -> dict:
    """``out``/metrics.json, trajectory.npz and state.npz of a run (:data:`RUN_FILES`, the
    files of ``taga-mj walk``): the gait metrics (:func:`taga_mj.analysis.gait.run_metrics`), the
    run's status, timing and configuration, and ``info`` (engine options, controller,
    ...). Returns the metrics as written."""
    with staged(out) as tmp:
        save_npz(tmp / "trajectory.npz", res.arrays())
        return _write_rest(tmp, res, run_metrics(res), res.t, cfg, info)


def _write_rest(out: Path, res: SimResult, m: dict, t: np.ndarray, cfg: Config,
                info: dict) -> dict:
    """``out``/state.npz and metrics.json of a run whose gait metrics are ``m`` and record
    times ``t`` (:func:`write_run`, :meth:`RunWriter.finish`); returns the metrics."""
    metrics = {
        "status": "interrupted" if res.status == "interrupted" else m["status"],
        "message": res.message, "t_end": float(t[-1]), "t_fall": res.t_fall,
        **{k: v for k, v in m.items() if k not in ("status", "t_end")},
        "engine": res.engine, **res.scheme, **info, "wall_s": res.wall_s,
        "realtime_factor": (t[-1] - t[0]) / res.wall_s if res.wall_s > 0 else None,
        "record_dt": res.record_dt, "steps": res.steps, "config": cfg.to_dict()}
    metrics = nan_to_none(metrics)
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
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as e:
        raise ConfigError(f"{run_dir / 'trajectory.npz'}: not a readable .npz file (truncated "
                          f"or damaged? {e})") from None
    try:
        metrics = json.loads((run_dir / "metrics.json").read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(f"{run_dir / 'metrics.json'}: not valid JSON ({e})") from None
    if not isinstance(metrics, dict):
        raise ConfigError(f"{run_dir / 'metrics.json'}: not a taga-mj metrics file")
    _check_metrics(run_dir / "metrics.json", metrics)
    _check_arrays(run_dir / "trajectory.npz", names, arrays,
                  neural=metrics.get("controller", "neural") == "neural")
    return Run(arrays, metrics, config_of_run(metrics), run_dir)


def _check_arrays(path: Path, names: Sequence[str], arrays: Mapping[str, np.ndarray],
                  neural: bool) -> None:
    """Refuse (ConfigError naming ``path`` and the array) a trajectory that does not hold
    :data:`REQUIRED_ARRAYS` (and, for a neural controller's run, the controller's
    record, :class:`~taga_mj.model.neural.controller.ControllerRecord`), or whose loaded
    arrays are not a run's: of numbers, the time series all as long as ``t``, the
    required ones of their shape and finite."""
    need = REQUIRED_ARRAYS + (ControllerRecord._fields if neural else ())
    missing = [k for k in need if k not in names]
    if missing:
        raise ConfigError(f"{path}: not a taga-mj trajectory (no {', '.join(missing)}; "
                          "write one with taga-mj walk)")
    n = len(arrays["t"]) if "t" in arrays and arrays["t"].ndim == 1 else None
    for k, a in arrays.items():
        if a.dtype.kind not in "biuf":
            raise ConfigError(f"{path}: {k} holds {a.dtype}, not numbers (damaged?)")
        series = k not in _NOT_SERIES and not k.startswith("final_")
        if k in _ROW_SHAPES and a.shape[1:] != _ROW_SHAPES[k] or series and n is not None and (
                a.ndim == 0 or a.shape[0] != n):
            raise ConfigError(f"{path}: {k} has shape {a.shape}, not that of a run of "
                              f"{n if n is not None else 'n'} records (damaged?)")
        if k in _ROW_SHAPES and not np.isfinite(a).all():
            raise ConfigError(f"{path}: {k} holds values that are not finite (damaged?)")
    if n == 0:
        raise ConfigError(f"{path}: holds no records (damaged?)")


def _check_metrics(path: Path, metrics: Mapping) -> None:
    """Refuse (ConfigError naming ``path`` and the key) a metrics.json whose values that
    readers use are not what :func:`write_run` writes (:data:`_TEXT`, :data:`_FLAGS`,
    :data:`_NUMBERS`; the configuration is read by
    :func:`~taga_mj.config.load.config_of_run`)."""
    for k, v in metrics.items():
        if v is None:
            continue
        if k in _TEXT and not isinstance(v, str) or k in _FLAGS and not isinstance(v, bool):
            raise ConfigError(f"{path}: {k} is {v!r}, not a {'text' if k in _TEXT else 'flag'}")
        if k in _NUMBERS and (isinstance(v, bool) or not isinstance(v, (int, float))
                              or not math.isfinite(v)
                              or k in ("cycle_period_s", "record_dt") and v <= 0):
            raise ConfigError(f"{path}: {k} is {v!r}, not a finite number"
                              + (" > 0" if k in ("cycle_period_s", "record_dt") else ""))


class RunWriter:
    """A run folder written as the run goes, in memory that does not grow with the run
    (``taga-mj walk``): a ``with`` block in which it is :func:`~taga_mj.sim.simulate.
    simulate`'s ``sink``. Each chunk's records are appended to trajectory.npz's arrays
    on disk (:class:`~taga_mj.files.NpzAppender`); :meth:`finish` reads back what the
    gait metrics need (time, pelvis x, current global state: 17 bytes a record) and
    writes the rest. The files are those :func:`write_run` writes for the same run,
    every array to the bit, and appear together when the block ends
    (:func:`~taga_mj.files.staged`); a block left by an exception leaves none of them.
    After :meth:`finish`, ``gait`` holds the gait metrics as computed (before they are
    made JSON-safe) and ``span`` the first and last record time."""

    def __init__(self, out):
        self.out = Path(out)
        self.gait: dict | None = None
        self.span: tuple[float, float] | None = None

    def __enter__(self) -> RunWriter:
        self._staged = staged(self.out)
        #: the hidden folder the files are written into until the block ends (a file
        #: put here appears with them)
        self.folder = self._staged.__enter__()
        self._traj = NpzAppender(self.folder / "trajectory.npz")
        return self

    def __exit__(self, kind, value, tb):
        if kind is not None:
            self._traj.abort()
        return self._staged.__exit__(kind, value, tb)

    def __call__(self, arrays: Mapping[str, np.ndarray]) -> None:
        """One chunk's records (:meth:`SimResult.arrays`' time series)."""
        self._traj.append(arrays)

    def read(self, name: str, pick=None) -> np.ndarray:
        """The records of ``name`` appended so far, read back from disk (each block
        reduced by ``pick``, :meth:`taga_mj.files.NpzAppender.read`); before
        :meth:`finish`."""
        return self._traj.read(name, pick)

    def finish(self, res: SimResult, cfg: Config, **info) -> dict:
        """Write the run ``res`` (simulated with this writer as its sink): trajectory.npz
        (the records, then :meth:`SimResult.arrays` ``series=False``), state.npz and
        metrics.json as :func:`write_run` does; returns the metrics."""
        traj = self._traj
        t = traj.read("t")
        track = (t, traj.read("q", lambda q: q[:, B.X][:, B.PELVIS]),
                 traj.read("s_g", lambda s: current_global_state(s).astype(np.int8))
                 if "s_g" in traj else None)
        m = run_metrics(res, track=track)
        del track
        self.gait, self.span = m, (float(t[0]), float(t[-1]))
        traj.close(res.arrays(series=False))
        return _write_rest(traj.path.parent, res, m, t, cfg, info)
