"""The orbit (:mod:`taga_mj.analysis.floquet`, "The orbit"): coordinates scaled by
their range along a stride, DP by central differences, Newton's method on
F(z) = P(z) - z."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ...model.body import segments as B
from .returnmap import ReturnMap


#: Defaults: the finite-difference step relative to each coordinate's range along the
#: orbit, and the scaled residual below which Newton stops.
FD_STEP = 1e-6
TOL = 1e-9


def orbit_scales(pmap: ReturnMap, z: np.ndarray, period: float | None = None,
                 floor: float = 1e-6) -> np.ndarray:
    """(n,) each coordinate's range (max - min) along one stride from z, sampled at every
    step of the loop (a rest point's: the range of its point's x - x_pelvis); at least
    ``floor``. ``period``: the stride's from z (P's), when already known."""
    sec, runner = pmap.section, pmap.runner
    st = sec.from_z(z)
    if period is None:
        period = pmap.crossing(st).state.t
    n = int(math.ceil(period / pmap.engine.dt))
    rows = np.empty((n + 1, sec.n))
    for i in range(n + 1):
        rows[i] = sec.coordinates(st)
        pos, _, _ = B.contact_kinematics(st.q, st.qd, sec.cfg.body)
        rows[i, sec.rest] = pos[sec.latched, 0] - st.q[B.X][B.PELVIS]
        if i < n:
            runner.advance(st, 1, check_fall=False)
    return np.maximum(rows.max(axis=0) - rows.min(axis=0), floor)


def jacobian(P: Callable[[np.ndarray], np.ndarray], z: np.ndarray, h: np.ndarray, *,
             say: Callable[[str], None] | None = None, names=None,
             every: int = 8) -> np.ndarray:
    """DP (n, n) at z by central differences, (P(z + h_i e_i) - P(z - h_i e_i)) / 2 h_i;
    a progress line every ``every`` columns to ``say``."""
    n = z.shape[0]
    J = np.empty((n, n))
    t0 = time.perf_counter()
    for i in range(n):
        e = np.zeros(n)
        e[i] = h[i]
        J[:, i] = (P(z + e) - P(z - e)) / (2 * h[i])
        if say is not None and ((i + 1) % every == 0 or i == n - 1):
            name = names[i] if names is not None else str(i)
            say(f"    Jacobian column {i + 1:3d}/{n} ({name}), "
                f"{time.perf_counter() - t0:5.1f} s")
    return J


@dataclass(frozen=True)
class FixedPoint:
    """The result of :func:`fixed_point`.

    Attributes:
      z: the fixed point (n,); Pz: P(z); period: the stride's duration there [s].
      residual: max_i |P(z)_i - z_i| / scale_i (scaled); residual_abs: |P(z) - z|_2.
      history: the scaled residual at the start and after each Newton step taken.
      jacobian: DP at ``z`` (n, n).
    """

    z: np.ndarray
    Pz: np.ndarray
    period: float
    residual: float
    residual_abs: float
    history: tuple[float, ...]
    jacobian: np.ndarray


def fixed_point(stride: Callable[[np.ndarray], tuple[np.ndarray, float]], z0: np.ndarray,
                scale: np.ndarray, *, fd_step: float = FD_STEP, tol: float = TOL,
                max_iter: int = 8, say: Callable[[str], None] | None = None,
                names=None, first: tuple[np.ndarray, float] | None = None) -> FixedPoint:
    """Newton's method on F(z) = P(z) - z, ``stride(z) = (P(z), period)``, with DP by
    central differences (step ``fd_step`` x ``scale``), until the scaled residual
    max |F_i| / scale_i is below ``tol`` or stops decreasing; returns the best iterate,
    with DP evaluated there. ``first``: stride(z0), when already computed."""
    P = lambda z: stride(z)[0]  # noqa: E731
    h = fd_step * scale
    z = np.array(z0, dtype=float)
    Pz, T = stride(z) if first is None else first
    res = scaled_max(Pz - z, scale)
    history = [res]
    J = None
    for it in range(max_iter):
        if say:
            say(f"  Newton iteration {it + 1}: residual {res:.3e} (scaled max), "
                f"period {T:.6f} s")
        J = jacobian(P, z, h, say=say, names=names)
        if res < tol:
            break
        z_new = z + np.linalg.solve(J - np.eye(z.shape[0]), z - Pz)
        Pz_new, T_new = stride(z_new)
        res_new = scaled_max(Pz_new - z_new, scale)
        if not res_new < res:
            if say:
                say(f"  Newton: residual {res_new:.3e} did not decrease; keeping {res:.3e}")
            break
        z, Pz, T, res, J = z_new, Pz_new, T_new, res_new, None
        history.append(res)
    if J is None:
        if say:
            say(f"  Jacobian at the fixed point (residual {res:.3e})")
        J = jacobian(P, z, h, say=say, names=names)
    return FixedPoint(z, Pz, T, res, float(np.linalg.norm(Pz - z)), tuple(history), J)


def scaled_max(v: np.ndarray, scale: np.ndarray) -> float:
    """max_i |v_i| / scale_i: a difference of z's in scaled coordinates (Newton's
    residual)."""
    return float(np.max(np.abs(v) / scale))
