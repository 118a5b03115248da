"""The worker pool of the sweeps and analyses: where a task runs at its points.

:class:`Workers` runs :func:`execute` (a task at one :class:`Point`, its run record)
in this process (``jobs=1``), on a pool of spawned local processes (``jobs`` workers,
each leaving Ctrl-C to the parent and exiting when the parent dies), or on a Dask
cluster (``dask="tcp://..."`` or a ``distributed.Client``); :func:`run_points` opens
one for a batch of points (:func:`taga_mj.studies.sweep.run_sweep`). ``taga-mj tune``
keeps one open across its generations, and the robustness, push-map and curve analyses
map their own jobs on it (:meth:`Workers.ordered`).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import signal
import socket
import threading
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing.connection import wait as wait_ready
from typing import Any, Callable, Iterator, Mapping, Sequence

from ..files import plain_json


@dataclass(frozen=True)
class Point:
    """One point of a sweep: its stable id (``run-0007``), its index in the sweep's
    order and its configuration overrides (``{"sensory.q6": 2.7, ...}``)."""

    id: str
    index: int
    params: Mapping[str, Any] = field(hash=False)


def execute(task: Callable[[Point], Mapping], point: Point) -> dict[str, Any]:
    """Run ``task(point)`` and return its run record (what ``OUT/runs/<id>.json``
    holds); an exception becomes ``status: "error"``. Runs in the worker."""
    t0 = time.perf_counter()
    rec: dict[str, Any] = {"id": point.id, "index": point.index, "params": dict(point.params)}
    try:
        result = task(point)
        if not isinstance(result, Mapping):
            raise TypeError(f"the task returned {type(result).__name__}, not a dict")
        result = plain_json(dict(result))
        rec.update(status="ok", result=result)
    except Exception as e:
        rec.update(status="error", error=f"{type(e).__name__}: {e}",
                   traceback=traceback.format_exc())
    rec["wall_s"] = time.perf_counter() - t0
    rec["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return rec


def check_execution(jobs: int | None, dask: Any) -> None:
    """Raise ValueError unless ``jobs`` (None or an integer >= 1) and ``dask`` (None or
    a scheduler) name one way of running (:func:`run_sweep`'s arguments)."""
    if dask is not None and jobs is not None:
        raise ValueError("give jobs (local processes) or dask (a cluster), not both")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")


class Workers:
    """Where :func:`execute` runs, kept open across batches of points (the generations
    of ``taga-mj tune``, so that their processes start once): on the Dask cluster
    ``dask`` (an address, connected once, or a ``distributed.Client``), in this process
    (``jobs=1``), or on a spawned pool of ``jobs`` processes (default one per core),
    started at the first batch of more than one point. A batch closed early (Ctrl-C,
    an error) stops the pool's workers; the next batch starts a new pool. Use as a
    context manager, or call :meth:`close`."""

    def __init__(self, jobs: int | None = None, dask: Any = None):
        check_execution(jobs, dask)
        self.jobs = (os.cpu_count() or 1) if jobs is None else jobs
        self.dask = dask
        self._pool: ProcessPoolExecutor | None = None
        self._client = None

    def map(self, task: Callable[[Point], Mapping], todo: Sequence[Point]
            ) -> Iterator[dict[str, Any]]:
        """The run records of ``task`` at the points ``todo``, as they finish; the
        iterator's ``close()`` stops what has not finished."""
        if self.dask is not None:
            return _on_dask(task, todo, self._cluster())
        if self.jobs == 1 or len(todo) <= 1:
            return (execute(task, p) for p in todo)
        return _on_pool(task, todo, self._local(len(todo)), self.stop)

    def ordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        """``fn(item)`` for each of ``items``, in their order, on the same processes or
        cluster as :meth:`map` (``fn`` and the items picklable), for the analyses whose
        jobs are not sweep points (robustness, push map, curves). An exception in ``fn``
        is raised here; closed early (Ctrl-C), it stops the workers."""
        if self.dask is not None:
            client = self._cluster()
            futures = client.map(fn, list(items), pure=False)
            try:
                for f in futures:
                    yield f.result()
            finally:
                client.cancel(futures)
            return
        if self.jobs == 1 or len(items) <= 1:
            yield from map(fn, items)
            return
        try:
            yield from self._local(len(items)).map(fn, items)
        except BaseException:
            self.stop()
            raise

    def _local(self, n: int) -> ProcessPoolExecutor:
        """The pool of spawned processes (started for the first batch, ``n`` points:
        at most ``jobs`` of them), each leaving Ctrl-C to this process."""
        if self._pool is None:
                self._pool = ProcessPoolExecutor(min(self.jobs, n),
                                             mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_init_worker)
        return self._pool

    def _cluster(self):
        if self._client is None:
            try:
                import distributed          # deferred: an optional extra (taga-mj[dask])
            except ImportError:
                raise ImportError("running on a Dask cluster needs dask.distributed: "
                                  "pip install 'taga-mj[dask]'") from None
            self._client = (self.dask if isinstance(self.dask, distributed.Client)
                            else distributed.Client(self.dask))
        return self._client

    def stop(self) -> None:
        """Stop the pool's workers now: what has not started is cancelled, what runs is
        ended (a Ctrl-C does not wait for the runs in flight; they run again on resume)."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        # both taken before the shutdown, which forgets them (pool._processes = None)
        procs = list((getattr(pool, "_processes", None) or {}).values())
        manager = getattr(pool, "_executor_manager_thread", None)
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.terminate()
        # An ended process is told by its sentinel, not by is_alive: the pool's manager
        # thread joins the processes at the same time, and whichever thread reaps one,
        # the other's poll can read it as running for a moment.
        left = _still_running(procs, 10)
        for proc in left:           # not ended by SIGTERM within 10 s (a loaded machine,
            proc.kill()             # a worker still starting): SIGKILL
        _still_running(left, 10)
        if manager is not None:     # it reaps the processes and settles the futures
            manager.join(30)

    def close(self) -> None:
        """Shut the pool down (after its work) and close a client this object opened."""
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        client, self._client = self._client, None
        if client is not None and client is not self.dask:
            client.close()

    def __enter__(self) -> "Workers":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _still_running(procs: Sequence[Any], timeout: float) -> list:
    """Those of ``procs`` (multiprocessing processes) whose sentinels are not ready
    after waiting up to ``timeout`` seconds for them all."""
    left = {proc.sentinel: proc for proc in procs}
    deadline = time.monotonic() + timeout
    while left and (remaining := deadline - time.monotonic()) > 0:
        for ready in wait_ready(list(left), remaining):
            del left[ready]
    return list(left.values())


def run_points(task: Callable[[Point], Mapping], todo: Sequence[Point], *,
               jobs: int | None = None, dask: Any = None) -> Iterator[dict[str, Any]]:
    """The run records of ``task`` at the points ``todo`` (:func:`execute`), as they
    finish, on :class:`Workers` opened for this batch alone. The iterator's
    ``close()`` stops the workers (:func:`run_sweep` calls it on Ctrl-C)."""
    workers = Workers(jobs, dask)

    def records():
        with workers:
            yield from workers.map(task, todo)
    return records()


def add_execution_args(ap: argparse.ArgumentParser) -> None:
    """``--jobs N | --dask ADDRESS`` (:func:`run_points`), for ``taga-mj sweep`` and
    ``taga-mj tune``."""
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, default=None, metavar="N",
                       help="local worker processes (default: one per core)")
    where.add_argument("--dask", default=None, metavar="ADDRESS",
                       help="a Dask scheduler, tcp://host:8786 (needs taga-mj[dask])")


def _init_worker() -> None:
    """A pool worker leaves Ctrl-C to the parent, which stops it, and exits when the
    parent dies (kill -9), instead of waiting for work forever."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent.sentinel,), daemon=True).start()


def _exit_with(sentinel: int) -> None:
    wait_ready([sentinel])
    os._exit(1)


def _on_pool(task, todo: Sequence[Point], pool: ProcessPoolExecutor,
             stop: Callable[[], None]) -> Iterator[dict[str, Any]]:
    """Run records from a pool of spawned processes, as they finish. Closed early
    (Ctrl-C, an error), it calls ``stop`` (cancel what has not started, stop the
    workers); their unfinished runs are lost and run again on resume."""
    clean = False
    try:
        pending = {pool.submit(execute, task, p): p for p in todo}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                point = pending.pop(f)
                try:
                    rec = f.result()
                except BrokenProcessPool:
                    raise RuntimeError(
                        f"a worker process died (killed, out of memory, a crash in compiled "
                        f"code) while running {point.id} or a point beside it, or could not "
                        f"start (a script that runs a sweep needs the `if __name__ == "
                        f"'__main__':` guard); the finished runs are kept: resume to go "
                        f"on") from None
                yield rec
        clean = True
    finally:
        if not clean:
            stop()


def _on_dask(task, todo: Sequence[Point], client) -> Iterator[dict[str, Any]]:
    """Run records from a Dask cluster (a ``distributed.Client``), as they finish. A
    run whose worker died is recorded as an error; closed early, it cancels the rest."""
    import distributed                      # deferred: an optional extra (taga-mj[dask])
    futures = {}
    try:
        tag = os.urandom(4).hex()
        futures = {client.submit(execute, task, p, key=f"taga-sweep-{p.id}-{tag}",
                                 pure=False): p for p in todo}
        for f in distributed.as_completed(futures):
            if f.status == "error":
                p, e = futures[f], f.exception()
                yield {"id": p.id, "index": p.index, "params": dict(p.params),
                       "status": "error", "error": f"{type(e).__name__}: {e}",
                       "traceback": "", "wall_s": None, "worker": None}
            else:
                yield f.result()
    finally:
        if futures:
            client.cancel(list(futures))
