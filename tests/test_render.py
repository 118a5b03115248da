"""Videos (taga_mj.media.render) and the live viewer's guard (taga_mj.media.viewer).

The overlay, the interpolation and the scene decorations are checked without
OpenGL; the tests that render are skipped, with the reason, where no offscreen
backend (EGL or OSMesa) works.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.media import render as R
from taga_mj.model.body.ground import Terrain
from taga_mj.model.neural.rhythm import NEURONS
from taga_mj.analysis.run import Run
from taga_mj.config.load import config_of_run, load_config
from taga_mj.config.params import apply_overrides, paper_config

GL_OK, GL_WHY = R.gl_available()
needs_gl = pytest.mark.skipif(not GL_OK, reason=f"no offscreen OpenGL: {GL_WHY}")


# -- a short run on disk -------------------------------------------------------------------

@pytest.fixture(scope="module")
def short_run(tmp_path_factory) -> Path:
    """1.05 s of the default configuration on the MuJoCo engine, written as
    ``taga-mj walk`` writes it (:func:`taga_mj.analysis.run.write_run`)."""
    from taga_mj.analysis.run import write_run
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim.engines.mujoco import MujocoEngine
    from taga_mj.sim.simulate import simulate
    cfg = load_config("default")
    res = simulate(MujocoEngine(cfg), NeuralController(cfg), 1.05, record_dt=cfg.sim.record_dt)
    d = tmp_path_factory.mktemp("run")
    write_run(d, res, cfg)
    return d


def _decode(path: Path) -> tuple[dict, np.ndarray]:
    """(metadata, frames (n, h, w, 3)) of a video, decoded by imageio-ffmpeg."""
    import imageio_ffmpeg
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return meta, np.stack([np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in gen])


# -- no OpenGL needed -----------------------------------------------------------------------

def test_frame_count():
    assert R.frame_count(1.0, 30, 1.0) == 30
    assert R.frame_count(1.0 - 1e-12, 30, 1.0) == 30       # record times carry rounding
    assert R.frame_count(60.0, 60, 1.0) == 3600
    assert R.frame_count(1.0, 30, 0.25) == 120              # slow motion: 4 s of video
    assert R.frame_count(0.02, 30, 1.0) == 0


def _synthetic_run(n: int = 801, dt: float = 0.005) -> Run:
    t = np.arange(n) * dt
    q = np.outer(t, np.arange(1, 25, dtype=float))          # linear in t
    F = np.zeros((n, 4, 2))
    F[:, 0, 1] = 100.0 * t
    u = -np.ones((n, len(NEURONS)))
    s_g = np.zeros((n, 6))
    for i in range(len(NEURONS)):                           # neuron i fires in [0.2 i, 0.2 i + 0.1)
        u[(t >= 0.2 * i) & (t < 0.2 * i + 0.1), i] = 2.0
    s_g[t >= 1.0, 2] = 1.0                                  # state 3 from t = 1 s
    return Run({"t": t, "q": q, "F_g": F, "u": u, "s_g": s_g}, {}, paper_config())


def test_sampler_interpolates_linearly_and_holds_states():
    run = _synthetic_run()
    s = R.Sampler(run)
    q, F = s.at(1.2345)
    np.testing.assert_allclose(q, 1.2345 * np.arange(1, 25), rtol=1e-12)
    assert F[0, 1] == pytest.approx(123.45)
    np.testing.assert_array_equal(s.at(run.t[-1])[0], run.q[-1])
    fu, state, valid = s.history(np.array([-0.1, 0.05, 0.999, 1.0, 1.003]))
    np.testing.assert_array_equal(valid, [False, True, True, True, True])
    np.testing.assert_array_equal(state[1:], [0, 0, 3, 3])
    assert fu[1, 0] == 2.0 and fu[1, 1] == 0.0


def test_strip_raster_shows_each_neuron_when_it_fires():
    run = _synthetic_run()
    strip = R.Strip(1280, 230, vmax=2.0)
    out = np.zeros((230, 1280, 3), np.uint8)
    t_now = 3.5
    strip.draw(out, t_now, R.Sampler(run))
    cols = strip.columns(t_now)
    hot, cold = strip.lut[255], strip.lut[0]
    for i in range(len(NEURONS)):
        y = strip.y_rows[i] + strip.row_h // 2
        row = out[y, strip.x0:strip.x0 + strip.rw]
        firing = (cols >= 0.2 * i + 0.01) & (cols < 0.2 * i + 0.09)
        quiet = (cols >= 0.0) & ((cols < 0.2 * i - 0.01) | (cols >= 0.2 * i + 0.11))
        if firing.any():
            assert np.all(row[firing] == hot), NEURONS[i]
        assert np.all(row[quiet] == cold), NEURONS[i]
    bar = out[strip.y_bar + strip.bar_h // 2, strip.x0:strip.x0 + strip.rw]
    assert np.all(bar[(cols >= 0) & (cols < 0.99)] == R.STATE_RGB[0])
    assert np.all(bar[cols >= 1.01] == R.STATE_RGB[3])
    assert np.all(bar[cols < -0.01] == R.BG)               # before the run: background
    swatch = out[strip.pad + round(strip.fl * 1.5) + 4, strip.panel_x + 2]
    np.testing.assert_array_equal(swatch, R.STATE_RGB[3])  # the current state, beside


@pytest.fixture(scope="module")
def scene():
    import mujoco
    from taga_mj.model.body import mjcf
    model = mjcf.load_model(paper_config())
    return mujoco.MjvScene(model, maxgeom=4000)


def test_force_arrows_start_at_the_contact_and_scale_with_the_force(scene):
    import mujoco
    W = 700.0
    points = np.array([[0.1, -0.09, 0.0], [0.3, 0.09, 0.01], [0.2, -0.09, 0.0], [0.4, 0.09, 0.0]])
    F = np.array([[30.0, 400.0], [0.0, 0.5 * R.ARROW_MIN_FRACTION * W], [-50.0, 200.0], [0.0, 0.0]])
    scene.ngeom = 0
    assert R.add_force_arrows(scene, points, F, W) == 2     # the tiny and the zero force: none
    for g, k in zip(scene.geoms[:2], (0, 2)):
        assert g.type == mujoco.mjtGeom.mjGEOM_ARROW
        np.testing.assert_allclose(g.pos, [points[k, 0], R.ARROW_Y, points[k, 2]], atol=1e-6)
        axis = g.mat.reshape(3, 3)[:, 2]                     # the arrow's axis, world frame
        np.testing.assert_allclose(axis, np.array([F[k, 0], 0, F[k, 1]]) / np.hypot(*F[k]),
                                   atol=1e-6)
        assert g.size[2] == pytest.approx(R.ARROW_M_PER_BODY_WEIGHT * np.hypot(*F[k]) / W)
    for g in scene.geoms[:2]:                                # heel_r and toe_r: the right foot
        np.testing.assert_allclose(g.rgba, R.ARROW_RGBA[B.FOOT_R], atol=1e-6)


@pytest.mark.parametrize("kind, extra", [
    ("slope", {"slope": 0.1}), ("step", {"amplitude": 0.05}),
    ("sine", {"amplitude": 0.03, "wavelength": 0.8})])
def test_terrain_boxes_follow_the_profile(scene, kind, extra):
    TOL = 1e-5        # [m]; MjvGeom holds float32 (1e-7 relative)
    import mujoco
    cfg = apply_overrides(paper_config(), {"ground": {"terrain": kind, "x0": 1.0, **extra}})
    terrain = Terrain(cfg.ground)
    scene.ngeom = 0
    n = R.add_terrain(scene, terrain, 1.3, half_span=2.0)
    xs = R.terrain_pieces(terrain, -0.7, 3.3, fine=(1.3 - R.FINE_HALF_SPAN_M, 1.3 + R.FINE_HALF_SPAN_M))
    assert xs[0] == -0.7 and xs[-1] == 3.3 and 1.0 in xs
    boxes = [g for g in scene.geoms[:scene.ngeom] if g.type == mujoco.mjtGeom.mjGEOM_BOX]
    assert len(boxes) == n == len(xs) - 1
    for g, xa, xb in zip(boxes, xs[:-1], xs[1:]):
        R_ = g.mat.reshape(3, 3).astype(float)
        top = g.pos + R_[:, 2] * g.size[2]
        a, b = top - R_[:, 0] * g.size[0], top + R_[:, 0] * g.size[0]
        # the top edge runs from (xa, y_g) to (xb, y_g), y_g taken just inside the
        # piece (a step is vertical at x0)
        np.testing.assert_allclose(a[[0, 2]], [xa, float(terrain(xa + 1e-9))], atol=TOL)
        np.testing.assert_allclose(b[[0, 2]], [xb, float(terrain(xb - 1e-9))], atol=TOL)
        assert g.pos[2] < top[2]                               # the box lies below its top


def test_no_backend_names_the_packages_in_one_line():
    with pytest.raises(R.GLUnavailable) as e:
        R.select_gl(("bogus",))
    msg = str(e.value)
    assert "\n" not in msg and "MUJOCO_GL=bogus" in msg
    for pkg in ("libegl1", "libgl1-mesa-dri", "libosmesa6"):
        assert pkg in msg


def test_render_refuses_bad_arguments_before_any_work(tmp_path, capsys):
    with pytest.raises(ValueError, match="even"):
        R.render(tmp_path, tmp_path / "v.mp4", width=321, height=180)
    assert R.main(tmp_path / "missing", tmp_path / "v.mp4") == 2
    assert "taga-mj walk --out" in capsys.readouterr().err
    assert not (tmp_path / "v.mp4").exists()


def test_a_video_reads_only_its_arrays_of_the_stored_run(shared_short_run_dir):
    """load_video_run: analysis.run's reader, asked for VIDEO_ARRAYS alone."""
    run = R.load_video_run(shared_short_run_dir)
    assert set(run.arrays) == set(R.VIDEO_ARRAYS)           # the short walk has u and s_g
    assert run.q.shape == (len(run.t), 24) and run.F_g.shape == (len(run.t), 4, 2)
    assert run.get("qd") is None and run.cfg.name == run.metrics["config"]["name"]


def test_config_of_run_round_trips():
    cfg = load_config("default")
    assert config_of_run({"config": cfg.to_dict()}) == cfg


def test_view_without_a_display_says_so(monkeypatch, capsys):
    from taga_mj.media import viewer
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert viewer.main(paper_config(), None, None) == 1
    err = capsys.readouterr().err
    assert "no display" in err and "taga-mj render" in err


# -- rendering ----------------------------------------------------------------------------

@needs_gl
def test_one_second_render(short_run, tmp_path):
    out = tmp_path / "one.mp4"
    stats = R.render(short_run, out, width=320, height=180, fps=30, duration=1.0, progress=False)
    assert stats["frames"] == 30 and stats["video_s"] == pytest.approx(1.0)
    meta, frames = _decode(out)
    assert meta["codec"] == "h264" and meta["fps"] == 30 and tuple(meta["size"]) == (320, 180)
    assert frames.shape == (30, 180, 320, 3)
    assert frames.reshape(30, -1).std(axis=1).min() > 10            # none is blank
    h_view = 180 - 2 * round(180 * R.STRIP_FRACTION / 2)
    view, strip = frames[:, :h_view].astype(float), frames[:, h_view:].astype(float)
    steps = np.abs(np.diff(view, axis=0)).mean(axis=(1, 2, 3))
    assert steps.min() > 0.05                                         # the body moves every frame
    assert np.abs(view[-1] - view[0]).mean() > 1.0
    assert np.abs(strip[-1] - strip[0]).mean() > 1.0                  # the raster scrolls
    corner = strip[:, -4:, -4:]                                       # strip background
    assert np.abs(corner - R.BG).max() < 12


@needs_gl
def test_no_overlay_is_the_scene_alone(short_run, tmp_path):
    out = tmp_path / "plain.mp4"
    stats = R.render(short_run, out, width=320, height=180, fps=30, duration=0.2,
                     overlay=False, progress=False)
    _, frames = _decode(out)
    assert len(frames) == stats["frames"] == 6
    bottom = frames[:, -10:].astype(float)                            # the floor, not the strip
    assert np.abs(bottom - R.BG).mean() > 30


def _peak_rss(run_dir: Path, out: Path, duration: float) -> dict:
    cmd = [sys.executable, "-m", "taga_mj.media.render", str(run_dir), str(out), "--json",
           "--quiet", "--width", "480", "--height", "270", "--speed", "0.25", "--duration",
           str(duration)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


@needs_gl
def test_memory_does_not_grow_with_the_video(short_run, tmp_path):
    """Frames are streamed: 5x more frames cost no more memory. (Holding the extra
    96 frames of 480x270 would add 37 MB.)"""
    short = _peak_rss(short_run, tmp_path / "a.mp4", 0.2)
    long = _peak_rss(short_run, tmp_path / "b.mp4", 1.0)
    assert (short["frames"], long["frames"]) == (24, 120)
    assert long["peak_rss_mib"] - short["peak_rss_mib"] < 8.0, (short, long)


def test_a_full_disk_while_encoding_is_one_line_and_leaves_no_video(short_run, tmp_path):
    """ffmpeg's "No space left on device" (as mediapy reports it) is the one-line refusal
    of every failed write, naming the video, and the half-written file is removed. Run in
    a child with MUJOCO_GL set, so that the video is encoded in that process, where the
    encoder is replaced by one that meets a full disk."""
    out = tmp_path / "v" / "full.mp4"
    out.parent.mkdir()
    code = f"""
import mediapy
class FullDisk(mediapy.VideoWriter):
    def add_image(self, image):
        raise RuntimeError("Error writing 'x.mp4': Error submitting a packet to the "
                           "muxer: No space left on device")
mediapy.VideoWriter = FullDisk
from taga_mj.errors import ConfigError
from taga_mj.media import render as R
try:
    R.render({str(short_run)!r}, {str(out)!r}, width=320, height=180, fps=10, duration=0.2,
             progress=False)
except ConfigError as e:
    print("refused:", e)
"""
    env = {**__import__("os").environ, "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=300)
    assert "refused:" in r.stdout and "full.mp4: cannot be written (No space left on device)" \
        in r.stdout, r.stdout + r.stderr
    assert list(out.parent.iterdir()) == []


def test_a_frame_too_small_for_the_overlay_is_refused_by_name(short_run, tmp_path):
    with pytest.raises(ValueError, match=r"64x36: the overlay's strip and legends need at "
                                         r"least 96x54.*--no-overlay"):
        R.render(short_run, tmp_path / "s.mp4", width=64, height=36, progress=False)
    assert not (tmp_path / "s.mp4").exists()
