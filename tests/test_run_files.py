"""A run folder written as the run goes (flat memory), bit for bit the one written from
memory; and the refusals of what a user can get wrong around run folders: damaged
folders, a full disk, a folder that cannot be written, an unwritable kernel cache. Each
refusal is one line on stderr with exit status 2, and creates nothing."""

from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from taga_mj import files
from taga_mj.analysis.run import load_run, write_run
from taga_mj.config.load import load_config
from taga_mj.entry import main
from taga_mj.files import NpzAppender
from taga_mj.model.neural.controller import NeuralController
from taga_mj.model.torques import ZeroTorques
from taga_mj.sim import simulate as S
from taga_mj.sim.engines.factory import Scheme


def _same_files(a: Path, b: Path, names=("trajectory.npz", "state.npz")) -> None:
    """The arrays of two run folders, name for name and bit for bit, and their metrics
    but for the wall time."""
    for name in names:
        with np.load(a / name) as x, np.load(b / name) as y:
            assert x.files == y.files, name
            for k in x.files:
                assert (x[k].dtype, x[k].shape) == (y[k].dtype, y[k].shape), (name, k)
                assert x[k].tobytes() == y[k].tobytes(), (name, k)
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    for m in (ma, mb):
        del m["wall_s"], m["realtime_factor"]
    assert ma == mb


def test_npz_appender_writes_what_savez_compressed_writes(tmp_path):
    """Rows appended in pieces (of every dtype and row shape a run has, some pieces
    empty) read back as the whole arrays saved at once, bit for bit, with the whole
    arrays added at the close after them; the spool is gone."""
    rng = np.random.default_rng(3)
    whole = {"t": rng.normal(size=50), "F_g": rng.normal(size=(50, 4, 2)),
             "flag": rng.random(50) > 0.5, "n": rng.integers(-9, 9, (50, 3))}
    whole["t"][7] = -0.0
    extra = {"contact_events": rng.normal(size=(6, 3)), "final_t": np.array(2.5)}
    with NpzAppender(tmp_path / "a.npz") as app:
        for lo, hi in ((0, 0), (0, 17), (17, 17), (17, 49), (49, 50)):
            app.append({k: v[lo:hi] for k, v in whole.items()})
        assert app.read("F_g", lambda f: f[:, 2, 1], block=7).tobytes() == \
            whole["F_g"][:, 2, 1].tobytes()
        app.close(extra)
    np.savez_compressed(tmp_path / "b.npz", **whole, **extra)
    _arrays_equal(tmp_path / "a.npz", tmp_path / "b.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz", "b.npz"]
    app = NpzAppender(tmp_path / "c.npz")
    app.append({"t": np.zeros(2)})
    for wrong in ({"t": np.zeros((2, 2))}, {"t": np.zeros(2, dtype=int)}, {"u": np.zeros(2)}):
        with pytest.raises(ValueError, match="appended"):
            app.append(wrong)
    app.abort()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz", "b.npz"]


def _arrays_equal(a, b):
    with np.load(a) as x, np.load(b) as y:
        assert x.files == y.files
        for k in x.files:
            assert (x[k].dtype, x[k].shape, x[k].tobytes()) == (y[k].dtype, y[k].shape,
                                                                 y[k].tobytes()), k


@pytest.mark.parametrize("config, duration, controller", [
    ("default", 2.0, "neural"),          # walking: ends at a record time, final state recorded
    ("paper", 1.5, "neural"),            # falls at 1.23 s: the fall's record ends it
    ("default", 0.3013, "passive"),      # no controller arrays; ends between two records
])
def test_a_walk_written_as_it_goes_is_the_run_written_from_memory(tmp_path, monkeypatch,
                                                                  config, duration,
                                                                  controller):
    """`taga-mj walk` appends each chunk's records to disk (here chunks of 12.5 ms, not
    a whole number of 5 ms records, so that records and chunks interleave every way):
    its trajectory.npz, state.npz and metrics.json are those of the same run simulated
    in memory and written by write_run, every array to the bit."""
    monkeypatch.setattr(S, "CHUNK_S", 0.0125)
    out = tmp_path / "walk"
    assert main(["walk", "--config", config, "--duration", str(duration), "--controller",
                 controller, "--out", str(out)]) == 0
    monkeypatch.setattr(S, "CHUNK_S", 1.0)
    cfg = load_config(config)
    ctl = NeuralController(cfg) if controller == "neural" else ZeroTorques()
    res = S.simulate(Scheme().make_engine(cfg), ctl, duration, record_dt=cfg.sim.record_dt)
    write_run(tmp_path / "memory", res, cfg, mode="coupled", integrator="rk4",
              contact="paper", controller=controller)
    _same_files(out, tmp_path / "memory")
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "state.npz",
                                                    "trajectory.npz"]


def test_the_records_of_a_run_given_to_a_sink_are_those_kept_in_memory(default_cfg):
    """simulate(sink=...) hands over each chunk's records and keeps none; joined they are
    the records of the run kept whole."""
    eng, parts = Scheme().make_engine(default_cfg), []
    whole = S.simulate(eng, NeuralController(default_cfg), 0.5)
    streamed = S.simulate(eng, NeuralController(default_cfg), 0.5, sink=parts.append,
                          progress=lambda s: None, progress_every=0.1)
    assert len(parts) > 1 and len(streamed.t) == 0 and streamed.q.shape == (0, 24)
    for k, v in whole.arrays().items():
        got = (np.concatenate([p[k] for p in parts]) if k in parts[0]
               else streamed.arrays(series=False)[k])
        assert got.tobytes() == v.tobytes(), k


def _refused(capsys, argv, *, made=()) -> str:
    """Run ``taga-mj argv``: exit status 2, one line on stderr (after any progress lines
    of a run that had started) naming the cause, no traceback, none of ``made``
    created; returns the line."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    line = err.strip().splitlines()[-1]
    assert line.startswith("taga-mj"), err
    for p in made:
        assert not Path(p).exists(), p
    return line


def test_a_walk_that_would_not_fit_on_the_disk_is_refused_before_it_runs(tmp_path, capsys,
                                                                        monkeypatch):
    """The free space of the output folder's file system is read (shutil.disk_usage) and
    a walk whose records would not fit is refused, naming both sizes."""
    out = tmp_path / "a" / "b"
    line = _refused(capsys, ["walk", "--duration", "1e9", "--out", str(out)], made=[out.parent])
    assert "--duration 1e+09 s: writing its trajectory takes up to" in line and "TiB" in line
    real = shutil.disk_usage
    monkeypatch.setattr(S.shutil, "disk_usage",
                        lambda p: real(p)._replace(free=3 * 2**20))       # 3 MiB free
    line = _refused(capsys, ["walk", "--duration", "60", "--out", str(out)], made=[out.parent])
    need = 2 * S.record_bytes(60.0, 0.005, 28)
    assert f"takes up to {need / 2**20:,.1f} MiB of disk" in line
    assert f"more than the 3.0 MiB free on {tmp_path}" in line
    assert main(["walk", "--duration", "0.05", "--out", str(out)]) == 0     # 0.05 s fits
    for bad in ("inf", "nan", "-1"):
        assert "--duration" in _refused(capsys, ["walk", "--duration", bad, "--out",
                                                 str(tmp_path / "x")], made=[tmp_path / "x"])


class _FullDisk:
    """``open`` for taga_mj.files whose files, opened for writing, take ``room`` bytes in
    all and then fail as a full disk does (OSError ENOSPC), or with ``code``."""

    def __init__(self, room: int, code: int = errno.ENOSPC):
        self.room, self.code = room, code

    def __call__(self, path, mode="r", *args, **kw):
        fh = open(path, mode, *args, **kw)
        if "w" not in mode:
            return fh
        disk = self

        class Full:
            name = fh.name

            def write(self, b):
                disk.room -= len(b)
                if disk.room < 0:
                    raise OSError(disk.code, os.strerror(disk.code), str(path))
                return fh.write(b)

            def __getattr__(self, k):
                return getattr(fh, k)

            def __enter__(self):
                return self

            def __exit__(self, *exc):
                fh.close()

        return Full()


@pytest.mark.parametrize("where", ["records", "trajectory.npz", "metrics.json"])
def test_a_full_disk_while_a_walk_writes_leaves_nothing(tmp_path, capsys, monkeypatch, where):
    """The disk fills while the records are written as the run goes, while trajectory.npz
    is compressed at the end, or while metrics.json is written: one line naming the file
    and the cause, exit 2; a new output folder is gone again, an old run in an existing
    one is left as it was, and no temporary file stays."""
    old = tmp_path / "old"
    assert main(["walk", "--duration", "0.2", "--out", str(old)]) == 0
    before = {p.name: p.read_bytes() for p in old.iterdir()}
    if where == "records":
        monkeypatch.setattr(files, "open", _FullDisk(200_000), raising=False)
        cause = "trajectory.npz"
    elif where == "trajectory.npz":
        def full(src, dst, length=0):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        monkeypatch.setattr(files.shutil, "copyfileobj", full)
        cause = "trajectory.npz"
    else:
        def full(obj, fh, **kw):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        monkeypatch.setattr(files.json, "dump", full)
        cause = "metrics.json"
    new = tmp_path / "new" / "walk"
    for out in (new, old):
        line = _refused(capsys, ["walk", "--duration", "1", "--out", str(out)],
                        made=[tmp_path / "new"])
        assert line == (f"taga-mj: error: {out / cause}: cannot be written (No space left "
                        "on device)"), line
    assert {p.name: p.read_bytes() for p in old.iterdir()} == before     # no hidden files


def test_an_output_folder_that_cannot_be_written_is_refused(tmp_path, capsys, monkeypatch):
    """A read-only --out folder is refused before the run (os.access; as root, which may
    write anywhere, the check is made to answer as for a user); a write the file system
    forbids all the same (EACCES, EROFS) is one line naming the file."""
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    real = os.access
    monkeypatch.setattr(files.os, "access",
                        lambda p, mode, **kw: False if Path(p) == ro else real(p, mode, **kw))
    line = _refused(capsys, ["walk", "--duration", "0.1", "--out", str(ro)])
    assert line == f"taga-mj: error: --out {ro}: the folder is not writable"
    assert list(ro.iterdir()) == []
    monkeypatch.setattr(files.os, "access", real)
    ro.chmod(0o755)
    for code, why in ((errno.EACCES, "Permission denied"), (errno.EROFS, "Read-only file system")):
        monkeypatch.setattr(files, "open", _FullDisk(0, code), raising=False)
        line = _refused(capsys, ["walk", "--duration", "0.1", "--out", str(ro / "w")],
                        made=[ro / "w"])
        assert line == f"taga-mj: error: {ro / 'w' / 'trajectory.npz'}: cannot be written ({why})"
    assert list(ro.iterdir()) == []


@pytest.fixture(scope="module")
def good_run(tmp_path_factory) -> Path:
    """A 3 s walk's run folder (two gait cycles: report and figures read it)."""
    out = tmp_path_factory.mktemp("good") / "run"
    assert main(["walk", "--duration", "3", "--out", str(out)]) == 0
    return out


def _truncate(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _flip(p: Path) -> None:
    b = bytearray(p.read_bytes())
    b[len(b) // 3] ^= 0xFF
    p.write_bytes(bytes(b))


def _folder(p: Path) -> None:
    p.unlink()
    p.mkdir()


def _metrics(**change):
    """Change keys of metrics.json (None: remove the key)."""
    def f(p: Path) -> None:
        m = json.loads(p.read_text())
        m.update(change)
        p.write_text(json.dumps({k: v for k, v in m.items() if v is not None}))
    return f


def _arrays(fn):
    def f(p: Path) -> None:
        with np.load(p) as z:
            a = {k: z[k] for k in z.files}
        fn(a)
        np.savez_compressed(p, **a)
    return f


#: Damaged run folders: (file, damage, what the refusal names).
DAMAGES = {
    "trajectory truncated": ("trajectory.npz", _truncate, "not a readable .npz file"),
    "trajectory bit flipped": ("trajectory.npz", _flip, "not a readable .npz file"),
    "trajectory empty": ("trajectory.npz", lambda p: p.write_bytes(b""), "not a readable"),
    "trajectory missing": ("trajectory.npz", Path.unlink, "has no trajectory.npz"),
    "trajectory a folder": ("trajectory.npz", _folder, "has no trajectory.npz"),
    "trajectory without u": ("trajectory.npz", _arrays(lambda a: a.pop("u")), "(no u;"),
    "trajectory of uneven arrays": ("trajectory.npz", _arrays(lambda a: a.update(qd=a["qd"][:-3])),
                                    "qd has shape"),
    "trajectory with q of 5 columns": ("trajectory.npz",
                                       _arrays(lambda a: a.update(q=a["q"][:, :5])), "q has shape"),
    "trajectory not finite": ("trajectory.npz", _arrays(lambda a: a["q"].fill(np.nan)),
                              "q holds values that are not finite"),
    "trajectory of objects": ("trajectory.npz",
                              _arrays(lambda a: a.update(t=np.array([None] * 3))),
                              "not a readable .npz file"),
    "metrics not JSON": ("metrics.json", lambda p: p.write_text('{"status": '), "not valid JSON"),
    "metrics not text": ("metrics.json", lambda p: p.write_bytes(b"\xff\xfe\x00"), "not valid JSON"),
    "metrics a list": ("metrics.json", lambda p: p.write_text("[1, 2]"), "not a taga-mj metrics"),
    "metrics missing": ("metrics.json", Path.unlink, "has no metrics.json"),
    "metrics without config": ("metrics.json", _metrics(config=None), "has no 'config'"),
    "metrics config a list": ("metrics.json", _metrics(config=[1]), "config is [1]"),
    "metrics config value": ("metrics.json", lambda p: p.write_text(p.read_text().replace(
        '"m_H": ', '"m_H": "heavy", "x": ')), "body.m_H: expected a number"),
    "metrics period text": ("metrics.json", _metrics(cycle_period_s="x"),
                            "cycle_period_s is 'x', not a finite number > 0"),
    "metrics speed NaN": ("metrics.json", lambda p: p.write_text(p.read_text().replace(
        '"speed_mps": ', '"speed_mps": NaN, "x": ')), "speed_mps is nan"),
    "metrics engine unknown": ("metrics.json", _metrics(engine="banana"), "unknown engine 'banana'"),
    "metrics engine a number": ("metrics.json", _metrics(engine=5), "engine is 5, not a text"),
    "state truncated": ("state.npz", _truncate, "is not a taga-mj state file"),
    "state a folder": ("state.npz", _folder, "state.npz is a folder"),
}
#: The commands that read a run folder, and the files each reads (render: no state).
READERS = {"report": ("trajectory.npz", "metrics.json", "state.npz"),
           "figures": ("trajectory.npz", "metrics.json", "state.npz"),
           "render": ("trajectory.npz", "metrics.json"),
           "resume": ("state.npz",)}


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_damaged_run_folder_is_refused_in_one_line(good_run, tmp_path, capsys, damage):
    """Each command that reads a run folder refuses a damaged one (truncated, corrupt,
    missing, foreign or mistyped files) with one line naming the file and what is wrong,
    exit 2, and creates nothing: no output, nothing in the run folder."""
    name, damage_it, says = DAMAGES[damage]
    run = tmp_path / "run"
    shutil.copytree(good_run, run)
    for f in ("report.md", "report.html", "fine_cycles.npz", "figures"):
        shutil.rmtree(run / f, ignore_errors=True) if (run / f).is_dir() else (run / f).unlink(
            missing_ok=True)
    damage_it(run / name)
    listing = sorted(p.name for p in run.iterdir())
    new = tmp_path / "new"
    argv = {"report": ["report", "--run", str(run)],
            "figures": ["figures", "--run", str(run), "--out", str(new / "f")],
            "render": ["render", "--run", str(run), "--out", str(new / "v.mp4")],
            "resume": ["walk", "--resume", str(run / "state.npz"), "--duration", "0.1",
                       "--out", str(new / "w")]}
    for command, reads in READERS.items():
        if name not in reads or command == "render" and damage == "metrics engine unknown":
            continue                             # render builds no engine
        line = _refused(capsys, argv[command], made=[new])
        assert says in line, (command, line)
        assert sorted(p.name for p in run.iterdir()) == listing, command


def test_report_of_a_walk_without_a_gait_cycle_is_refused(tmp_path, capsys):
    """A valid run too short for a gait cycle: the report and figures say so in one line."""
    run = tmp_path / "short"
    assert main(["walk", "--duration", "0.5", "--out", str(run)]) == 0
    for argv in (["report", "--run", str(run)], ["figures", "--run", str(run)]):
        assert "no complete gait cycle in the run" in _refused(capsys, argv,
                                                               made=[run / "figures"])


def test_not_a_run_folder(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("x")
    for argv in (["report", "--run", str(tmp_path)], ["render", "--run", str(tmp_path), "--out",
                                                      str(tmp_path / "v" / "v.mp4")],
                 ["walk", "--resume", str(tmp_path), "--out", str(tmp_path / "w")]):
        line = _refused(capsys, argv, made=[tmp_path / "v", tmp_path / "w"])
        assert str(tmp_path) in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_an_unwritable_kernel_cache_falls_back_to_a_temporary_folder(tmp_path):
    """A cache folder that cannot be made or written (XDG_CACHE_HOME, or HOME without
    it, below a file: as a read-only home for any user, root included): the kernels are
    cached under the system's temporary folder instead, and commands run without a
    word about it."""
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    src = str(Path(__file__).resolve().parents[1])
    for env in ({"XDG_CACHE_HOME": str(blocker / "cache")},
                {"HOME": str(blocker), "XDG_CACHE_HOME": ""}):
        env = {**os.environ, "PYTHONPATH": src, **env}
        env.pop("NUMBA_CACHE_DIR", None)
        got = subprocess.run([sys.executable, "-c", "import sys; from taga_mj.entry import main; "
                              "rc = main(['config', '--json']); import taga_mj.jit as j; "
                              "print(j.cache_dir()); sys.exit(rc)"], env=env,
                             capture_output=True, text=True)
        assert got.returncode == 0 and got.stderr == "", got.stderr
        config, cache = got.stdout.rsplit("\n", 2)[:2]
        assert json.loads(config)["name"] == "default"
        assert Path(cache).parent == Path(tempfile.gettempdir(), "taga-mj-numba")


def test_load_run_reads_a_streamed_run(good_run):
    run = load_run(good_run)
    with np.load(good_run / "state.npz") as st:
        assert run.t[-1] == float(st["t"])       # the trajectory ends at the state
