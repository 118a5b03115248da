"""Live view: a run in MuJoCo's interactive viewer (``taga-mj view``).

The simulation is the one ``taga-mj walk`` runs (any engine, the same
controller, stepped by this thread); MuJoCo's passive viewer
(``mujoco.viewer.launch_passive``) only draws it. The body is posed in a model
of its own from the paper's coordinates, as in :mod:`taga_mj.media.render`, so the
reference engine can be watched too and the engine's own MjData is never
touched by the viewer. The ground forces are drawn as arrows and a non-flat
terrain as its profile (the same decorations as the videos); the time, the
global state and the run's status are shown as text in a corner.

Pacing: the simulation is held to at most ``speed`` times real time; where it
runs slower it simply runs as fast as it can. A fall stops the stepping and
leaves the last pose on screen until the window is closed; with a ``duration``
the window closes when it has run that long. Space pauses and resumes; Tab and
Shift-Tab show MuJoCo's side panels (hidden at the start).

Pushing the walker. MuJoCo's mouse perturbation works as in its own viewer:
double-click a segment to select it, then Ctrl + right-drag pulls it (Ctrl +
left-drag turns it). The force is MuJoCo's (``mjv_applyPerturbForce`` on the
selected body, the spring the viewer draws between the body and the mouse), and
it enters the run as an external force on that segment's centre of mass
(:func:`mouse_pulse`; a :class:`~taga_mj.sim.schedule.Pulse` row of the run's
schedule, rewritten every frame), so it acts on any engine and contact model;
the status text shows it while it acts.
"""

from __future__ import annotations

import os
import sys
import threading
import time

import mujoco
import numpy as np

from ..analysis.gait import current_global_state
from ..config.params import Config
from ..model.body import segments as B
from ..sim.loop import RUNNING
from ..sim.schedule import Pulse, Schedule
from ..sim.simulate import Runner, fall_reason
from .render.overlay import STATE_NAMES
from .render.scene import add_force_arrows, add_terrain, scene_parts

#: Screen refresh the loop aims at [Hz].
VIEW_HZ = 60.0
#: Key that pauses and resumes the simulation (GLFW key code of the space bar).
KEY_PAUSE = 32
#: Longest stretch of stepping between two screen updates [s of wall time], when
#: the simulation cannot keep up with ``speed`` x real time.
MAX_STEP_WALL_S = 0.1


def display_available() -> tuple[bool, str]:
    """(True, "") where a window can be opened, else (False, why). On Linux a
    display needs DISPLAY (X11) or WAYLAND_DISPLAY; macOS and Windows have one."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                  or os.environ.get("WAYLAND_DISPLAY")):
        return False, ("no display: DISPLAY and WAYLAND_DISPLAY are not set, so the "
                       "interactive viewer cannot open a window (on a headless machine use "
                       "`taga-mj walk --video` or `taga-mj render` for a video, or run "
                       "under a virtual display: xvfb-run -a taga-mj view)")
    return True, ""


def mouse_pulse(model, data, pert) -> tuple[int, float, float, float] | None:
    """The viewer's mouse perturbation as a force on a segment: (segment index in
    :data:`taga_mj.model.body.segments.SEGMENTS`, F_x [N], F_y [N], clockwise M [N m]) at its centre
    of mass, or None when nothing is being dragged.

    ``model``/``data`` are the drawn body, posed (after ``mj_forward``); ``pert`` is
    the viewer's ``MjvPerturb``. The force is MuJoCo's own, ``mjv_applyPerturbForce``
    (a spring from the grabbed point to the mouse, damped by the body's velocity; written to ``data.xfrc_applied``, which acts at the body's centre of mass, so
    its x, z force and its torque about +y, clockwise seen from the side camera,
    are the paper's F_x, F_y and M)."""
    if not pert.active or pert.select <= 0:
        return None
    name = model.body(pert.select).name
    if name not in B.SEGMENTS:
        return None
    data.xfrc_applied[:] = 0.0
    mujoco.mjv_applyPerturbForce(model, data, pert)
    f = data.xfrc_applied[pert.select].copy()
    data.xfrc_applied[:] = 0.0
    return B.SEGMENTS.index(name), float(f[0]), float(f[2]), float(f[4])


def main(cfg: Config, engine, controller, *, duration: float | None = None,
         speed: float = 1.0, state=None, overlay: bool = True) -> int:
    """The ``taga-mj view`` command: simulate ``engine`` with ``controller`` and show
    it live; return the exit status (0 closed or finished, 1 no display).

    Args:
      cfg: the configuration (the drawn body and terrain are built from it).
      engine, controller: as for :func:`taga_mj.sim.simulate.simulate` (the CLI's
        ``--engine/--mode/--integrator/--controller``).
      duration: simulate this many seconds, then close the window (None: until the
        window is closed). After a fall the window stays open on the last pose.
      speed: at most this many simulated seconds per wall-clock second.
      state: start from this :class:`~taga_mj.sim.state.SimState` (``--resume``).
      overlay: draw the ground-force arrows and the status text.
    """
    ok, why = display_available()
    if not ok:
        print(f"taga-mj view: {why}", file=sys.stderr)
        return 1
    if not speed > 0:
        raise ValueError(f"speed {speed:g} must be > 0")
    import mujoco.viewer            # deferred: the interactive viewer's GL window (GLFW)

    model, data, coords, terrain, body_weight, contact_geoms, floor_group = scene_parts(cfg)
    recorder = getattr(controller, "record", None)

    st = engine.initial(controller) if state is None else state.copy()
    # one dormant pulse: the mouse perturbation's row, rewritten every frame
    runner = Runner(engine, controller, Schedule(pulses=(Pulse(B.SEGMENTS[0], -2.0, -1.0),)))
    push = runner.sched.pulses[0]
    t_end = None if duration is None else st.t + duration
    status = "running"
    frame_dt = 1.0 / VIEW_HZ

    def show(v) -> None:
        data.qpos[:], data.qvel[:] = coords.from_inertial(st.q, st.qd)
        data.time = st.t
        mujoco.mj_forward(model, data)
        scn = v.user_scn
        scn.ngeom = 0
        if not terrain.is_flat:
            add_terrain(scn, terrain, float(data.subtree_com[0][0]))
        if overlay:
            fr = engine.frame(st.q, st.qd, st.latch)
            add_force_arrows(scn, data.geom_xpos[contact_geoms], fr.F_g, body_weight)
            lines = [f"t = {st.t:.2f} s", status]
            if push[1] <= st.t < push[2]:
                lines.append(f"push on {B.SEGMENTS[int(push[0])]}: F = ({push[3]:+.0f}, "
                             f"{push[4]:+.0f}) N, M = {push[5]:+.0f} N m")
            if recorder is not None:
                s_g = np.asarray(recorder(st.t, fr, st.c).s_g)[None]
                k = int(current_global_state(s_g)[0])
                lines.insert(1, f"state {k}: {STATE_NAMES[k]}")
            v.set_texts((None, mujoco.mjtGridPos.mjGRID_TOPLEFT, "\n".join(lines), None))

    paused = threading.Event()

    def on_key(keycode: int) -> None:
        if keycode == KEY_PAUSE:
            if paused.is_set():
                paused.clear()
            else:
                paused.set()

    before = set(threading.enumerate())
    v = mujoco.viewer.launch_passive(model, data, key_callback=on_key,
                                     show_left_ui=False, show_right_ui=False)
    # the viewer's own thread: waited for at the end, since leaving the process
    # while it still tears down its window crashes (google-deepmind/mujoco#790)
    ui_threads = [t for t in threading.enumerate() if t not in before]
    try:
        if not terrain.is_flat:
            v.opt.geomgroup[floor_group] = 0
        v.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        v.cam.trackbodyid = model.body("pelvis").id
        v.cam.distance, v.cam.azimuth, v.cam.elevation = 3.5, 90.0, -5.0
        wall0, sim0 = time.perf_counter(), st.t
        while v.is_running():
            t_frame = time.perf_counter()
            if paused.is_set():
                wall0, sim0 = t_frame, st.t
            elif status == "running":
                target = sim0 + (t_frame - wall0) * speed
                if t_end is not None:
                    target = min(target, t_end)
                n = int(round((target - st.t) / engine.dt))
                if n > 0:                     # the one compiled loop, a frame's worth at a time
                    code = runner.advance(st, n)
                    reason = fall_reason(st) if code != RUNNING else None
                    if reason is not None:
                        status = f"{reason} at t = {st.t:.2f} s (close the window to exit)"
                        print(f"taga-mj view: {status}", file=sys.stderr)
                    elif time.perf_counter() - t_frame > MAX_STEP_WALL_S:
                        # slower than `speed` x real time: show it, and pile up no backlog
                        wall0, sim0 = time.perf_counter(), st.t
                if status == "running" and t_end is not None and st.t >= t_end - 1e-12:
                    print(f"taga-mj view: ran {duration:g} s", file=sys.stderr)
                    break
            with v.lock():
                show(v)
                f = mouse_pulse(model, data, v.perturb)
                if f is None:
                    push[1], push[2] = -2.0, -1.0           # dormant
                else:
                    push[:] = (f[0], -np.inf, np.inf, f[1], f[2], f[3])
            v.sync()
            rest = frame_dt - (time.perf_counter() - t_frame)
            if rest > 0:
                time.sleep(rest)
    finally:
        v.close()
        for t in ui_threads:
            t.join(timeout=10.0)
    return 0
