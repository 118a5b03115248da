"""The strip below the view (:mod:`taga_mj.media.render`, "Overlays"): the neurons'
outputs as a raster, the global state as a colour bar, the current state and the time,
drawn with numpy (text from Pillow, loaded with the first strip)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...model.neural.rhythm import NEURONS, OSCILLATORS
from .sampler import Sampler
from .scene import ARROW_M_PER_BODY_WEIGHT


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
            if x < self.x0 or x >= bg.shape[1]:      # a frame too narrow for the raster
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
