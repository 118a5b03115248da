"""The two scalar nonlinearities the paper uses everywhere.

``f(x) = max(0, x)`` (eq. 8, 11, 12, 29, 30) and the ramp ``1(x)`` of eq. 11,
which eq. 24-25 also apply to sums of forces, to x differences and to angles
(reading ramp)::

    1(x) = 0      for x < 0
           100 x  for 0 <= x <= 0.01
           1      for x > 0.01
"""

from __future__ import annotations

import numpy as np

from ..jit import inline_kernel

#: Width of the ramp 1(x) of eq. 11: full strength at 0.01 (1 cm, 0.01 N, 0.01 rad).
RAMP_WIDTH = 0.01


def f(x):
    """f(x) = max(0, x), elementwise (eq. 8, 11)."""
    return np.maximum(0.0, x)


def ramp(x):
    """The ramp 1(x) of eq. 11, elementwise: clip(x / 0.01, 0, 1)."""
    return np.clip(np.asarray(x, dtype=float) / RAMP_WIDTH, 0.0, 1.0)


# The same two functions for one float, as kernels (taga_mj.jit): these are what the
# equations of the closed loop call. tests/test_ctrl_sensory.py checks them against
# the array versions.

@inline_kernel
def f1(x: float) -> float:
    """f(x) = max(0, x) for one float."""
    return x if x > 0.0 else 0.0


@inline_kernel
def ramp1(x: float) -> float:
    """The ramp 1(x) of eq. 11 for one float."""
    if x <= 0.0:
        return 0.0
    if x >= RAMP_WIDTH:
        return 1.0
    return x / RAMP_WIDTH
