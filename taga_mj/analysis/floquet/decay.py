"""The multipliers and the simulated check (:mod:`taga_mj.analysis.floquet`, "The
multipliers"): the eigenvalues of DP, the section's normal as their zero's left null
vector, and a small perturbation's decay simulated stride by stride."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ...model.body import segments as B
from .section import HEEL_R, QPOS_KEPT, Section


#: Defaults of the simulated check: the perturbation's size (scaled), the strides
#: simulated, the first stride counted.
PERTURBATION = 1e-4
N_STRIDES = 25
FIRST_STRIDE = 5


def multipliers(J: np.ndarray) -> np.ndarray:
    """The eigenvalues of DP (complex, n), by magnitude, largest first."""
    lam = np.linalg.eigvals(J)
    return lam[np.argsort(-np.abs(lam), kind="stable")]


def half_decay_strides(max_abs: float) -> float:
    """Strides for a perturbation of the leading mode to halve: ln 0.5 / ln max_abs
    (inf when max_abs >= 1, 0 when it is 0)."""
    if max_abs >= 1.0:
        return math.inf
    if max_abs == 0.0:
        return 0.0
    return math.log(0.5) / math.log(max_abs)


def heel_gradient(section: Section, z: np.ndarray) -> np.ndarray:
    """(n,) dh/dz at z, the right heel's height (the section's normal), exact. On the
    flat ground h depends on z through qpos alone, and dh/dqpos_j is the heel's vertical
    velocity at qvel = e_j, i.e. at qd = J e_j with J = dq/dqpos the coordinate
    Jacobian (:meth:`taga_mj.model.body.coords.Coordinates.jacobian`): the heel's velocity
    (:func:`taga_mj.model.body.segments.contact_kinematics`) is linear in qd."""
    st = section.from_z(z)
    J = section.coords.jacobian(section.coords.from_inertial(st.q, st.qd)[0])
    g = np.zeros(section.n)
    for i, j in enumerate(QPOS_KEPT):
        g[i] = B.contact_kinematics(st.q, J[:, j], section.cfg.body)[1][HEEL_R, 1]
    return g


def normal_gain(section: Section, z: np.ndarray, J: np.ndarray, scale: np.ndarray) -> float:
    """|n^T DP| / |n| in scaled coordinates, n = dh/dz the section's normal: ~0, since
    every image of P lies on the section (h = 0), so n is a left null vector of DP and
    its multiplier is 0."""
    n = heel_gradient(section, z)
    return float(np.linalg.norm((n @ J) * scale) / np.linalg.norm(n * scale))


@dataclass(frozen=True)
class Decay:
    """A small perturbation simulated forward by P (:func:`simulated_decay`).

    Attributes:
      distance: (n_strides + 1,) |z_k - z*| in scaled coordinates (2-norm), k = 0..n.
      ratio: the per-stride decay ratio, the geometric mean of d_{k+1} / d_k over the
        strides ``first`` .. ``last``: (d_last / d_first)^(1 / (last - first)).
      first, last: the strides counted: from ``first`` (the leading mode dominates) to
        the last one above ``floor``.
      floor: below this the distance is the fixed point's own residual, not the decay.
      periods: (n_strides,) the strides' periods [s].
    """

    distance: np.ndarray
    ratio: float
    first: int
    last: int
    floor: float
    periods: np.ndarray


def simulated_decay(stride: Callable[[np.ndarray], tuple[np.ndarray, float]],
                    z_star: np.ndarray, scale: np.ndarray, *, size: float = PERTURBATION,
                    n_strides: int = N_STRIDES, first: int = FIRST_STRIDE,
                    floor: float = 0.0, rng: np.random.Generator | None = None,
                    say: Callable[[str], None] | None = None) -> Decay:
    """Perturb z* by ``size`` x a seeded random unit vector in scaled coordinates, apply
    P (``stride``) ``n_strides`` times, and measure the per-stride decay ratio of
    |z_k - z*| (scaled) from stride ``first`` to the last above ``floor``."""
    rng = np.random.default_rng(0) if rng is None else rng
    u = rng.standard_normal(z_star.shape[0])
    z = z_star + size * scale * u / np.linalg.norm(u)
    d = [float(np.linalg.norm((z - z_star) / scale))]
    periods = []
    for k in range(n_strides):
        z, T = stride(z)
        d.append(float(np.linalg.norm((z - z_star) / scale)))
        periods.append(T)
        if say:
            say(f"    stride {k + 1:2d}: |z - z*| = {d[-1]:.3e}, period {T:.6f} s")
    d = np.array(d)
    above = np.flatnonzero(d > floor)
    last = int(above[-1]) if len(above) else 0
    if last <= first:
        raise ValueError(f"the perturbation fell below the floor {floor:g} by stride {last}; "
                         f"start larger than {size:g} or count from before stride {first}")
    ratio = float((d[last] / d[first]) ** (1.0 / (last - first)))
    return Decay(d, ratio, first, last, floor, np.array(periods))
