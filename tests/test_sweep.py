"""Sweeps: points from a spec (deterministic, validated), the same results in this
process, a local pool and a Dask cluster, failures recorded, resume after kill -9,
Ctrl-C, and one short walk of the model's task."""

from __future__ import annotations

import csv
import json
import math
import os
import pickle
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from taga_mj.studies import sweep as S
from taga_mj.sim.engines.factory import Scheme
from taga_mj.studies.pool import Workers
from taga_mj.studies.progress import progress_line
from taga_mj.errors import ConfigError
from taga_mj.config.load import load_config

HERE = Path(__file__).resolve().parent
GRID = {"grid": {"oscillator.u0": [5.5, 6.0, 6.5], "sensory": {"q6": [2.5, 2.7]}}}


# -- tiny tasks (module level: they travel to pool and cluster workers) ----------------

def poly(point):
    """Deterministic from the point, with a nested dict and a list in the result."""
    u0, q6 = point.params["oscillator.u0"], point.params["sensory.q6"]
    time.sleep(0.02)
    return {"y": u0 * q6 + u0 ** 2, "parts": {"u0": u0, "q6": q6}, "trace": [u0, q6]}


def fail_at_6(point):
    if point.params["oscillator.u0"] == 6.0:
        raise ValueError(f"no gait at u0 = {point.params['oscillator.u0']}")
    return poly(point)


@dataclass(frozen=True)
class FailUntil:
    """fail_at_6 until the file ``fixed`` exists (the bug fixed between two resumes)."""

    fixed: str

    def __call__(self, point):
        return poly(point) if Path(self.fixed).exists() else fail_at_6(point)


def die_at_6(point):
    if point.params["oscillator.u0"] == 6.0:
        os._exit(3)
    return poly(point)


@dataclass(frozen=True)
class SleepTask:
    """Sleeps, then leaves a marker ``<id>.<pid>.<ns>`` in ``markers``: who ran what."""

    sleep: float
    markers: str

    def __call__(self, point):
        time.sleep(self.sleep)
        Path(self.markers, f"{point.id}.{os.getpid()}.{time.monotonic_ns()}").touch()
        return {"u0": point.params["oscillator.u0"]}


def _same(rec):
    return {k: rec[k] for k in ("id", "index", "params", "status", "result")}


def _runs(out):
    return {p.stem: json.loads(p.read_text()) for p in sorted((out / "runs").glob("run-*.json"))}


def _csv_ids(out):
    with open(out / "summary.csv") as fh:
        return [row["id"] for row in csv.DictReader(fh)]


# -- points ------------------------------------------------------------------------------

def test_grid_points_are_the_product_in_order_with_stable_ids():
    sw = S.Sweep.from_spec(GRID)
    assert [p.id for p in sw.points] == [f"run-{i:04d}" for i in range(6)]
    assert [tuple(p.params.values()) for p in sw.points] == [
        (5.5, 2.5), (5.5, 2.7), (6.0, 2.5), (6.0, 2.7), (6.5, 2.5), (6.5, 2.7)]
    assert list(sw.points[0].params) == ["oscillator.u0", "sensory.q6"]
    assert S.Sweep.from_spec(GRID) == sw


def test_random_points_are_seeded_in_range_and_log_uniform_where_asked():
    spec = {"random": {"n": 400, "seed": 7, "log": ["impedance.pi1"],
                       "ranges": {"sensory.q6": [2.0, 3.5], "impedance.pi1": [10.0, 1000.0]}}}
    sw = S.Sweep.from_spec(spec)
    q6 = np.array([p.params["sensory.q6"] for p in sw.points])
    pi1 = np.array([p.params["impedance.pi1"] for p in sw.points])
    assert q6.min() >= 2.0 and q6.max() < 3.5 and pi1.min() >= 10.0 and pi1.max() < 1000.0
    # uniform in q6: half below the middle; log-uniform in pi1: half below 100, the
    # geometric middle (uniform sampling would put 9 % there)
    assert abs(np.mean(q6 < 2.75) - 0.5) < 0.08
    assert abs(np.mean(pi1 < 100.0) - 0.5) < 0.08
    assert S.Sweep.from_spec(spec) == sw
    fewer = S.Sweep.from_spec({"random": {**spec["random"], "n": 10}})
    assert fewer.points == sw.points[:10]
    other = S.Sweep.from_spec({"random": {**spec["random"], "seed": 8}})
    assert other.points[0].params != sw.points[0].params


@pytest.mark.parametrize("spec, named", [
    ({"grid": {"sensory.q66": [1.0]}}, "sensory.q66"),
    ({"grid": {"body.m_H": [38.0, -3.0]}}, "body.m_H"),
    ({"grid": {"ground.terrain": ["flat", "hilly"]}}, "ground.terrain"),
    ({"grid": {"sensory.q6": 2.7}}, "sensory.q6"),
    ({"grid": {"u0": [6.0]}}, "u0"),
    ({"random": {"n": 3, "seed": 0, "ranges": {"sensory.q6": [3.0, 2.0]}}}, "sensory.q6"),
    ({"random": {"n": 3, "seed": 0, "ranges": {"passive.k1": [-1.0, 5.0]}}}, "passive.k1"),
    ({"random": {"n": 3, "seed": 0, "ranges": {"sensory.q7": [0.0, 1.0]},
                 "log": ["sensory.q7"]}}, "sensory.q7"),
    ({"random": {"n": 3, "ranges": {"sensory.q6": [2.0, 3.0]}}}, "seed"),
    ({"random": {"n": 3, "seed": 0, "sed": 1, "ranges": {"sensory.q6": [2.0, 3.0]}}}, "sed"),
    ({"grid": {"sensory.q6": [2.7]}, "random": {}}, "exactly one"),
])
def test_a_bad_spec_is_refused_naming_the_key_before_anything_is_written(tmp_path, spec, named):
    with pytest.raises(ConfigError, match=named):
        S.run_sweep(poly, spec, tmp_path / "out", jobs=1, progress=False)
    assert not (tmp_path / "out").exists()


# -- where the runs go ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def in_process(tmp_path_factory):
    out = tmp_path_factory.mktemp("jobs1")
    S.run_sweep(poly, GRID, out, jobs=1, progress=False)
    return _runs(out)


def test_in_process_runs_write_one_file_per_point(in_process):
    assert list(in_process) == [p.id for p in S.Sweep.from_spec(GRID).points]
    rec = in_process["run-0003"]
    assert rec["status"] == "ok" and rec["params"] == {"oscillator.u0": 6.0, "sensory.q6": 2.7}
    assert rec["result"]["y"] == 6.0 * 2.7 + 36.0
    assert rec["worker"].endswith(f":{os.getpid()}") and rec["wall_s"] >= 0.02


def test_a_local_pool_gives_the_same_results(tmp_path, in_process):
    S.run_sweep(poly, GRID, tmp_path, jobs=2, progress=False)
    pooled = _runs(tmp_path)
    assert [_same(r) for r in pooled.values()] == [_same(r) for r in in_process.values()]
    assert all(not r["worker"].endswith(f":{os.getpid()}") for r in pooled.values())


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        yield client


@pytest.mark.parametrize("how", ["client", "address"])
def test_a_dask_cluster_gives_the_same_results(tmp_path, in_process, dask_client, how):
    target = dask_client if how == "client" else dask_client.scheduler.address
    S.run_sweep(poly, GRID, tmp_path, dask=target, progress=False)
    on_dask = _runs(tmp_path)
    assert [_same(r) for r in on_dask.values()] == [_same(r) for r in in_process.values()]
    assert all(not r["worker"].endswith(f":{os.getpid()}") for r in on_dask.values())


def _pids(records):
    return {r["worker"] for r in records}


def _in_order(records):
    """The records (as they finished) in the points' order."""
    return [_same(r) for r in sorted(records, key=lambda r: r["index"])]


def test_workers_keep_one_pool_across_batches_and_a_closed_batch_stops_it(in_process):
    pts = S.Sweep.from_spec(GRID).points
    with Workers(jobs=2) as w:
        first = list(w.map(poly, pts[:3]))
        pool = w._pool
        second = list(w.map(poly, pts[3:]))
        assert _in_order(first + second) == [_same(r) for r in in_process.values()]
        assert w._pool is pool                       # the same processes ran both batches
        assert len(_pids(first) | _pids(second)) <= 2
        assert all(not p.endswith(f":{os.getpid()}") for p in _pids(first))
        it = w.map(poly, pts)
        next(it)
        it.close()                                   # as on Ctrl-C: the pool is stopped
        assert w._pool is None
        again = list(w.map(poly, pts[:2]))          # the next batch starts a new pool
        assert _in_order(again) == [_same(r) for r in list(in_process.values())[:2]]
        assert not _pids(again) & _pids(first)
    assert w._pool is None


def sleepy(point):
    time.sleep(120)
    return {}


def test_stopping_the_workers_ends_the_runs_in_flight(tmp_path):
    """Workers.stop (Ctrl-C in a sweep or a search) ends the runs that are running
    instead of waiting for them: their processes are gone, long before the runs would
    have finished."""
    from taga_mj.studies.pool import execute
    w = Workers(jobs=2)
    pool = w._local(2)
    futures = [pool.submit(execute, sleepy, p) for p in S.Sweep.from_spec(GRID).points[:2]]
    time.sleep(3)                                 # the workers up, the runs started
    procs = list(pool._processes.values())
    t0 = time.perf_counter()
    w.stop()
    assert time.perf_counter() - t0 < 60         # the runs take 120 s
    assert procs and not any(p.is_alive() for p in procs)
    assert w._pool is None and all(f.done() for f in futures)


def test_workers_keep_one_client_across_batches(in_process, dask_client):
    pts = S.Sweep.from_spec(GRID).points
    with Workers(dask=dask_client.scheduler.address) as w:
        recs = list(w.map(poly, pts[:3])) + list(w.map(poly, pts[3:]))
        client = w._client
        assert client is not None and client is not dask_client
    assert _in_order(recs) == [_same(r) for r in in_process.values()]
    assert client.status == "closed" and dask_client.status == "running"


def square(x):
    return x * x


def test_ordered_keeps_the_items_order_on_every_kind_of_workers(dask_client):
    items = list(range(7))
    for w in (Workers(jobs=1), Workers(jobs=2), Workers(dask=dask_client)):
        with w:
            assert list(w.ordered(square, items)) == [x * x for x in items]
            assert list(w.ordered(square, items[:3])) == [0, 1, 4]     # the same workers again


def test_ordered_raises_the_items_exception_and_stops_the_pool():
    with Workers(jobs=2) as w:
        with pytest.raises(ValueError, match="no gait at u0 = 6.0"):
            list(w.ordered(fail_at_6, S.Sweep.from_spec(GRID).points))
        assert w._pool is None


def test_without_dask_installed_the_error_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r"taga-mj\[dask\]"):
        S.run_sweep(poly, GRID, tmp_path, dask="tcp://127.0.0.1:1", progress=False)


def test_a_failing_point_is_recorded_and_the_others_finish(tmp_path):
    summary = S.run_sweep(fail_at_6, GRID, tmp_path, jobs=2, progress=False)
    runs = _runs(tmp_path)
    bad = [r for r in runs.values() if r["status"] == "error"]
    assert [r["id"] for r in bad] == ["run-0002", "run-0003"]
    assert bad[0]["error"] == "ValueError: no gait at u0 = 6.0"
    assert "fail_at_6" in bad[0]["traceback"]
    assert len(runs) == 6 and summary["n_ok"] == 4 and summary["n_error"] == 2


def test_a_dead_worker_stops_the_sweep_keeping_the_finished_runs(tmp_path):
    with pytest.raises(RuntimeError, match="worker process died"):
        S.run_sweep(die_at_6, GRID, tmp_path, jobs=2, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["n_done"] == len(_runs(tmp_path)) < 6


# -- the summary and the progress bar ------------------------------------------------------

def test_the_summary_has_a_row_per_run_with_scalar_results_flattened(tmp_path):
    summary = S.run_sweep(poly, GRID, tmp_path, jobs=1, progress=False)
    with open(tmp_path / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["id"] for r in rows] == [f"run-{i:04d}" for i in range(6)]
    assert list(rows[0])[:6] == ["id", "oscillator.u0", "sensory.q6", "status", "error", "wall_s"]
    assert "result.trace" not in rows[0]
    assert float(rows[5]["result.y"]) == 6.5 * 2.7 + 6.5 ** 2
    assert float(rows[5]["result.parts.q6"]) == 2.7
    assert json.loads((tmp_path / "summary.json").read_text()) == summary
    assert summary["rows"][5]["result.parts.u0"] == 6.5


def test_progress_is_one_line_per_tenth_off_a_terminal_and_silent_when_off(tmp_path, capsys):
    S.run_sweep(poly, GRID, tmp_path / "a", jobs=1, progress=False)
    assert capsys.readouterr().err == ""
    S.run_sweep(poly, GRID, tmp_path / "b", jobs=1, progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("sweep [....................] 0/6   0.0%")
    assert lines[-1].startswith("sweep [####################] 6/6 100.0%")
    assert "runs/min" in lines[-1] and len(lines) == 7


def test_progress_line_rate_and_eta():
    line = progress_line(done=30, total=40, new=20, elapsed=60.0, errors=2)
    assert line == "sweep [###############.....] 30/40  75.0%  20.0 runs/min  ETA 0:30  2 errors"


# -- resume --------------------------------------------------------------------------------

def _sweep_file(tmp_path, n):
    f = tmp_path / "sweep.toml"
    f.write_text(f'[sweep.grid]\n"oscillator.u0" = {[5.0 + 0.1 * i for i in range(n)]}\n')
    return f


def _start(tmp_path, n, sleep):
    """``python -c`` running the sweep's command line with a SleepTask, in its own
    process group; returns (process, out, markers, spec)."""
    out, markers = tmp_path / "out", tmp_path / "markers"
    markers.mkdir()
    f = _sweep_file(tmp_path, n)
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r})\n"
            "from test_sweep import SleepTask\nfrom taga_mj.studies.sweep import main\n"
            f"sys.exit(main([{str(f)!r}, '--out', {str(out)!r}, '--jobs', '2', '--quiet'], "
            f"task=SleepTask({sleep}, {str(markers)!r})))\n")
    with open(tmp_path / "stderr", "w") as err:       # a file, not a pipe a worker could hold
        # SIGINT back to its default ahead of the exec: a shell's background job (make test
        # run with &) starts with SIGINT ignored, and Python then installs no Ctrl-C
        # handler, so the sweep would never see the terminal's Ctrl-C this test sends
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL,
                                stderr=err, start_new_session=True,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    spec = S.read_sweep_file(f)[0]
    return proc, out, markers, spec


def _wait_for_runs(proc, out, k, timeout=60.0):
    t0 = time.monotonic()
    while len(list((out / "runs").glob("run-*.json"))) < k:
        assert proc.poll() is None, (out.parent / "stderr").read_text()
        assert time.monotonic() - t0 < timeout, "the sweep wrote no runs"
        time.sleep(0.02)


def _gone(pid, timeout=10.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def test_resume_after_kill_9_runs_each_point_once_and_keeps_the_finished(tmp_path):
    n = 12
    proc, out, markers, spec = _start(tmp_path, n, sleep=0.1)
    _wait_for_runs(proc, out, 3)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p.stem for p in (out / "runs").glob("run-*.json")}
    workers = {int(m.name.split(".")[1]) for m in markers.iterdir()}
    assert 3 <= len(before) < n and not (out / "summary.csv").exists()
    assert all(_gone(pid) for pid in workers), "pool workers outlived their parent"

    S.run_sweep(SleepTask(0.1, str(markers)), spec, out, jobs=1, resume=True, progress=False)
    mine = [m.name.split(".")[0] for m in markers.iterdir()
            if m.name.split(".")[1] == str(os.getpid())]
    ids = [p.id for p in S.Sweep.from_spec(spec).points]
    assert sorted(mine) == sorted(set(mine)), "a point ran twice on resume"
    assert set(mine).isdisjoint(before), "a finished point ran again"
    assert set(mine) | before == set(ids)
    assert list(_runs(out)) == ids and _csv_ids(out) == ids


def test_resume_runs_again_an_unreadable_run_file_and_errors_when_asked(tmp_path):
    task = FailUntil(str(tmp_path / "fixed"))
    S.run_sweep(task, GRID, tmp_path, jobs=1, progress=False)
    (tmp_path / "fixed").touch()
    (tmp_path / "runs" / "run-0005.json").write_text('{"id": "run-0005", "sta')
    (tmp_path / "runs" / ".run-0004.json.abc123").write_text("{")
    summary = S.run_sweep(task, GRID, tmp_path, jobs=1, resume=True, progress=False)
    assert summary["n_error"] == 2 and _runs(tmp_path)["run-0005"]["status"] == "ok"
    assert not list((tmp_path / "runs").glob(".*"))
    summary = S.run_sweep(task, GRID, tmp_path, jobs=1, resume=True, retry_errors=True,
                          progress=False)
    assert summary["n_error"] == 0 and summary["n_ok"] == 6


@pytest.mark.parametrize("change, named", [
    ({"grid": {"oscillator.u0": [5.5, 6.0, 6.25], "sensory.q6": [2.5, 2.7]}},
     r"spec\.grid\.oscillator\.u0: \[5\.5, 6\.0, 6\.5\] in sweep\.json, \[5\.5, 6\.0, 6\.25\]"),
    ({"grid": {"oscillator.u0": [5.5, 6.0, 6.5]}}, r"spec\.grid\.sensory\.q6"),
])
def test_resume_with_another_spec_is_refused_naming_what_differs(tmp_path, change, named):
    S.run_sweep(poly, GRID, tmp_path, jobs=1, progress=False)
    with pytest.raises(S.SweepError, match=named):
        S.run_sweep(poly, change, tmp_path, jobs=1, resume=True, progress=False)


def test_another_task_or_no_resume_on_a_used_folder_is_refused(tmp_path):
    S.run_sweep(poly, GRID, tmp_path, jobs=1, progress=False)
    with pytest.raises(S.SweepError, match=r"task\.type: 'test_sweep\.poly'"):
        S.run_sweep(fail_at_6, GRID, tmp_path, jobs=1, resume=True, progress=False)
    with pytest.raises(S.SweepError, match="already holds 6 of 6 runs.*--resume"):
        S.run_sweep(poly, GRID, tmp_path, jobs=1, progress=False)


def test_ctrl_c_keeps_the_finished_runs_writes_the_summary_and_exits_130(tmp_path):
    n = 20
    proc, out, markers, spec = _start(tmp_path, n, sleep=0.2)
    _wait_for_runs(proc, out, 2)
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)                 # as a terminal's Ctrl-C
    proc.wait(timeout=30)
    err = (tmp_path / "stderr").read_text()
    assert proc.returncode == S.EXIT_INTERRUPTED and time.monotonic() - t0 < 5.0
    done = sorted(p.stem for p in (out / "runs").glob("run-*.json"))
    assert 2 <= len(done) < n and _csv_ids(out) == done
    assert json.loads((out / "summary.json").read_text())["n_done"] == len(done)
    assert err.strip() == (f"sweep interrupted: {len(done)} of {n} runs done, in {out}; run it "
                           f"again with --resume (resume=True) to finish the other {n - len(done)}")
    workers = {int(m.name.split(".")[1]) for m in markers.iterdir()}
    assert all(_gone(pid) for pid in workers)


# -- the model's task ------------------------------------------------------------------------

def test_walk_task_returns_the_gait_metrics_of_the_same_walk(tmp_path):
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim.engines.factory import make_engine
    from taga_mj.analysis.gait import run_metrics
    from taga_mj.sim.simulate import simulate
    task = S.WalkTask(duration=0.5)
    assert pickle.loads(pickle.dumps(task)) == task
    S.run_sweep(task, {"grid": {"oscillator.u0": [6.2]}}, tmp_path, jobs=1, progress=False)
    rec = _runs(tmp_path)["run-0000"]
    assert rec["status"] == "ok", rec.get("traceback")
    cfg = load_config("default", ["oscillator.u0=6.2"])
    res = simulate(make_engine(cfg), NeuralController(cfg), 0.5)
    m = run_metrics(res)
    r = rec["result"]
    assert r["status"] == m["status"] and r["t_end"] == 0.5 and r["t_fall"] is None
    assert r["distance_m"] == m["distance_m"] and r["speed_mps"] == m["speed_mps"]
    assert math.isfinite(r["sim_wall_s"])


def test_walk_task_refuses_engine_options_that_do_not_go_together(tmp_path):
    with pytest.raises(ConfigError, match="contact mujoco"):
        S.run_sweep(S.WalkTask(duration=0.5, scheme=Scheme(engine="reference", contact="mujoco")),
                    {"grid": {"oscillator.u0": [6.0]}}, tmp_path / "out", jobs=1,
                    progress=False)
    assert not (tmp_path / "out").exists()
