"""Videos of a run: ``trajectory.npz`` replayed through MuJoCo's offscreen renderer.

Each video frame at time ``t_video`` shows the run at simulated time
``t_start + t_video * speed``: q, F_g and the neuron states are linearly
interpolated between the recorded samples (the global state is taken from the
sample at or before it). The body is posed through the paper-to-MuJoCo
coordinate map (:class:`taga_mj.model.body.coords.Coordinates`; only the pelvis and the
eight angles are read, the other segments follow from eq. 13), drawn by
``mujoco.Renderer`` from scene.xml's ``side`` camera (it tracks the centre of
mass), and streamed frame by frame to an H.264 encoder (mediapy, with
imageio-ffmpeg's ffmpeg). No frame is kept after it has been written, so the
memory a render needs beyond the loaded trajectory does not grow with its length.

Overlays (``overlay=True``), which the other tools do not show:

* the ground reaction force of eq. 11 at each heel and toe, an arrow in the
  scene from the point of contact, :data:`ARROW_M_PER_BODY_WEIGHT` long per body
  weight, light red on the right foot and light blue on the left (the legs' colours);
* a strip below the view: the outputs f(u_i) of the 14 neurons (order
  :data:`taga_mj.model.neural.rhythm.NEURONS`) as a raster over the last :data:`WINDOW_S`
  seconds, the global state (eq. 25, Fig. 3) as a colour bar on the same time
  axis, and the current state, simulated time and legends beside it. Runs
  without a neural controller (no ``u`` recorded) get the arrows only.

Where the terrain is not flat (``cfg.ground``), its profile y_g(x) is drawn as
tiles along x in place of the flat floor (eq. 11's ground is the profile, not the
floor plane of scene.xml).

OpenGL: ``MUJOCO_GL`` must be set before mujoco is first imported, and an
unusable backend can make that import itself fail, so :func:`select_gl` tries
each backend (EGL, then OSMesa; or only the one the user set) in a fresh Python
process first, then sets ``MUJOCO_GL`` for this one if mujoco is not imported yet.
mujoco is imported with the package (:mod:`taga_mj.jit` loads its library), so where
it was imported here with another backend, :func:`render` runs in a child process
(``python -m taga_mj.media.render``) started with the chosen one.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, NamedTuple, Sequence

import mujoco
import numpy as np

from ..analysis.gait import current_global_state
from ..analysis.run import Run, load_run
from ..config.params import Config
from ..errors import ConfigError
from ..files import atomic_write
from ..model.body import mjcf
from ..model.body import segments as B
from ..model.body.coords import Coordinates
from ..model.body.ground import Terrain
from ..model.functions import f
from ..model.neural.rhythm import NEURONS, OSCILLATORS

# -- OpenGL backend --------------------------------------------------------------------

#: Headless backends tried in order when MUJOCO_GL is not set.
GL_BACKENDS: tuple[str, ...] = ("egl", "osmesa")
#: The Debian/Ubuntu packages each backend needs.
GL_PACKAGES: dict[str, str] = {"egl": "libegl1 libegl-mesa0 libgl1-mesa-dri", "osmesa": "libosmesa6"}
PROBE_TIMEOUT_S = 120.0

# A tiny offscreen render in a fresh interpreter: it succeeds only if the backend
# creates a context and draws (an all-black image counts as a failure).
_PROBE = """
import mujoco
m = mujoco.MjModel.from_xml_string(
    '<mujoco><visual><global offwidth="32" offheight="32"/></visual><worldbody>'
    '<light pos="0 0 3"/><geom type="sphere" size="0.5" rgba="1 1 1 1"/></worldbody></mujoco>')
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
with mujoco.Renderer(m, 32, 32) as r:
    r.update_scene(d)
    if not r.render().any():
        raise SystemExit("the test render came out all black")
"""


class GLUnavailable(RuntimeError):
    """No OpenGL backend can render offscreen; the message says what to install."""


def _gl_env(backend: str) -> dict[str, str]:
    env = dict(os.environ, MUJOCO_GL=backend)
    if backend in ("egl", "osmesa"):
        env["PYOPENGL_PLATFORM"] = backend       # mujoco.egl / mujoco.osmesa require it
    else:
        env.pop("PYOPENGL_PLATFORM", None)
    return env


def probe_gl(backend: str, timeout: float = PROBE_TIMEOUT_S) -> str | None:
    """None if MuJoCo renders offscreen with ``MUJOCO_GL=backend`` (tried in a fresh
    process), else the reason it does not (one line)."""
    try:
        p = subprocess.run([sys.executable, "-c", _PROBE], env=_gl_env(backend),
                           capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return f"no answer within {timeout:g} s"
    if p.returncode == 0:
        return None
    lines = [ln.strip() for ln in p.stderr.splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit status {p.returncode}"


def _loaded_backend() -> str | None:
    """The backend of the mujoco already imported in this process (``egl``,
    ``osmesa``, ``glfw``, ...), or None if mujoco has not been imported."""
    mj = sys.modules.get("mujoco")
    if mj is None:
        return None
    ctx = getattr(mj, "GLContext", None)       # absent with MUJOCO_GL=disable
    return getattr(ctx, "__module__", "").rpartition(".")[2] or "none"


@functools.lru_cache(maxsize=None)
def select_gl(candidates: Sequence[str] | None = None) -> str:
    """Choose the OpenGL backend for offscreen rendering and return its name.

    Tries ``candidates`` in order (default: ``$MUJOCO_GL`` alone if it is set, else
    :data:`GL_BACKENDS`), each in a fresh process, and sets ``MUJOCO_GL`` (and
    ``PYOPENGL_PLATFORM``) for this process if mujoco is not imported yet. The
    answer is cached for the process.

    Raises:
      GLUnavailable: none works; the one-line message names the packages to install.
    """
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    cands = tuple(candidates) if candidates is not None else ((user,) if user else GL_BACKENDS)
    why = {}
    for backend in cands:
        reason = probe_gl(backend)
        if reason is None:
            if _loaded_backend() is None:
                env = _gl_env(backend)
                os.environ["MUJOCO_GL"] = backend
                if "PYOPENGL_PLATFORM" in env:
                    os.environ["PYOPENGL_PLATFORM"] = env["PYOPENGL_PLATFORM"]
            return backend
        why[backend] = reason
    tried = "; ".join(f"MUJOCO_GL={b}: {r}" for b, r in why.items())
    pkgs = " ".join(GL_PACKAGES[b] for b in GL_BACKENDS)
    raise GLUnavailable(
        f"no OpenGL backend can render offscreen ({tried}); install EGL "
        f"(apt-get install {GL_PACKAGES['egl']}) or OSMesa (apt-get install "
        f"{GL_PACKAGES['osmesa']}), i.e. `sudo apt-get install {pkgs}`")


def gl_available() -> tuple[bool, str]:
    """(True, backend) if offscreen rendering works here, else (False, why and what
    to install). For tests: ``pytest.mark.skipif(not gl_available()[0], ...)``."""
    try:
        return True, select_gl()
    except GLUnavailable as e:
        return False, str(e)


# -- the run ---------------------------------------------------------------------------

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


# -- decorations in the 3D scene ------------------------------------------------------------

#: Arrow length per body weight of ground force [m].
ARROW_M_PER_BODY_WEIGHT = 0.5
#: Arrows are drawn for forces above this fraction of body weight.
ARROW_MIN_FRACTION = 0.01
ARROW_WIDTH = 0.03
#: Arrows are drawn in the plane y = ARROW_Y, in front of both legs as the side
#: camera (at -y) sees them, so that neither leg hides them; the camera is 3.5 m
#: away, so the shift moves them on screen by a few percent of their distance from
#: the image centre.
ARROW_Y = -0.2
#: Arrow colours (RGBA) of the right and left foot: the legs' colours, lighter.
ARROW_RGBA = {B.FOOT_R: (1.0, 0.55, 0.45, 1.0), B.FOOT_L: (0.45, 0.7, 1.0, 1.0)}

#: Terrain tiles: length along x, the two alternating colours (scene.xml's floor
#: checker), extent across (y of the front face, just in front of the arrows so
#: that the side camera sees the profile edge; y of the back), drawn half-width in
#: x around the camera, and the segment length used on a sine profile. The
#: profile's front edge is traced by a thin line of colour EDGE_RGBA.
TILE_M = 0.5
TILE_RGBA = ((0.2, 0.3, 0.4, 1.0), (0.3, 0.4, 0.5, 1.0))
TERRAIN_Y = (-0.35, 4.0)
EDGE_RGBA = (0.85, 0.9, 0.95, 1.0)
EDGE_WIDTH = 0.006
TERRAIN_HALF_SPAN_M = 8.0
SINE_SEGMENTS_PER_WAVELENGTH = 16
#: The fine grid of a sine is used within this distance of the camera, where the
#: profile's front edge is in view; further out the tiles' edges suffice.
FINE_HALF_SPAN_M = 4.0


def _new_geom(scene) -> Any:
    if scene.ngeom >= scene.maxgeom:
        raise RuntimeError(f"scene is full ({scene.maxgeom} geoms); raise max_geom")
    g = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    return g


def add_force_arrows(scene, points: np.ndarray, F: np.ndarray, body_weight: float) -> int:
    """Append an arrow per heel and toe to ``scene`` (a ``mujoco.MjvScene``), from the
    contact point (``points`` (4, 3), world; drawn at y = :data:`ARROW_Y`) along its ground force (``F`` (4, 2),
    (F_x, F_y) of eq. 11, F_y along world z); returns how many were drawn."""
    scale = ARROW_M_PER_BODY_WEIGHT / body_weight
    n = 0
    for k in range(len(B.CONTACTS)):
        fx, fy = F[k]
        if math.hypot(fx, fy) < ARROW_MIN_FRACTION * body_weight:
            continue
        p = np.array(points[k], dtype=float)
        p[1] = ARROW_Y
        g = _new_geom(scene)
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(),
                            np.array(ARROW_RGBA[B.CONTACT_FOOT[k]], dtype=np.float32))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, ARROW_WIDTH, p,
                             p + scale * np.array([fx, 0.0, fy]))
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        n += 1
    return n


def terrain_pieces(terrain: Terrain, x_lo: float, x_hi: float,
                   fine: tuple[float, float] | None = None) -> np.ndarray:
    """Breakpoints (m,) in x at which the drawn profile changes: tile edges, the
    terrain's onset x0, and on a sine a grid of :data:`SINE_SEGMENTS_PER_WAVELENGTH`
    per wavelength over ``fine`` (default: all of [x_lo, x_hi])."""
    xs = [x_lo, x_hi]
    xs += list(np.arange(math.ceil(x_lo / TILE_M), math.floor(x_hi / TILE_M) + 1) * TILE_M)
    if x_lo < terrain.x0 < x_hi:
        xs.append(terrain.x0)
    if terrain.kind == "sine":
        f_lo, f_hi = fine if fine is not None else (x_lo, x_hi)
        dx = terrain.wavelength / SINE_SEGMENTS_PER_WAVELENGTH
        start = max(f_lo, x_lo, terrain.x0)
        stop = min(f_hi, x_hi)
        if start < stop:
            xs += list(np.arange(start, stop, dx))
    xs = np.unique(np.asarray(xs, dtype=float))
    return xs[(xs >= x_lo) & (xs <= x_hi)]


def add_terrain(scene, terrain: Terrain, x_center: float,
                half_span: float = TERRAIN_HALF_SPAN_M) -> int:
    """Append the profile y_g(x) for |x - x_center| <= half_span as boxes whose top
    faces follow it (each box spans one piece of :func:`terrain_pieces` and reaches
    below the lowest point drawn), and a line along their front top edge; returns
    the number of pieces drawn."""
    xs = terrain_pieces(terrain, x_center - half_span, x_center + half_span,
                        fine=(x_center - FINE_HALF_SPAN_M, x_center + FINE_HALF_SPAN_M))
    # a step is vertical at x0: evaluate each piece just inside its ends
    eps = 1e-9
    xa, xb = xs[:-1], xs[1:]
    ya, yb = terrain(xa + eps), terrain(xb - eps)
    depth = float(max(ya.max(), yb.max()) - min(ya.min(), yb.min())) + 0.5
    y_front, y_back = TERRAIN_Y
    edge_rgba = np.array(EDGE_RGBA, dtype=np.float32)
    yc, yh = 0.5 * (y_front + y_back), 0.5 * (y_back - y_front)
    for i in range(len(xa)):
        dx, dz = xb[i] - xa[i], yb[i] - ya[i]
        L = math.hypot(dx, dz)
        ux, uz = dx / L, dz / L                     # along the top; normal (-uz, ux)
        cx = 0.5 * (xa[i] + xb[i]) + uz * depth / 2
        cz = 0.5 * (ya[i] + yb[i]) - ux * depth / 2
        tile = int(math.floor(0.5 * (xa[i] + xb[i]) / TILE_M)) % 2
        g = _new_geom(scene)
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_BOX,
                            np.array([L / 2, yh, depth / 2]), np.array([cx, yc, cz]),
                            np.array([ux, 0.0, -uz, 0.0, 1.0, 0.0, uz, 0.0, ux]),
                            np.array(TILE_RGBA[tile], dtype=np.float32))
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        e = _new_geom(scene)
        mujoco.mjv_initGeom(e, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(), edge_rgba)
        mujoco.mjv_connector(e, mujoco.mjtGeom.mjGEOM_CAPSULE, EDGE_WIDTH,
                             np.array([xa[i], y_front, ya[i]]), np.array([xb[i], y_front, yb[i]]))
        e.category = mujoco.mjtCatBit.mjCAT_DECOR
    return len(xa)


# -- the overlay strip (numpy, with text from Pillow) ---------------------------------------

#: Length of the history shown in the raster [s].
WINDOW_S = 4.0
#: Strip height as a fraction of the frame height.
STRIP_FRACTION = 0.32
BG = np.array([24, 27, 33], dtype=np.uint8)
FG = (225, 228, 232)
DIM = (150, 155, 165)
#: Colours of the global states 0 (none: flight, or between states) and 1..6 of
#: eq. 25: reds for right stance (1: double support with the right foot ahead),
#: blues for left stance, as the legs.
STATE_RGB = np.array([
    (70, 72, 78),
    (150, 60, 120), (235, 110, 90), (190, 45, 40),
    (60, 150, 150), (100, 160, 235), (40, 80, 190)], dtype=np.uint8)
STATE_NAMES = (
    "none (flight or transition)",
    "double support, right ahead", "right stance, early", "right stance, late",
    "double support, left ahead", "left stance, early", "left stance, late")


class _Fonts:
    """Text as alpha masks (Pillow, with matplotlib's DejaVu Sans); each label is
    rasterised once and kept, except those drawn with ``keep=False``."""

    def __init__(self):
        from matplotlib import font_manager     # deferred: the overlay's text only
        from PIL import ImageFont               # deferred: the overlay's text only
        self._path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans"))
        self._ImageFont = ImageFont
        self._fonts: dict[int, Any] = {}
        self._masks: dict[tuple[str, int], np.ndarray] = {}

    def font(self, size: int):
        if size not in self._fonts:
            self._fonts[size] = self._ImageFont.truetype(self._path, size)
        return self._fonts[size]

    def mask(self, text: str, size: int, keep: bool = True) -> np.ndarray:
        key = (text, size)
        if key in self._masks:
            return self._masks[key]
        from PIL import Image, ImageDraw        # deferred: the overlay's text only
        font = self.font(size)
        ascent, descent = font.getmetrics()
        w = max(1, int(math.ceil(font.getlength(text))) + 1)
        img = Image.new("L", (w, ascent + descent))
        ImageDraw.Draw(img).text((0, 0), text, font=font, fill=255)
        m = np.asarray(img)
        if keep:
            self._masks[key] = m
        return m


def blit_text(img: np.ndarray, x: int, y: int, mask: np.ndarray, rgb) -> None:
    """Alpha-blend ``mask`` in colour ``rgb`` into ``img`` (H, W, 3) at (x, y), clipped."""
    H, W = img.shape[:2]
    h, w = mask.shape
    x1, y1 = min(W, x + w), min(H, y + h)
    if x1 <= x or y1 <= y or x < 0 or y < 0:
        return
    a = mask[: y1 - y, : x1 - x, None].astype(np.uint16)
    region = img[y:y1, x:x1]
    region[:] = ((region.astype(np.uint16) * (255 - a) + np.asarray(rgb, np.uint16) * a)
                 // 255).astype(np.uint8)


class Strip:
    """The strip below the view: raster of f(u_i), global-state bar, current state.

    Layout in pixels from the strip size (W, h); :meth:`draw` fills an
    (h, W, 3) array for one instant. Everything that does not change (labels,
    ticks, legend) is drawn once into a background copied in at each frame.
    """

    def __init__(self, width: int, height: int, vmax: float, window: float = WINDOW_S,
                 fonts: _Fonts | None = None, speed: float = 1.0):
        from matplotlib import colormaps        # deferred: the overlay's raster only
        self.W, self.h, self.window, self.vmax = width, height, window, max(vmax, 1e-9)
        self.fonts = fonts or _Fonts()
        self.speed = speed
        self.lut = (colormaps["magma"](np.linspace(0.0, 1.0, 256))[:, :3] * 255).astype(np.uint8)
        s = height / 230.0                         # 230 px: the strip of a 720p frame
        self.fs = max(7, round(12 * s))            # small font
        self.fl = max(8, round(15 * s))            # large font
        pad = max(3, round(6 * s))
        n = len(NEURONS)
        title_h = round(self.fs * 1.6)
        tick_h = round(self.fs * 1.5)
        bar_h = max(4, round(14 * s))
        gap = max(1, round(2 * s))
        pair_gap = 1
        avail = height - 2 * pad - title_h - gap - bar_h - tick_h - pair_gap * (n // 2 - 1)
        self.row_h = max(1, avail // n)
        self.label_w = round(self.fs * 7.5)
        self.panel_w = round(max(180, 300 * s))
        self.x0 = pad + self.label_w
        self.rw = max(10, width - self.x0 - pad - self.panel_w - 2 * pad)
        self.panel_x = self.x0 + self.rw + 2 * pad
        self.y_rows = []
        y = pad + title_h
        for i in range(n):
            self.y_rows.append(y)
            y += self.row_h + (pair_gap if i % 2 == 1 and i < n - 1 else 0)
        self.y_bar = y + gap
        self.bar_h = bar_h
        self.pad = pad
        self.col_dt = window / self.rw
        self.background = self._background(title_h)

    def _background(self, title_h: int) -> np.ndarray:
        F, fs = self.fonts, self.fs
        bg = np.empty((self.h, self.W, 3), dtype=np.uint8)
        bg[:] = BG
        blit_text(bg, self.x0, self.pad, F.mask(
            f"neuron outputs f(u_i), last {self.window:g} s", fs), FG)
        # colour scale at the right end of the title row: "0 [gradient] vmax"
        lo, hi = F.mask("0", fs), F.mask(f"{self.vmax:.2g}", fs)
        cb_w = round(self.rw * 0.15)
        x_hi = self.x0 + self.rw - hi.shape[1]
        cb_x = x_hi - 4 - cb_w
        cb = self.lut[np.linspace(0, 255, cb_w).astype(int)]
        cb_h = max(3, round(fs * 0.7))
        cb_y = self.pad + (lo.shape[0] - cb_h) // 2
        bg[cb_y:cb_y + cb_h, cb_x:cb_x + cb_w] = cb[None]
        blit_text(bg, cb_x - lo.shape[1] - 4, self.pad, lo, DIM)
        blit_text(bg, x_hi, self.pad, hi, DIM)
        # one label per oscillator (Fig. 4A), F and E marking its flexor and extensor row
        fe = max(6, round(fs * 0.8))
        for k, (flex, _) in enumerate(OSCILLATORS):
            joint, _, side = flex.split("_")[0], None, flex.split("_")[-1]
            name = joint if side == "flex" else f"{joint} {side}"   # trunk_flex has no side
            y_f, y_e = self.y_rows[2 * k], self.y_rows[2 * k + 1]
            m = F.mask(name, fs)
            blit_text(bg, self.pad, (y_f + y_e + self.row_h - m.shape[0]) // 2, m, DIM)
            for letter, y in (("F", y_f), ("E", y_e)):
                m = F.mask(letter, fe)
                blit_text(bg, self.x0 - m.shape[1] - 4, y + (self.row_h - m.shape[0]) // 2, m, DIM)
        m = F.mask("global state", fs)
        blit_text(bg, self.pad, self.y_bar + (self.bar_h - m.shape[0]) // 2, m, DIM)
        # time ticks every second; 0 = now at the right edge
        y_t = self.y_bar + self.bar_h
        for k in range(int(self.window) + 1):
            x = self.x0 + self.rw - 1 - round(k / self.col_dt)
            if x < self.x0:
                continue
            bg[y_t:y_t + 3, x] = DIM
            m = F.mask("now" if k == 0 else f"-{k} s", fs)
            blit_text(bg, min(max(self.x0, x - m.shape[1] // 2), self.x0 + self.rw - m.shape[1]),
                      y_t + 3, m, DIM)
        # legend of the global states
        px, fl = self.panel_x, self.fl
        y = self.pad + round(fl * 3.1)
        blit_text(bg, px, y, F.mask("global states (eq. 25):", fs), DIM)
        y += round(fs * 1.5)
        sw = max(4, round(fs * 0.9))
        for k in range(1, 7):
            bg[y + 2:y + 2 + sw, px:px + sw] = STATE_RGB[k]
            blit_text(bg, px + sw + 4, y, F.mask(f"{k}  {STATE_NAMES[k]}", fs), DIM)
            y += round(fs * 1.35)
        y += round(fs * 0.3)
        blit_text(bg, px, y, F.mask(f"arrows: ground force, {ARROW_M_PER_BODY_WEIGHT:g} m "
                                    "per body weight", fs), DIM)
        return bg

    def columns(self, t_now: float) -> np.ndarray:
        """(rw,) the times of the raster's columns, the last one at ``t_now``."""
        return t_now - self.col_dt * np.arange(self.rw - 1, -1, -1, dtype=float)

    def draw(self, out: np.ndarray, t_now: float, sampler: Sampler) -> None:
        """Fill ``out`` (h, W, 3) with the strip at simulated time ``t_now``."""
        np.copyto(out, self.background)
        fu, state, valid = sampler.history(self.columns(t_now))
        idx = np.clip(fu * (255.0 / self.vmax), 0, 255).astype(np.uint8)    # (rw, 14)
        rgb = self.lut[idx]                                                 # (rw, 14, 3)
        rgb[~valid] = BG
        x0, x1 = self.x0, self.x0 + self.rw
        for i, y in enumerate(self.y_rows):
            out[y:y + self.row_h, x0:x1] = rgb[None, :, i]
        srgb = STATE_RGB[state]
        srgb[~valid] = BG
        out[self.y_bar:self.y_bar + self.bar_h, x0:x1] = srgb[None]
        # the panel: time and the current state
        F, fl, px = self.fonts, self.fl, self.panel_x
        label = f"t = {t_now:6.2f} s" + (f"   (x{self.speed:g} speed)" if self.speed != 1 else "")
        blit_text(out, px, self.pad, F.mask(label, fl, keep=False), FG)
        k = int(state[-1]) if valid[-1] else 0
        y = self.pad + round(fl * 1.5)
        sw = round(fl * 1.0)
        out[y + 2:y + 2 + sw, px:px + sw] = STATE_RGB[k]
        blit_text(out, px + sw + 6, y, F.mask(
            f"state {k}: {STATE_NAMES[k]}" if k else f"state: {STATE_NAMES[0]}", fl), FG)


# -- rendering -------------------------------------------------------------------------------

#: H.264 constant rate factor (lower is better quality and a larger file).
CRF = 23
CAMERA = "side"


def _peak_rss_mib() -> float:
    """This process's peak resident memory [MiB] (VmHWM; getrusage elsewhere)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource             # deferred: POSIX only, the fallback where /proc is absent
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 2**20


def render(run_dir: str | os.PathLike, out_file: str | os.PathLike, width: int = 1280,
           height: int = 720, fps: float = 30, speed: float = 1.0, overlay: bool = True,
           progress: bool | Callable[[str], None] = True, *, start: float | None = None,
           duration: float | None = None, window: float = WINDOW_S,
           shadows: bool = False) -> dict[str, Any]:
    """Render the run in ``run_dir`` to the H.264 MP4 ``out_file`` (or a GIF if it ends
    in ``.gif``), written atomically.

    Args:
      width, height: frame size [px], both even (H.264's 4:2:0 chroma).
      fps: video frame rate; speed: simulated seconds per video second (0.25: slow motion).
      overlay: force arrows and the neural strip (False: the body alone).
      progress: True prints progress to stderr; a callable receives the lines.
      start, duration: the simulated interval to show [s] (default: the whole run).
      window: history shown in the raster [simulated s].
      shadows: MuJoCo's shadows (about 2x slower under software OpenGL).
    Returns:
      Statistics: frames, fps, width, height, video_s, sim_start, sim_end, wall_s,
      render_s_per_video_s, bytes, file, gl_backend, peak_rss_mib (this process).
    Raises:
      GLUnavailable: no OpenGL backend (the message says what to install).
      FileNotFoundError, ValueError, ConfigError: a bad run directory or argument.
    """
    width, height = int(width), int(height)
    if width % 2 or height % 2 or width < 16 or height < 16:
        raise ValueError(f"frame size {width}x{height}: width and height must be even "
                         "and at least 16 (H.264 with 4:2:0 chroma)")
    if not (fps > 0 and speed > 0 and window > 0):
        raise ValueError(f"fps {fps:g}, speed {speed:g}, window {window:g}: each must be > 0")
    run = load_video_run(run_dir)
    t0, t1 = float(run.t[0]), float(run.t[-1])
    a = t0 if start is None else float(start)
    b = t1 if duration is None else a + float(duration)
    if not (t0 <= a < t1) or b <= a:
        raise ValueError(f"interval [{a:g}, {b:g}] s is not inside the run's "
                         f"[{t0:g}, {t1:g}] s")
    b = min(b, t1)
    n = frame_count(b - a, fps, speed)
    if n < 1:
        raise ValueError(f"[{a:g}, {b:g}] s at speed {speed:g} and {fps:g} fps is less than a frame")

    backend = select_gl()
    loaded = _loaded_backend()
    if loaded is not None and loaded != backend:
        return _render_in_child(run_dir, out_file, width, height, fps, speed, overlay, progress,
                                start=a, duration=b - a, window=window, shadows=shadows)
    return _render(run, Path(out_file), width, height, fps, speed, overlay, progress,
                   a, n, window, shadows, backend)


class SceneParts(NamedTuple):
    """What drawing the body needs, shared by the video and the live viewer:
    the compiled model of ``cfg`` and its data, the qpos map, the terrain, the
    body weight (for force arrows), the heel/toe geoms and the floor's geom group."""

    model: Any
    data: Any
    coords: Any
    terrain: Terrain
    body_weight: float
    contact_geoms: list[int]
    floor_group: int


def scene_parts(cfg: Config) -> SceneParts:
    model = mjcf.load_model(cfg)
    geom = B.Geometry.from_params(cfg.body)
    return SceneParts(model, mujoco.MjData(model), Coordinates(cfg.body), Terrain(cfg.ground),
                      geom.total_mass * cfg.body.g,
                      [model.geom(s).id for s in mjcf.CONTACT_SITES],
                      int(model.geom_group[model.geom("floor").id]))


def _say(progress) -> Callable[[str], None] | None:
    if progress is True:
        return lambda s: print(s, file=sys.stderr, flush=True)
    return progress if callable(progress) else None


def _render(run: Run, out: Path, width, height, fps, speed, overlay, progress, t_start, n,
            window, shadows, backend) -> dict[str, Any]:
    import imageio_ffmpeg           # deferred: the encoder, loaded only to write a video
    import mediapy                  # deferred: the encoder, loaded only to write a video

    say = _say(progress)
    model, data, coords, terrain, body_weight, contact_geoms, floor_group = scene_parts(run.cfg)

    u = run.get("u")
    with_strip = overlay and u is not None
    h_view = height
    if with_strip:
        h_view = height - 2 * round(height * STRIP_FRACTION / 2)
    # the offscreen buffer (multisampled) sized to the view, not to scene.xml's
    # 1920x1080: any size renders, and a smaller one takes less memory
    model.vis.global_.offwidth, model.vis.global_.offheight = width, h_view

    opt = mujoco.MjvOption()
    if not terrain.is_flat:          # the profile replaces the flat floor
        opt.geomgroup[floor_group] = 0
    sampler = Sampler(run)
    strip = None
    if with_strip:
        vmax = float(np.max(f(u))) if u.size else 1.0
        strip = Strip(width, height - h_view, vmax, window=window, speed=speed)

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    frame = np.empty((height, width, 3), dtype=np.uint8)
    view = frame[:h_view]
    zeros = np.zeros(B.N_Q)
    gif = out.suffix.lower() == ".gif"
    writer_kw = dict(codec="gif") if gif else dict(
        codec="h264", crf=CRF, ffmpeg_args=["-preset", "medium", "-movflags", "+faststart"])
    t_wall = time.perf_counter()
    report_every = max(1, n // 10)

    def write(tmp: str) -> None:
        with mujoco.Renderer(model, height=h_view, width=width) as renderer, \
                mediapy.VideoWriter(tmp, (height, width), fps=fps, **writer_kw) as writer:
            fl = renderer.scene.flags
            fl[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
            fl[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            for k in range(n):
                tf = t_start + k * speed / fps
                q, F = sampler.at(tf)
                data.qpos[:], data.qvel[:] = coords.from_inertial(q, zeros)
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=CAMERA, scene_option=opt)
                if not terrain.is_flat:
                    add_terrain(renderer.scene, terrain, float(data.subtree_com[0][0]))
                if overlay:
                    add_force_arrows(renderer.scene, data.geom_xpos[contact_geoms], F,
                                     body_weight)
                renderer.render(out=view)
                if strip is not None:
                    strip.draw(frame[h_view:], tf, sampler)
                writer.add_image(frame)
                if say is not None and ((k + 1) % report_every == 0 or k + 1 == n):
                    wall = time.perf_counter() - t_wall
                    say(f"  frame {k + 1:5d}/{n}  t = {tf:7.2f} s  "
                        f"{wall / ((k + 1) / fps):5.2f} s per video second")

    atomic_write(out, write, suffix=out.suffix or ".mp4")
    wall = time.perf_counter() - t_wall
    video_s = n / fps
    return {"file": str(out), "bytes": out.stat().st_size, "frames": n, "fps": fps,
            "width": width, "height": height, "video_s": video_s, "speed": speed,
            "sim_start": t_start, "sim_end": t_start + (n - 1) * speed / fps,
            "overlay": bool(overlay), "neural_strip": with_strip, "wall_s": wall,
            "render_s_per_video_s": wall / video_s, "gl_backend": backend,
            "peak_rss_mib": _peak_rss_mib()}


def _args(run_dir, out_file, width, height, fps, speed, overlay, start, duration, window,
          shadows) -> list[str]:
    a = [str(run_dir), str(out_file), "--width", str(width), "--height", str(height),
         "--fps", repr(float(fps)), "--speed", repr(float(speed)), "--window", repr(float(window))]
    if not overlay:
        a.append("--no-overlay")
    if start is not None:
        a += ["--start", repr(float(start))]
    if duration is not None:
        a += ["--duration", repr(float(duration))]
    if shadows:
        a.append("--shadows")
    return a


def _render_in_child(run_dir, out_file, width, height, fps, speed, overlay, progress, *,
                     start, duration, window, shadows) -> dict[str, Any]:
    """Render in a fresh ``python -m taga_mj.media.render`` (mujoco is loaded here with
    another OpenGL backend, and MUJOCO_GL is read only at mujoco's first import)."""
    backend = select_gl()
    say = _say(progress)
    cmd = [sys.executable, "-m", "taga_mj.media.render", "--json"] + _args(
        run_dir, out_file, width, height, fps, speed, overlay, start, duration, window, shadows)
    if say is None:
        cmd.append("--quiet")
    p = subprocess.Popen(cmd, env=_gl_env(backend), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    err_lines: list[str] = []
    assert p.stderr is not None and p.stdout is not None
    for line in p.stderr:
        line = line.rstrip("\n")
        err_lines.append(line)
        if say is not None:
            say(line)
    out = p.stdout.read()
    if p.wait() != 0:
        raise RuntimeError(f"rendering in a child process failed: "
                           f"{err_lines[-1] if err_lines else p.returncode}")
    return json.loads(out.strip().splitlines()[-1])


def summary(stats: dict[str, Any]) -> str:
    """One line describing a finished render."""
    return (f"wrote {stats['file']}: {stats['frames']} frames, {stats['video_s']:.1f} s at "
            f"{stats['fps']:g} fps (x{stats['speed']:g}), {stats['width']}x{stats['height']}, "
            f"{stats['bytes'] / 1e6:.1f} MB; rendered in {stats['wall_s']:.1f} s "
            f"({stats['render_s_per_video_s']:.2f} s per video second, "
            f"MUJOCO_GL={stats['gl_backend']})")


def main(run_dir: str | os.PathLike, out_file: str | os.PathLike, width: int = 1280,
         height: int = 720, fps: float = 30, speed: float = 1.0, overlay: bool = True, *,
         start: float | None = None, duration: float | None = None,
         progress: bool = True, window: float = WINDOW_S, shadows: bool = False,
         as_json: bool = False) -> int:
    """The ``taga-mj render`` command (and ``walk --video``): render, print one line
    (or the statistics as JSON), return the exit status: 0 written, 1 no OpenGL
    backend (the line says what to install), 2 a bad run directory or argument."""
    try:
        stats = render(run_dir, out_file, width, height, fps, speed, overlay, progress,
                       start=start, duration=duration, window=window, shadows=shadows)
    except GLUnavailable as e:
        print(f"taga-mj render: {e}", file=sys.stderr)
        return 1
    except (FileNotFoundError, ValueError, ConfigError) as e:
        print(f"taga-mj render: error: {e}", file=sys.stderr)
        return 2
    print(json.dumps(stats) if as_json else summary(stats))
    return 0


def _cli(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m taga_mj.media.render",
                                 description="Render a run directory to an MP4 video.")
    ap.add_argument("run_dir")
    ap.add_argument("out_file")
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=720)
    ap.add_argument("--fps", type=float, default=30)
    ap.add_argument("--speed", type=float, default=1.0)
    ap.add_argument("--window", type=float, default=WINDOW_S)
    ap.add_argument("--start", type=float, default=None)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--no-overlay", action="store_true")
    ap.add_argument("--shadows", action="store_true")
    ap.add_argument("--json", action="store_true", help="print the statistics as JSON")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    return main(a.run_dir, a.out_file, a.width, a.height, a.fps, a.speed, not a.no_overlay,
                start=a.start, duration=a.duration, progress=not a.quiet, window=a.window,
                shadows=a.shadows, as_json=a.json)

if __name__ == "__main__":
    sys.exit(_cli())
