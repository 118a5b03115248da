"""The compiler switch: one source for every equation, compiled or not.

Every equation of the model is a plain Python function on floats and numpy
arrays, decorated with :func:`kernel`. With numba available (the default) the
decorator compiles it in nopython mode, so that the whole closed loop
(:mod:`taga_mj.sim.loop`) runs without returning to the interpreter; the compiled
code is cached on disk, so only the first run after an install (or after an
edit of the package) pays the compile time. With ``NUMBA_DISABLE_JIT=1`` numba
makes the decorator the identity and the very same source runs as ordinary
Python: that is the uncompiled path the tests compare against (to 1e-12) and
``taga-mj bench`` times for the record.

MuJoCo's C functions are reached from compiled code through
``numba.types.ExternalFunction`` on ``libmujoco`` loaded once with
``llvmlite.binding.load_library_permanently`` (unlike a ctypes function
object, this compiles into cacheable code); uncompiled, the same names are
ctypes functions of the same library. Both take ``MjModel._address`` and
``MjData._address``.

Cache. numba keys its cache on each function's own file, not on the files of
the functions it calls, so an edit of ``ground.py`` would not invalidate a
cached loop. The cache directory is therefore keyed by a hash of every kernel
source file of the package (``NUMBA_CACHE_DIR`` set by the user wins).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import re
import tempfile
from pathlib import Path

import numba
from numba import njit, types

from .mjlib import LIB

_PKG = Path(__file__).resolve().parent


#: Hashed whatever they import: this file, and the modules of the packed parameter
#: vector (its spans are compile-time constants of the kernels; params.py's dataclasses
#: fix their sizes).
_ALWAYS = ("jit.py", "config/params.py", "config/packing.py")
#: An import of this module, in any subpackage: ``from .jit import``, ``from ..jit
#: import``, ``from ...jit import``, ``from taga_mj.jit import``, ``from .. import jit``.
_IMPORTS_JIT = re.compile(rb"^[ \t]*from[ \t]+(?:\.+|taga_mj\.)jit[ \t]+import\b"
                          rb"|^[ \t]*from[ \t]+(?:\.+|taga_mj)[ \t]+import[ \t(]+[^\n]*\bjit\b"
                          rb"|^[ \t]*import[ \t]+taga_mj\.jit\b", re.M)


def kernel_sources() -> list[str]:
    """The kernel source files, by their path relative to the package (sorted): the
    :data:`_ALWAYS` files and every module, in every subpackage, that imports this one."""
    out = []
    for p in _PKG.rglob("*.py"):
        rel = p.relative_to(_PKG).as_posix()
        if rel in _ALWAYS or _IMPORTS_JIT.search(p.read_bytes()):
            out.append(rel)
    return sorted(out)


def _source_hash() -> str:
    """Hash of the kernel sources (:func:`kernel_sources`), each with its path relative
    to the package, so that a file moved between subpackages changes it too."""
    h = hashlib.sha256(numba.__version__.encode())
    for rel in kernel_sources():
        h.update(rel.encode())
        h.update((_PKG / rel).read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "taga-mj", "numba", _source_hash())


def _writable_cache_dir() -> str:
    """:func:`_cache_dir`, or a folder under the system's temporary directory when the
    home cache cannot be written (a read-only home, a sandbox)."""
    for path in (_cache_dir(), os.path.join(tempfile.gettempdir(), "taga-mj-numba",
                                             _source_hash())):
        try:
            os.makedirs(path, exist_ok=True)
            probe = os.path.join(path, f".probe-{os.getpid()}")
            with open(probe, "w"):
                pass
            os.remove(probe)
            return path
        except OSError:
            continue
    return _cache_dir()


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = _writable_cache_dir()

#: True when kernels are compiled (numba's JIT not disabled).
COMPILED: bool = not numba.config.DISABLE_JIT


def kernel(fn):
    """Compile ``fn`` (nopython, cached, no fastmath: IEEE results, the same bits
    on every run); the identity under ``NUMBA_DISABLE_JIT=1``.

    Kernels never allocate (their callers pass every array in), so they are compiled
    without numba's reference counting (``_nrt=False``): an array passed or taken from
    a record costs no atomic increment, which in the closed loop was a quarter of the
    time per step."""
    return njit(cache=True, fastmath=False, error_model="numpy", _nrt=False)(fn)


def call_kernel(fn):
    """:func:`kernel`, never inlined (the object-mode bridges to Python)."""
    return njit(cache=True, fastmath=False, error_model="numpy")(fn)


def inline_kernel(fn):
    """:func:`kernel`, inlined into its callers at numba's IR level: for the loop's
    helpers that take the run's records (Model, Scratch, Work) and the small equations
    called at every stage; passing those records by value to an out-of-line call cost
    about as much as the physics (measured: the loop 1.3x slower without it)."""
    return njit(cache=True, fastmath=False, error_model="numpy", inline="always",
                _nrt=False)(fn)


def cache_dir() -> str:
    """Where compiled kernels are cached."""
    return str(numba.config.CACHE_DIR)


# -- MuJoCo's C API ---------------------------------------------------------------

_LIB = LIB

if COMPILED:
    import llvmlite.binding as _llvm

    _llvm.load_library_permanently(_LIB)
    _SIG = types.void(types.voidptr, types.voidptr)
    mj_step = types.ExternalFunction("mj_step", _SIG)
    mj_forward = types.ExternalFunction("mj_forward", _SIG)
    #: mj_forwardSkip(m, d, skipstage, skipsensor): mj_forward from a stage on
    mj_forward_skip = types.ExternalFunction(
        "mj_forwardSkip", types.void(types.voidptr, types.voidptr, types.int32, types.int32))
else:
    _cdll = ctypes.CDLL(_LIB)
    mj_step = _cdll.mj_step
    mj_forward = _cdll.mj_forward
    for _f in (mj_step, mj_forward):
        _f.argtypes = (ctypes.c_void_p, ctypes.c_void_p)
        _f.restype = None
    mj_forward_skip = _cdll.mj_forwardSkip
    mj_forward_skip.argtypes = (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int)
    mj_forward_skip.restype = None
#: mjtStage's mjSTAGE_VEL: mj_forwardSkip from it recomputes the actuation, the
#: accelerations and the constraint forces at the positions and velocities it holds.
MJ_STAGE_VEL = 2
