"""Rendering a run to a video (``taga-mj render``): the arguments checked, each frame
posed, decorated and drawn offscreen and streamed to the H.264 (or GIF) encoder, in this
process or, where mujoco is loaded here with another OpenGL back end, in a child
(``python -m taga_mj.media.render``, :func:`module_main`)."""

from __future__ import annotations

import argparse
import errno
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import mujoco
import numpy as np

from ...analysis.run import Run
from ...errors import ConfigError
from ...files import atomic_write
from ...model.body import segments as B
from ...model.functions import f
from .gl import GLUnavailable, gl_env, loaded_backend, select_gl
from .overlay import STRIP_FRACTION, WINDOW_S, Strip
from .sampler import Sampler, frame_count, load_video_run
from .scene import add_force_arrows, add_terrain, scene_parts


#: ffmpeg's words for the machine's write failures (:data:`taga_mj.files.WRITE_ERRNOS`), as
#: the encoder's error reports them: a full disk while a video is written is then one line
#: naming the file, as every other write's is, and no half-written video is left.
FFMPEG_WRITE_ERRORS = {"No space left on device": errno.ENOSPC,
                       "Disk quota exceeded": errno.EDQUOT, "File too large": errno.EFBIG,
                       "Read-only file system": errno.EROFS, "Permission denied": errno.EACCES}

#: The smallest frame (width, height) [px] the overlay's strip and legends are drawn in.
OVERLAY_MIN = (96, 54)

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
    if overlay and (width < OVERLAY_MIN[0] or height < OVERLAY_MIN[1]):
        raise ValueError(f"frame size {width}x{height}: the overlay's strip and legends need "
                         f"at least {OVERLAY_MIN[0]}x{OVERLAY_MIN[1]}; give a larger size or "
                         "no overlay (--no-overlay)")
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
    loaded = loaded_backend()
    if loaded is not None and loaded != backend:
        return _render_in_child(run_dir, out_file, width, height, fps, speed, overlay, progress,
                                start=a, duration=b - a, window=window, shadows=shadows)
    return _render(run, Path(out_file), width, height, fps, speed, overlay, progress,
                   a, n, window, shadows, backend)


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
        try:
            encode(tmp)
        except (RuntimeError, BrokenPipeError) as e:
            for words, code in FFMPEG_WRITE_ERRORS.items():
                if words in str(e):
                    raise OSError(code, words, tmp) from None
            raise

    def encode(tmp: str) -> None:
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
    p = subprocess.Popen(cmd, env=gl_env(backend), stdout=subprocess.PIPE,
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


def module_main(argv: Sequence[str] | None = None) -> int:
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
