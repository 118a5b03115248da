"""The ground: eq. 11 with latched rest points, the terrain y_g(x), and the COP (eq. 22).

Written once for every engine, as kernels (:mod:`taga_mj.jit`): the closed loop of
:mod:`taga_mj.sim.loop` calls :func:`ground_forces` and :func:`update_latches` for the
reference engine and the MuJoCo engine alike. The ground's parameters arrive as the
``ground`` span of the packed vector (:func:`taga_mj.config.packing.pack`): ``g = (k_g, b_g,
terrain, height, slope, amplitude, wavelength, x0, damping, spring_ramp, tangential,
b_t, seed, latch)`` with each choice as its index (:data:`TERRAINS`, :data:`ONE_SIDED`, ...).

The variants of eq. 11 (``damping``, ``spring_ramp``, ``tangential``) are not the
paper's: they isolate, one at a time, what MuJoCo's soft contact does differently
(the diagnosis of models/README.md). As printed: one-sided, linear, latched.

Eq. 11, for each heel and toe k = 1..4 (order :data:`taga_mj.model.body.segments.CONTACTS`)::

    F_gx,k = {-k_g (x_f,k - x_ft,k) - b_g xdot_f,k}            1(y_g(x_ft,k) - y_f,k)
    F_gy,k = {-k_g (y_f,k - y_g(x_ft,k)) + b_g f(-ydot_f,k)}   1(y_g(x_ft,k) - y_f,k)

where x_ft,k is the rest point latched where the point touched the ground
(reading latch): the horizontal spring pulls towards it, the vertical damper acts
only in compression, and both scale with the ramp 1(penetration), full strength
at 1 cm. Below 1 cm of penetration d a point's vertical spring force is therefore
k_g d 100 d = 100 k_g d^2.

The heel pad, ext. 4, **not in Taga (1995)** (``extensions.heel_pad_depth`` = d, 0 in
every shipped configuration; :func:`heel_pad`): for the heels only, eq. 11's vertical
k_g and b_g are multiplied by h(p) = 1 - exp(-p / d) of the penetration p::

    F_gy,k = {-k_g (y_f,k - y_g(x_ft,k)) + b_g f(-ydot_f,k)} h(p) 1(p),   k = heels

so that a heel strike starts soft (h(d) = 0.63, h(3 d) = 0.95) and a loaded heel is
eq. 11's. d = 0 is eq. 11 exactly (h = 1, not evaluated). The horizontal force is eq. 11's.

Latching (a discrete event between integration steps): a point that is free and
below the ground latches its rest point at its current x; a latched point that
has risen above y_g(x_ft) is released. Within a step the latches are held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...jit import inline_kernel, kernel
from ...config.packing import EXT_AT, GROUND_AT as I, pack_group
from ...config.params import GroundParams
from ..functions import f1, ramp1
from .segments import CONTACTS

N_CONTACT = 4
#: Terrain kinds, in the order of GroundParams.terrain's choices (their code in P).
TERRAINS: tuple[str, ...] = ("flat", "slope", "step", "sine", "bumps")
FLAT, SLOPE, STEP, SINE, BUMPS = range(5)
#: Codes in P of the eq. 11 variants (GroundParams.damping, .spring_ramp, .tangential);
#: the first of each is eq. 11 as printed.
ONE_SIDED, TWO_SIDED = 0, 1
LINEAR, SQUARE = 0, 1
LATCHED, VISCOUS = 0, 1
#: Codes in P of GroundParams.latch (when the rest points of eq. 11 are reset).
LATCH_POINT, LATCH_FOOT = 0, 1
#: The heels among the contact points (the heel pad, ext. 4, acts on these).
HEEL_R, HEEL_L = CONTACTS.index("heel_r"), CONTACTS.index("heel_l")


@inline_kernel
def heel_pad(pen: float, depth: float) -> tuple[float, float]:
    """Ext. 4, the heel pad, **not in Taga (1995)**: (h, dh/dp) of the factor h(p) = 1 -
    exp(-p / depth) on a heel's vertical k_g and b_g of eq. 11 at penetration ``pen`` = p
    [m] (0 for p <= 0, where eq. 11's ramp 1(p) is 0 anyway); ``depth`` > 0 [m].

    Notes:
      The form is smooth for p > 0, so that its only kink is at p = 0, the heel's
      touchdown, which the located switching already finds (switching's LATCH
      function): the pad adds no unlocated kink. A ramp min(1, p / depth) would add one
      at p = depth, a polynomial onset one in a higher derivative there. h(depth) = 1 -
      1/e; near p = 0 the heel's spring force grows as 100 k_g p^3 / depth instead of
      eq. 11's 100 k_g p^2."""
    if pen <= 0.0:
        return 0.0, 1.0 / depth
    e = math.exp(-pen / depth)
    return 1.0 - e, e / depth


@inline_kernel
def bump_height(k: float, seed: float) -> float:
    """The k-th random bump's height as a fraction in [0, 1) (bump 0 is 0, so the profile
    leaves the flat ground continuously): a fixed hash of (k, seed) in float64
    arithmetic, the same compiled and uncompiled, not a statistical generator."""
    if k <= 0.0:
        return 0.0
    v = math.sin(k * 12.9898 + seed * 78.233 + 0.5) * 43758.5453
    return v - math.floor(v)


@inline_kernel
def terrain_height(x: float, g: np.ndarray) -> float:
    """y_g(x) of eq. 11 [m] for the packed ground parameters ``g`` (see GroundParams:
    ``flat`` y = height; ``slope`` height + tan(slope) (x - x0) beyond x0; ``step``
    height + amplitude beyond x0; ``sine`` height + amplitude sin(2 pi (x - x0) /
    wavelength) beyond x0; ``bumps`` height + amplitude b_k joined linearly between the
    bumps k = 0, 1, ... every wavelength beyond x0, b_k = :func:`bump_height`)."""
    kind, height, slope = g[I.terrain], g[I.height], g[I.slope]
    amplitude, wavelength, x0 = g[I.amplitude], g[I.wavelength], g[I.x0]
    beyond = x - x0
    if kind == FLAT or beyond < 0.0:
        return height
    if kind == SLOPE:
        return height + math.tan(slope) * beyond
    if kind == STEP:
        return height + amplitude
    if kind == BUMPS:
        s = beyond / wavelength
        k = math.floor(s)
        a = bump_height(k, g[I.seed])
        return height + amplitude * (a + (s - k) * (bump_height(k + 1.0, g[I.seed]) - a))
    return height + amplitude * math.sin(2.0 * math.pi * beyond / wavelength)


@kernel
def terrain_heights(x: np.ndarray, g: np.ndarray, out: np.ndarray) -> None:
    """y_g elementwise over a 1-d array ``x``, into ``out``."""
    for i in range(x.shape[0]):
        out[i] = terrain_height(x[i], g)


class Terrain:
    """The ground profile y_g(x) of eq. 11 (see :class:`GroundParams` for the kinds)."""

    def __init__(self, p: GroundParams):
        self.kind = p.terrain
        self.height = p.height
        self.slope = p.slope
        self.amplitude = p.amplitude
        self.wavelength = p.wavelength
        self.x0 = p.x0
        self.packed = pack_group(p)

    @property
    def is_flat(self) -> bool:
        return self.kind == "flat" or (self.kind in ("step", "sine", "bumps") and self.amplitude == 0.0) or (
            self.kind == "slope" and self.slope == 0.0)

    def __call__(self, x):
        """y_g(x) [m], elementwise (:func:`terrain_height`)."""
        x = np.asarray(x, dtype=float)
        flat = np.ascontiguousarray(x.ravel())
        out = np.empty(flat.shape[0])
        terrain_heights(flat, self.packed, out)
        return out.reshape(x.shape)


@dataclass
class ContactLatch:
    """The ground's discrete state: which points are latched and where (eq. 11).

    Attributes:
      engaged: (4,) bool, the point is on the ground with a latched rest point.
      x_rest: (4,) the latched rest x_ft of each point [m] (meaningless when free).
    """

    engaged: np.ndarray = field(default_factory=lambda: np.zeros(N_CONTACT, dtype=bool))
    x_rest: np.ndarray = field(default_factory=lambda: np.zeros(N_CONTACT))

    def copy(self) -> "ContactLatch":
        return ContactLatch(self.engaged.copy(), self.x_rest.copy())


@kernel
def ground_forces(pos: np.ndarray, vel: np.ndarray, engaged: np.ndarray, x_rest: np.ndarray,
                  g: np.ndarray, ep: np.ndarray, F: np.ndarray) -> None:
    """Eq. 11: ground reaction forces on heels and toes, written into ``F``; with the
    heel pad (ext. 4, not in the paper) when ``extensions.heel_pad_depth`` > 0.

    Args:
      pos, vel: (4, 2) positions and velocities of the contact points.
      engaged, x_rest: (4,) the latches (bool) and latched rest x_ft.
      g: the packed ground parameters; ep: the packed ``extensions`` (heel_pad_depth).
      F: (4, 2) out: forces (F_gx, F_gy) [N].
    Notes:
      The heel pad multiplies a heel's vertical k_g and b_g by h(p) of :func:`heel_pad`,
      in every variant of the vertical force; its depth 0 is eq. 11 exactly.
    """
    k_g, b_g = g[I.k_g], g[I.b_g]
    damping, spring_ramp = g[I.damping], g[I.spring_ramp]
    tangential, b_t = g[I.tangential], g[I.b_t]
    pad = ep[EXT_AT.heel_pad_depth]
    for k in range(N_CONTACT):
        if not engaged[k]:
            F[k, 0] = 0.0
            F[k, 1] = 0.0
            continue
        pen = terrain_height(x_rest[k], g) - pos[k, 1]
        s = ramp1(pen)
        if tangential == LATCHED:
            F[k, 0] = (-k_g * (pos[k, 0] - x_rest[k]) - b_g * vel[k, 0]) * s
        else:                                    # diagnosis: a viscous tangential damper
            F[k, 0] = -b_t * vel[k, 0] * s
        k_y, b_y = k_g, b_g                      # the vertical k_g, b_g of eq. 11
        if pad > 0.0 and (k == HEEL_R or k == HEEL_L):      # ext. 4, the heel pad
            h = heel_pad(pen, pad)[0]
            k_y, b_y = k_g * h, b_g * h
        if damping == ONE_SIDED and spring_ramp == LINEAR:      # eq. 11 as printed
            F[k, 1] = (k_y * pen + b_y * f1(-vel[k, 1])) * s
        else:                                    # diagnosis variants
            spring = k_y * pen * (s if spring_ramp == LINEAR else s * s)
            if damping == ONE_SIDED:
                F[k, 1] = spring + b_y * f1(-vel[k, 1]) * s
            else:                                # two-sided, the total clamped at 0
                F[k, 1] = f1(spring - b_y * vel[k, 1] * s)


@kernel
def update_latches(pos: np.ndarray, engaged: np.ndarray, x_rest: np.ndarray,
                   g: np.ndarray) -> None:
    """Release points that have risen above their rest point and latch points that
    have touched the ground (eq. 11, reading latch); modifies ``engaged`` and ``x_rest``.

    Notes:
      Eq. 11: the rest positions "are reset each time the heels and/or the toes touch
      the ground". ``g[I.latch]`` (ground.latch) = point: each heel and toe is released as
      soon as it rises above its rest point and latches anew at its next touchdown;
      foot: a point that rises keeps its rest point (its force is zero above the
      ground) while the other point of its foot is still on the ground, so its rest
      point is reset only at a touchdown after the whole foot was off.
    """
    by_foot = g[I.latch] == LATCH_FOOT
    for k in range(N_CONTACT):
        if engaged[k] and pos[k, 1] > terrain_height(x_rest[k], g):
            j = (k + 2) % N_CONTACT             # the other point of the same foot
            partner_down = engaged[j] and pos[j, 1] <= terrain_height(x_rest[j], g)
            if not (by_foot and partner_down):
                engaged[k] = False
        if not engaged[k] and pos[k, 1] < terrain_height(pos[k, 0], g):
            engaged[k] = True
            x_rest[k] = pos[k, 0]


@kernel
def center_of_pressure(F: np.ndarray, x_r: np.ndarray, g: np.ndarray) -> tuple[float, float]:
    """COP of eq. 22: x_cp = sum F_gy x_r / sum F_gy, y_cp = y_g(x_cp).

    ``x_r`` is the x of each point used as its place of pressure (reading cop_x: the
    current contact x or the latched rest x). Returns (nan, nan) in flight.
    """
    total = 0.0
    moment = 0.0
    for k in range(N_CONTACT):
        total += F[k, 1]
        moment += F[k, 1] * x_r[k]
    if total <= 0.0:
        return math.nan, math.nan
    x_cp = moment / total
    return x_cp, terrain_height(x_cp, g)
