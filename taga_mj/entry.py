"""The console script ``taga-mj``: the environment is checked before anything imports
mujoco, then the command line runs (:func:`taga_mj.cli.main`).

mujoco's own import raises a RuntimeError on a ``MUJOCO_GL`` it does not know, and
every command imports mujoco. Here that is one line naming the variable and its
allowed values, with exit status 2."""

from __future__ import annotations

import importlib
import os
import platform
import sys

#: What mujoco accepts in MUJOCO_GL, by platform (mujoco/rendering/classic/gl_context.py).
_OFF = ("disable", "disabled", "off", "false", "0")
_ON = ("enable", "enabled", "on", "true", "1", "glfw", "")
_PLATFORM_GL = {"Linux": ("glx", "egl", "osmesa"), "Windows": ("wgl",), "Darwin": ("cgl",)}


def mujoco_gl_problem(environ=os.environ, system: str | None = None) -> str | None:
    """Why ``MUJOCO_GL`` would stop mujoco from importing, or None when it is fine."""
    value = environ.get("MUJOCO_GL", "").strip().lower()
    allowed = _ON + _PLATFORM_GL.get(system or platform.system(), ()) + _OFF
    if value in allowed:
        return None
    return (f"MUJOCO_GL={environ['MUJOCO_GL']!r} is not a back end mujoco knows; choose one "
            f"of {', '.join(a for a in allowed if a)}, or unset it (videos then pick egl "
            "or osmesa themselves)")


def main(argv: list[str] | None = None) -> int:
    """``taga-mj``: the environment checked, then :func:`taga_mj.cli.main`."""
    problem = mujoco_gl_problem()
    if problem:
        print(f"taga-mj: error: {problem}", file=sys.stderr)
        return 2
    # the command line is imported only now: importing it imports mujoco (checked above)
    return importlib.import_module(".cli", __package__).main(argv)
