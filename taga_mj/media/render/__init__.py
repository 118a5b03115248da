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

Modules (each one purpose; this package holds their public names)::

    render/
      gl.py        the OpenGL back end: probed in a fresh process, chosen
      sampler.py   the run a video shows, sampled at any time
      scene.py     the body's scene: pose map, force arrows, terrain (shared with the viewer)
      overlay.py   the strip below the view: neuron raster, global state, time
      encoder.py   render(): the frames drawn and streamed to the encoder; main
      __main__.py  python -m taga_mj.media.render (the child process)
"""

from .encoder import CAMERA, CRF, main, module_main, render, summary
from .gl import (GL_BACKENDS, GL_PACKAGES, PROBE_TIMEOUT_S, GLUnavailable, gl_available, gl_env,
                 loaded_backend, probe_gl, select_gl)
from .overlay import (BG, DIM, FG, STATE_NAMES, STATE_RGB, STRIP_FRACTION, WINDOW_S, Strip,
                      blit_text)
from .sampler import VIDEO_ARRAYS, Sampler, frame_count, load_video_run
from .scene import (ARROW_M_PER_BODY_WEIGHT, ARROW_MIN_FRACTION, ARROW_RGBA, ARROW_WIDTH,
                    ARROW_Y, EDGE_RGBA, EDGE_WIDTH, FINE_HALF_SPAN_M, SINE_SEGMENTS_PER_WAVELENGTH,
                    TERRAIN_HALF_SPAN_M, TERRAIN_Y, TILE_M, TILE_RGBA, SceneParts, add_force_arrows,
                    add_terrain, scene_parts, terrain_pieces)
