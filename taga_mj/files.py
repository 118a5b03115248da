"""Writing results: atomically (a temporary name in the same folder, then a
rename), so that a crash never leaves half a file, with the usual file mode."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .errors import ConfigError


def writable_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """``path`` as a folder results can be written to, created if missing; otherwise a
    :class:`~taga_mj.errors.ConfigError` naming the path and the problem (an existing
    file, a parent that is a file, a folder that cannot be created or written)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{what} {p}: is an existing file, not a folder")
    parent = p
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise ConfigError(f"{what} {p}: {parent} is a file, not a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"{what} {p}: cannot create the folder ({e.strerror})") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise ConfigError(f"{what} {p}: the folder is not writable")
    return p


def writable_file(path: str | os.PathLike, what: str = "--out") -> Path:
    """``path`` as a file that can be written (its folder created if missing); a
    ConfigError naming it otherwise (an existing folder, a parent that is a file...)."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{what} {p}: is a folder, give a file name")
    writable_dir(p.parent if str(p.parent) else ".", what=f"{what} {p}: folder")
    return p


def atomic_write(path: str | os.PathLike, write: Callable[[str], None], suffix: str = "") -> None:
    """Write a file through a temporary name in the same folder and rename it into
    place, so that a crash never leaves half a result."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)       # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save_npz(path: str | os.PathLike, arrays: dict[str, Any]) -> None:
    atomic_write(path, lambda tmp: np.savez_compressed(tmp, **arrays), suffix=".npz")


def save_json(path: str | os.PathLike, obj: Any) -> None:
    def w(tmp):
        with open(tmp, "w") as fh:
            json.dump(obj, fh, indent=2, sort_keys=False, default=_json_default)
            fh.write("\n")
    atomic_write(path, w)


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def plain_json(obj: Any) -> Any:
    """``obj`` as it reads back from :func:`save_json` (numpy scalars and arrays as
    Python numbers and lists, tuples as lists): for comparing with a file's record."""
    return json.loads(json.dumps(obj, default=_json_default))


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    atomic_write(path, lambda tmp: Path(tmp).write_text(text), suffix=Path(path).suffix)


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    atomic_write(path, lambda tmp: Path(tmp).write_bytes(data), suffix=Path(path).suffix)


def write_analysis(out: str | os.PathLike, name: str, result: Any, md: str) -> None:
    """An analysis' outputs (``taga-mj experiment NAME``): OUT/NAME.json holding ``result``
    and OUT/NAME.md holding the table ``md``; prints the table, then the files written
    with the run's wall time (``result["wall_s"]``)."""
    out = Path(out)
    save_json(out / f"{name}.json", result)
    write_text(out / f"{name}.md", md + "\n")
    print(md)
    print(f"wrote {out / (name + '.json')}, {out / (name + '.md')} ({result['wall_s']:.0f} s)")
