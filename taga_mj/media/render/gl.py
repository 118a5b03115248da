"""The OpenGL back end of offscreen rendering (:mod:`taga_mj.media.render`, "OpenGL"):
each candidate probed in a fresh process, the one that draws chosen, ``MUJOCO_GL`` set
for this process while mujoco is not imported yet."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from typing import Sequence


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


def gl_env(backend: str) -> dict[str, str]:
    """This process's environment with ``MUJOCO_GL=backend`` (and ``PYOPENGL_PLATFORM``
    where the backend needs it), for a child process."""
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
        p = subprocess.run([sys.executable, "-c", _PROBE], env=gl_env(backend),
                           capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return f"no answer within {timeout:g} s"
    if p.returncode == 0:
        return None
    lines = [ln.strip() for ln in p.stderr.splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit status {p.returncode}"


def loaded_backend() -> str | None:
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
            if loaded_backend() is None:
                env = gl_env(backend)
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
