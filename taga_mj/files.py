"""Writing results: atomically (a temporary name in the same folder, then a
rename), so that a crash never leaves half a file, with the usual file mode; a set of
files whole or not at all (:func:`staged`); an ``.npz`` whose arrays grow as a run goes,
in flat memory (:class:`NpzAppender`). A full disk or a folder that cannot be written is
a :class:`~taga_mj.errors.ConfigError` naming the file and the cause."""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import tempfile
import zipfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

import numpy as np

from .errors import ConfigError

#: The causes of a failed write that are the machine's, not the program's: a full disk or
#: quota, a file too large for the file system, a read-only or forbidden folder.
WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EACCES,
                          errno.EPERM})


@contextmanager
def _writing(path: str | os.PathLike) -> Iterator[None]:
    """An OSError of :data:`WRITE_ERRNOS` in the block is a ConfigError naming ``path`` and
    the cause (one line, exit status 2 on the command line)."""
    try:
        yield
    except OSError as e:
        if e.errno not in WRITE_ERRNOS:
            raise
        raise ConfigError(f"{path}: cannot be written ({e.strerror})") from None


def existing_ancestor(path: str | os.PathLike) -> Path:
    """``path`` itself or its nearest ancestor that exists (where it would be made)."""
    p = Path(path)
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def writable_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """``path`` as a folder results can be written to, created if missing; otherwise a
    :class:`~taga_mj.errors.ConfigError` naming the path and the problem (an existing
    file, a parent that is a file, a folder that cannot be created or written)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{what} {p}: is an existing file, not a folder")
    parent = existing_ancestor(p)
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
    with _writing(path):
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
        os.close(fd)
        try:
            write(tmp)
            _usual_mode(tmp)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise


def _usual_mode(path: str | os.PathLike, mode: int = 0o666) -> None:
    """Give ``path`` ``mode`` less the umask (mkstemp and mkdtemp make 0600 and 0700)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, mode & ~umask)


@contextmanager
def staged(folder: str | os.PathLike) -> Iterator[Path]:
    """A hidden folder inside ``folder`` to write a set of files into (a run's
    trajectory, state and metrics): when the block ends normally its files are renamed
    into ``folder``, replacing older ones (renames take no space, so a full disk stops
    the block before any file is replaced); when it ends by an exception the hidden
    folder is removed. The set is written whole or not at all."""
    folder = Path(folder)
    with _writing(folder):
        folder.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".staged-", dir=folder))
    try:
        yield tmp
        for f in sorted(tmp.iterdir()):
            os.replace(f, folder / f.name)
    except ConfigError as e:            # a write refused: name the file, not the hidden folder
        raise ConfigError(str(e).replace(str(tmp), str(folder))) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@contextmanager
def output_dir(path: str | os.PathLike, what: str = "--out") -> Iterator[Path]:
    """:func:`writable_dir` for the duration of a block; the folders it had to create are
    removed again when the block ends by an exception and leaves them empty (nothing is
    left of a run that failed)."""
    made, p, top = [], Path(path), existing_ancestor(path)
    while p != top:
        made.append(p)
        p = p.parent
    out = writable_dir(path, what)
    try:
        yield out
    except BaseException:
        for d in made:                       # the deepest first
            try:
                d.rmdir()
            except OSError:
                break
        raise


class NpzAppender:
    """An ``.npz`` written as its arrays grow, in memory that does not grow with them (a
    run's records, chunk by chunk): :meth:`append` adds rows (along axis 0) to each named
    array, written raw to a hidden spool folder beside ``path``; :meth:`close` writes the
    ``.npz`` from the spool as ``np.savez_compressed`` writes the whole arrays (each member
    a deflated ``.npy`` with the same header and bytes, streamed: ``np.load`` reads back
    every bit), with whole arrays ``extra`` after them, through a temporary name and a
    rename (:func:`atomic_write`), and removes the spool. Leaving a ``with`` block by an
    exception (or :meth:`abort`) removes all of it. The disk holds the raw records while
    the run goes and, at the close, their compressed copy as well."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._spool: Path | None = None
        self._arrays: dict[str, list] = {}    # name -> [dtype, row shape, rows, file]

    def __enter__(self) -> NpzAppender:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is not None:
            self.abort()

    def append(self, arrays: Mapping[str, np.ndarray]) -> None:
        """Add the rows of each of ``arrays`` (the same names, dtypes and row shapes at
        every call)."""
        if self._arrays and set(arrays) != set(self._arrays):
            raise ValueError(f"{self.path}: appended {sorted(arrays)}, not the arrays "
                             f"{sorted(self._arrays)}")
        with _writing(self.path):
            if self._spool is None:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._spool = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.",
                                                    suffix=".spool", dir=self.path.parent))
            for name, a in arrays.items():
                a = np.ascontiguousarray(a)
                if name not in self._arrays:
                    fh = open(self._spool / f"{len(self._arrays)}.raw", "wb")
                    self._arrays[name] = [a.dtype, a.shape[1:], 0, fh]
                entry = self._arrays[name]
                if a.dtype != entry[0] or a.shape[1:] != entry[1]:
                    raise ValueError(f"{self.path}: {name} of {a.dtype} rows {a.shape[1:]} "
                                     f"appended to {entry[0]} rows {entry[1]}")
                entry[3].write(a.tobytes())
                entry[2] += a.shape[0]

    def __contains__(self, name: str) -> bool:
        return name in self._arrays

    def read(self, name: str, pick: Callable[[np.ndarray], np.ndarray] | None = None,
             block: int = 4096) -> np.ndarray:
        """The rows appended to ``name`` so far, read back from the spool ``block`` rows
        at a time, each block reduced by ``pick`` (e.g. one column of it), into one array
        (memory for the result only)."""
        dtype, row, n, fh = self._arrays[name]
        with _writing(self.path):
            fh.flush()
        out = None
        with open(fh.name, "rb") as raw:
            for i in range(0, max(n, 1), block):
                k = min(block, n - i)
                part = np.fromfile(raw, dtype, count=k * math.prod(row)).reshape(k, *row)
                part = part if pick is None else pick(part)
                if out is None:
                    out = np.empty((n, *part.shape[1:]), part.dtype)
                out[i:i + k] = part
        return out

    def close(self, extra: Mapping[str, np.ndarray] | None = None) -> None:
        """Write the ``.npz``: the appended arrays, then ``extra``; remove the spool."""
        def write(tmp):
            with zipfile.ZipFile(tmp, mode="w", compression=zipfile.ZIP_DEFLATED,
                                 allowZip64=True) as zf:
                for name, (dtype, row, n, fh) in self._arrays.items():
                    header = {"descr": np.lib.format.dtype_to_descr(dtype),
                              "fortran_order": False, "shape": (n, *row)}
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as member, \
                            open(fh.name, "rb") as raw:
                        np.lib.format.write_array_header_1_0(member, header)
                        shutil.copyfileobj(raw, member, 1 << 20)
                for name, a in (extra or {}).items():
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as member:
                        np.lib.format.write_array(member, np.asanyarray(a))
        try:
            with _writing(self.path):
                for entry in self._arrays.values():
                    entry[3].close()
            atomic_write(self.path, write, suffix=".npz")
        finally:
            self.abort()

    def abort(self) -> None:
        """Remove the spool (the ``.npz`` is not written)."""
        for entry in self._arrays.values():
            try:
                entry[3].close()
            except OSError:
                pass
        if self._spool is not None:
            shutil.rmtree(self._spool, ignore_errors=True)
            self._spool = None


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
