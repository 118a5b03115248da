"""Experiments written as their runs go (``experiment.run(exp, out=DIR)``, ``taga-mj
experiment``): the folder of an experiment whose runs went to disk chunk by chunk is
the one written from memory, bit for bit; the records held in memory are one chunk's,
whatever the duration; an interruption leaves no file; a run too large is refused
before anything is made."""

from __future__ import annotations

import errno
import functools
import json
import os
import signal
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from taga_mj import files
from taga_mj.analysis import run as stored_run
from taga_mj.entry import main
from taga_mj.errors import ConfigError
from taga_mj.files import NpzAppender
from taga_mj.sim import simulate as S
from taga_mj.studies import experiment as E

#: An experiment with one of each kind of thing the summary reads of a run: a push timed
#: by phase (the unperturbed run's strikes), a terrain (where the toe reaches it), a load
#: (a run in two parts, the seam's record once) and a measure (records read whole).
EVERYTHING = {"name": "everything", "duration": 3.0, "measure": "stop",
              "push": [{"segment": "hat", "impulse": [3.0, 0.0], "phase": 40.0,
                        "after": 0.5}],
              "terrain": {"kind": "step", "height": 0.005, "x0": 2.4},
              "load": [{"segment": "hat", "mass": 4.0, "t": 1.5}]}


def _files(d: Path) -> list[str]:
    return sorted(p.relative_to(d).as_posix() for p in d.rglob("*"))


def _same_folders(a: Path, b: Path) -> None:
    """The same files; every array name for name and bit for bit; every JSON equal but
    the wall times."""
    assert _files(a) == _files(b)
    for f in _files(a):
        if f.endswith(".npz"):
            with np.load(a / f) as x, np.load(b / f) as y:
                assert x.files == y.files, f
                for k in x.files:
                    assert (x[k].dtype, x[k].shape) == (y[k].dtype, y[k].shape), (f, k)
                    assert x[k].tobytes() == y[k].tobytes(), (f, k)
        elif f.endswith(".json"):
            ja, jb = (json.loads((d / f).read_text()) for d in (a, b))
            for j in (ja, jb):
                j.pop("wall_s", None), j.pop("realtime_factor", None)
            assert ja == jb, f


def test_an_experiment_written_as_it_goes_is_the_one_written_from_memory(tmp_path,
                                                                          monkeypatch):
    """Chunks of 12.5 ms (records and chunks interleave every way, and the load's seam
    falls inside one): the folder, its summary and its printed outcome are those of the
    same experiment run in memory and written whole."""
    exp = E.from_dict(EVERYTHING)
    monkeypatch.setattr(S, "CHUNK_S", 0.0125)
    streamed = E.run(exp, out=tmp_path / "stream")
    monkeypatch.setattr(S, "CHUNK_S", 1.0)
    whole = E.run(exp)
    written = E.write(whole, tmp_path / "memory")
    _same_folders(tmp_path / "stream", tmp_path / "memory")
    assert list(streamed.written) == [tmp_path / "stream" / p.relative_to(tmp_path / "memory")
                                      for p in written]
    assert json.dumps(streamed.summary, default=str) == json.dumps(whole.summary, default=str)
    p = streamed.summary["perturbed"]
    # the toe reaches the step (from 1.65 m) before the load and the push: the first
    assert 0.3 < p["first_perturbation_s"] < 1.5 and "standing" in streamed.summary["stop"]
    assert whole.perturbed.t[-1] == pytest.approx(3.0)     # the load split the run
    for res in (streamed.baseline, streamed.perturbed):    # no series held
        assert len(res.t) == 0 and res.q.shape == (0, 24)
    with pytest.raises(ValueError, match="written as they went"):
        E.write(streamed, tmp_path / "again")


def _peak(exp, **kw) -> int:
    tracemalloc.start()
    try:
        E.run(exp, **kw)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_the_memory_of_an_experiment_written_as_it_goes_does_not_grow_with_its_duration(
        tmp_path, monkeypatch):
    """Python's allocations at their peak (tracemalloc: every numpy array) of a pushed
    walk of 1 s and of 8 s: written as it goes, the same to within 17 bytes a record
    (the gait metrics' time, pelvis x and global state read back) and a margin, and
    every chunk handed to the writer one chunk's records at most; kept in memory, the
    8 s run holds 2 x 1400 records more (1,896 bytes each), which this measure sees.
    The records are read back 100 at a time (NpzAppender.read's block, 4096 records, 20
    s, otherwise: a bound that a longer run does not pass, but these two do)."""
    chunks = []
    real = stored_run.RunWriter.__call__
    monkeypatch.setattr(stored_run.RunWriter, "__call__",
                        lambda self, a: (chunks.append(len(a["t"])), real(self, a))[1])
    monkeypatch.setattr(NpzAppender, "read", functools.partialmethod(NpzAppender.read,
                                                                     block=100))
    copy = files.shutil.copyfileobj
    monkeypatch.setattr(files.shutil, "copyfileobj", lambda a, b, n=0: copy(a, b, 1 << 14))
    push = [{"segment": "hat", "impulse": [2.0, 0.0], "at": 0.5}]
    short, long = (E.from_dict({"name": "m", "duration": d, "push": push}) for d in (1.0, 8.0))
    E.run(short, out=tmp_path / "warm")                   # compiled, imported, cached
    streamed = [_peak(e, out=tmp_path / e.name / str(e.duration)) for e in (short, long)]
    assert max(chunks) <= S.CHUNK_S / 0.005 + 3
    kept = [_peak(e) for e in (short, long)]
    records = 2 * 1400 * (S.loop.N_COLS + 2 * 28) * 8       # one record: 1,896 bytes
    print(f"peak: written as it goes {streamed}, kept {kept}")
    assert streamed[1] - streamed[0] < 64 * 1024, streamed
    assert kept[1] - kept[0] > records, kept


@pytest.mark.slow
def test_the_peak_of_an_experiment_of_120_s_is_that_of_one_of_30_s(tmp_path):
    """As above, with the reads and copies at their own sizes (30 s is past both: 4096
    records read back at a time, 1 MiB copied): 4 x the duration, the same peak to within
    17 bytes a record of one run (18,000 records) and a margin; kept whole, it would be
    68 MB more (2 x 18,000 records of 1,896 bytes)."""
    push = [{"segment": "hat", "impulse": [2.0, 0.0], "at": 5.0}]
    runs = [E.from_dict({"name": "m", "duration": d, "push": push}) for d in (30.0, 120.0)]
    peaks = [_peak(e, out=tmp_path / str(e.duration)) for e in runs]
    assert peaks[1] - peaks[0] < 17 * 18000 + 256 * 1024, peaks


def test_an_interrupted_experiment_leaves_no_file(tmp_path, monkeypatch, capsys):
    """Ctrl-C (SIGINT) during the perturbed run: `taga-mj experiment` stops (exit 130)
    and leaves neither the unperturbed run, finished by then, nor any spool or hidden
    folder; an earlier experiment's files in the folder stay as they were."""
    f = tmp_path / "e.toml"               # 2.5 s: three chunks, Ctrl-C seen after the first
    f.write_text('name = "e"\nduration = 2.5\n[[push]]\nsegment = "hat"\n'
                 'impulse = [2.0, 0.0]\nat = 0.5\n')
    out = tmp_path / "out"
    assert main(["experiment", str(f), "--out", str(out)]) == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    real, target = stored_run.RunWriter.__call__, []

    def ctrl_c(self, arrays):
        if self.out == target[-1]:          # the perturbed run's chunks (in the main folder)
            os.kill(os.getpid(), signal.SIGINT)
        real(self, arrays)
    monkeypatch.setattr(stored_run.RunWriter, "__call__", ctrl_c)
    for where in (out, tmp_path / "fresh"):
        target.append(where)
        capsys.readouterr()
        assert main(["experiment", str(f), "--out", str(where)]) == 130
        assert "interrupted at t = " in capsys.readouterr().err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert _files(out) == sorted(p.relative_to(out).as_posix() for p in out.rglob("*")
                                 if not p.name.startswith("."))
    assert not (tmp_path / "fresh").exists()


def test_an_experiment_whose_summary_cannot_be_written_leaves_neither_run(tmp_path,
                                                                          monkeypatch, capsys):
    """The disk full at the last file, experiment.json, after both runs are written: one
    line naming it (exit 2), and neither run's files appear, nor the folder."""
    f = tmp_path / "e.toml"
    f.write_text('name = "e"\nduration = 1.0\n[[push]]\nsegment = "hat"\n'
                 'impulse = [2.0, 0.0]\nat = 0.5\n')
    real = files.json.dump

    def full(obj, fh, **kw):
        if ".experiment.json." in fh.name:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(obj, fh, **kw)
    monkeypatch.setattr(files.json, "dump", full)
    out = tmp_path / "out"
    assert main(["experiment", str(f), "--out", str(out)]) == 2
    line = capsys.readouterr().err.strip().splitlines()[-1]
    assert line == (f"taga-mj: error: {out / 'experiment.json'}: cannot be written "
                    f"({os.strerror(errno.ENOSPC)})")
    assert not out.exists()


def test_an_experiment_too_large_is_refused_before_anything_is_made(tmp_path, capsys,
                                                                   monkeypatch):
    """Its runs' records, written as they go, do not fit on the disk: refused naming the
    experiment and the sizes (exit 2), no folder made. In memory only where a measure
    reads the records whole."""
    f = tmp_path / "long.toml"
    f.write_text('name = "long"\nduration = 1e9\n[[push]]\nsegment = "hat"\n'
                 'impulse = [2.0, 0.0]\nat = 0.5\n')
    out = tmp_path / "a" / "b"
    assert main(["experiment", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("taga-mj: error: experiment long (2 runs of 1e+09 s): duration "
                          "2e+09 s: writing its trajectory takes up to"), err
    assert not (tmp_path / "a").exists()
    real = S.shutil.disk_usage
    monkeypatch.setattr(S.shutil, "disk_usage", lambda p: real(p)._replace(free=2**62))
    exp = E.load(str(f))
    E.check_size(exp, tmp_path, 28, 0.005)                # no measure: the disk only
    with pytest.raises(ConfigError, match=r"duration 1e\+09 s: its records take .* half of "
                                          r"this machine's .* a shorter duration"):
        E.check_size(E.from_dict({"name": "s", "duration": 1e9, "measure": "stop",
                                  "u0": {"course": [[0.0, 6.0], [1.0, 0.0]]}}),
                     tmp_path, 28, 0.005)
