"""The run a video shows: read from its folder (:func:`load_video_run`) and sampled at
any time, q and F_g interpolated linearly, the neurons and the global state held
(:class:`Sampler`); the frames of a span (:func:`frame_count`)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ...analysis.gait import current_global_state
from ...analysis.run import Run, load_run
from ...model.functions import f
from ...model.neural.rhythm import NEURONS


#: The arrays of ``trajectory.npz`` a video reads (:func:`taga_mj.analysis.run.load_run`):
#: q, F_g, and the neurons' u and the global states s_g where the run has them.
VIDEO_ARRAYS = ("t", "q", "F_g", "u", "s_g")


def load_video_run(run_dir: str | os.PathLike) -> Run:
    """The run in ``run_dir`` (:func:`taga_mj.analysis.run.load_run`, the arrays of
    :data:`VIDEO_ARRAYS`); ValueError when it has fewer than two samples."""
    run = load_run(run_dir, keys=VIDEO_ARRAYS)
    if len(run.t) < 2:
        raise ValueError(f"{Path(run_dir) / 'trajectory.npz'} has {len(run.t)} sample(s); "
                         "a video needs two")
    return run


def frame_count(span: float, fps: float, speed: float) -> int:
    """Frames of a video of ``span`` simulated seconds at ``fps`` and ``speed``
    (simulated seconds per video second): floor(span / speed * fps), so that
    frame k shows t_start + k speed / fps and the video lasts frames / fps."""
    return int(math.floor(span / speed * fps + 1e-6))


class Sampler:
    """The recorded run at any time in [t_0, t_end], by linear interpolation."""

    def __init__(self, run: Run):
        self.t = run.t
        self.q, self.F_g, self.u, self.s_g = run.q, run.F_g, run.get("u"), run.get("s_g")

    def _bracket(self, tf: float) -> tuple[int, float]:
        t = self.t
        i = int(np.searchsorted(t, tf, side="right")) - 1
        i = min(max(i, 0), len(t) - 2)
        w = (tf - t[i]) / (t[i + 1] - t[i])
        return i, min(max(w, 0.0), 1.0)

    def at(self, tf: float) -> tuple[np.ndarray, np.ndarray]:
        """(q (24,), F_g (4, 2)) at time ``tf``."""
        i, w = self._bracket(tf)
        q = (1.0 - w) * self.q[i] + w * self.q[i + 1]
        F = (1.0 - w) * self.F_g[i] + w * self.F_g[i + 1]
        return q, F

    def history(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f(u) (m, 14), global state 0..6 (m,), valid (m,)) at ``times`` (sample at
        or before each time; ``valid`` is False before the first sample)."""
        k = np.searchsorted(self.t, times, side="right") - 1
        valid = k >= 0
        k = np.clip(k, 0, len(self.t) - 1)
        fu = f(self.u[k]) if self.u is not None else np.zeros((len(k), len(NEURONS)))
        state = (current_global_state(self.s_g[k]) if self.s_g is not None
                 else np.zeros(len(k), dtype=int))
        return fu, state, valid
