"""libmujoco, the C library under the mujoco package: where it is (:data:`LIB`, which
:mod:`taga_mj.jit` loads for the compiled loop's ``mj_step``/``mj_forward``) and its one
global that taga-mj sets, MuJoCo's profiling timer callback (:func:`mujoco_timers`).

Not a kernel module: nothing here is compiled, so it is not in the kernel cache key
(:func:`taga_mj.jit.kernel_sources`)."""

from __future__ import annotations

import ctypes
import glob
import os

import mujoco


def _libmujoco() -> str:
    here = os.path.dirname(mujoco.__file__)
    hits = sorted(glob.glob(os.path.join(here, "libmujoco.so*")) +
                  glob.glob(os.path.join(here, "libmujoco*.dylib")) +
                  glob.glob(os.path.join(here, "mujoco*.dll")))
    if not hits:
        raise ImportError("libmujoco not found next to the mujoco package; taga-mj's compiled "
                          "loop calls mj_step/mj_forward from it")
    return hits[0]


#: The path of libmujoco.
LIB = _libmujoco()

#: mjcb_time as the mujoco package set it, and whether taga-mj's engines keep it.
_TIMER = {"installed": None, "on": False}


def mujoco_timers(on: bool | None = None) -> bool:
    """MuJoCo's profiling timers for this process: off (the default) or on; ``None``
    applies the last choice. Returns the choice.

    The mujoco package installs a timer callback (``mjcb_time``) that ``mj_step`` and
    ``mj_forward`` call at the start and end of each of their stages to fill
    ``MjData.timer``. In this model's bare RK4 ``mj_step`` it took about a third of the
    step (measured 9.2 -> 5.9 us with it cleared). taga-mj reads no timer, so each of its
    MuJoCo engines applies this choice when it is built
    (:class:`taga_mj.sim.engines.mujoco.MujocoEngine`); ``MjData.timer`` then stays zero.
    ``mujoco_timers(True)`` puts the package's callback back, for the engines built after
    it too. The callback is one global of libmujoco: the choice holds for every MuJoCo
    model of the process."""
    cell = ctypes.c_void_p.in_dll(ctypes.CDLL(LIB), "mjcb_time")
    if _TIMER["installed"] is None:
        _TIMER["installed"] = cell.value
    if on is not None:
        _TIMER["on"] = bool(on)
    cell.value = _TIMER["installed"] if _TIMER["on"] else None
    return _TIMER["on"]
