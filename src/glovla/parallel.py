"""Worker pools: local spawned processes, or a Ray cluster. Each worker builds its simulator once.

EGL contexts do not survive ``fork``, so local workers are spawned; Ray starts its workers as fresh
processes too. Jobs and results cross process (and machine) boundaries as JSON strings only - no
pickled objects of ours; Ray ships the entry point, :func:`_call`, by module reference. Bulk data
(demos, videos) goes through files. Results come back as they finish, in any order; callers key
them by job, so results never depend on the number of workers.

Ray binds the host's address: run it inside a private network namespace (``unshare -n`` with
loopback up) or on a cluster you control; ``ray.init`` here never opens a dashboard.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Callable, Iterable, Iterator

_WORKER_STATE: dict = {}


def worker_state() -> dict:
    """Per-process cache (e.g. the worker's :class:`~glovla.sim.LiberoSim`)."""
    return _WORKER_STATE


def rss_mb() -> float | None:
    """This process's resident memory now, MiB (Linux ``/proc``; ``None`` elsewhere)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def _resolve(fn_path: str) -> Callable[[dict], dict]:
    """``"package.module:function"`` -> the function (looked up in this worker)."""
    import importlib

    module, name = fn_path.rsplit(":", 1)
    return getattr(importlib.import_module(module), name)


def _call(payload: str) -> str:
    fn_path, job = json.loads(payload)
    return json.dumps(_resolve(fn_path)(job))


#: how often a spawned worker checks that its parent is alive, s
ORPHAN_CHECK_S = 0.5


def _die_with_parent(parent_pid: int) -> None:
    """Worker initializer: the worker exits (``os._exit(1)``) within :data:`ORPHAN_CHECK_S` of its
    parent's death, from a daemon thread that watches ``os.getppid()``.

    Without it, a ``kill -9`` of ``glovla eval`` left its spawned workers running their jobs to
    the end (seen here: two orphans of a killed sweep, still alive two hours later), burning the
    cores of the resumed run for results nobody collects.

    Not Linux's ``PR_SET_PDEATHSIG``, used before: it fires when the *thread* that spawned the
    worker ends, and the pool spawns workers from the thread that submits (``_run_local``'s
    feeder), which ends before the pool shuts down. A worker killed so while it waited for work
    held the call queue's read lock, and the pool's shutdown then waited forever on its sibling.
    """
    import threading
    import time

    if os.getppid() != parent_pid:  # the parent died before this worker started
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(ORPHAN_CHECK_S)
        os._exit(1)

    threading.Thread(target=watch, name="glovla-orphan-watch", daemon=True).start()


BACKENDS = ("local", "ray")


def _call_batch(payload: str) -> str:
    fn_path, jobs = json.loads(payload)
    fn = _resolve(fn_path)
    return json.dumps([fn(job) for job in jobs])


def group_batches(jobs: list[dict], group: Callable[[dict], object], max_batch: int = 0,
                  cost: Callable[[dict], float] | None = None) -> list[list[dict]]:
    """Jobs with equal ``group(job)`` in one batch (first-seen order inside), batches of at most
    ``max_batch`` jobs (0 = no limit), the longest first so that no worker idles at the end: a
    batch's length is the sum of ``cost(job)`` over its jobs (``None``: 1 per job)."""
    buckets: dict = {}
    for job in jobs:
        buckets.setdefault(json.dumps(group(job), sort_keys=True), []).append(job)
    batches = []
    for bucket in buckets.values():
        step = max_batch if max_batch > 0 else len(bucket)
        batches.extend(bucket[i:i + step] for i in range(0, len(bucket), step))
    length = len if cost is None else (lambda b: sum(map(cost, b)))
    return sorted(batches, key=length, reverse=True)  # stable: equal lengths keep their order


def run_jobs(fn: Callable[[dict], dict], jobs: Iterable[dict], workers: int = 1, backend: str = "local",
             address: str | None = None, group: Callable[[dict], object] | None = None,
             max_batch: int = 0, cost: Callable[[dict], float] | None = None,
             parent_works: bool = True) -> Iterator[dict]:
    """Run ``fn(job) -> dict`` over JSON-serializable ``jobs``; yield results as they finish.

    Args:
        fn: a module-level function (looked up by name in each worker).
        jobs: JSON-serializable dicts.
        workers: processes working on the jobs (local), or Ray tasks in flight at once. With the
            local backend and ``workers <= 1`` everything runs in this process, in order.
        backend: ``local`` or ``ray`` (extra ``ray``).
        address: Ray cluster address (``ray start --head`` prints it); ``None`` starts a local one.
        group: with local workers, jobs with equal ``group(job)`` (JSON-comparable) run in one
            worker, one after another (:func:`group_batches`), e.g. the episodes of one
            (task, scene), so a worker builds each simulator scene once instead of every worker
            building every scene; a spawned worker's results come back together when its batch
            ends, this process's one by one.
        max_batch: largest batch (0 = whole groups): bounds what a crash loses.
        cost: with ``group``, a job's expected run time in any unit; batches start longest first
            (``None``: every job costs the same).
        parent_works: with local workers, this process is one of the ``workers``: it takes
            batches from the same longest-first queue as the ``workers - 1`` spawned ones, so no
            core waits on a process that only collects results, and one process's start-up
            (imports, policy loading, cold asset caches) and resident memory are saved. A job
            that kills its process then kills this one where it runs here; records appended so
            far stay. ``False``: ``workers`` spawned processes, this one only collects.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid: {list(BACKENDS)}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    jobs = list(jobs)
    if backend == "ray":
        yield from _run_ray(fn, jobs, workers, address)
        return
    units = [[job] for job in jobs] if group is None else group_batches(jobs, group, max_batch, cost)
    if workers <= 1 or len(units) <= 1:  # one process, or one batch: nothing to share
        for job in jobs:
            yield _here(fn, job)
        return
    yield from _run_local(fn, units, min(workers, len(units)) - (1 if parent_works else 0), parent_works)


def _here(fn, job: dict) -> dict:
    """``fn(job)`` run in this process, its result as a spawned worker's would come back (JSON)."""
    return json.loads(json.dumps(fn(job)))


def _run_local(fn, units: list[list[dict]], spawned: int, parent_works: bool) -> Iterator[dict]:
    """``units`` (batches, longest first) over ``spawned`` processes and, with ``parent_works``,
    this one: everyone takes the next unit from one queue when it is free, so the plan's order
    holds and no worker idles while units remain. A feeder thread keeps exactly one unit in
    flight per spawned process (a queued second one could not go back to a free parent) and
    hands their results to this thread, which yields them between its own jobs."""
    import queue
    import threading
    from collections import deque
    from concurrent.futures import FIRST_COMPLETED, wait

    fn_path = f"{fn.__module__}:{fn.__name__}"
    todo, lock = deque(units), threading.Lock()
    finished: queue.Queue = queue.Queue()  # (future or None at the end)
    stop = threading.Event()

    def take() -> list[dict] | None:
        with lock:
            return todo.popleft() if todo else None

    ctx = mp.get_context("spawn")
    # concurrent.futures rather than multiprocessing.Pool: a worker that dies (a segfault in a
    # driver, the OOM killer) breaks the pool with an error instead of hanging it forever.
    pool = ProcessPoolExecutor(max_workers=spawned, mp_context=ctx,
                               initializer=_die_with_parent, initargs=(os.getpid(),))
    in_flight: set = set()

    def feed() -> None:
        try:
            while not stop.is_set():
                while len(in_flight) < spawned and (unit := take()) is not None:
                    in_flight.add(pool.submit(_call_batch, json.dumps([fn_path, unit])))
                if not in_flight:
                    return
                done, _ = wait(in_flight, timeout=0.2, return_when=FIRST_COMPLETED)
                for fut in done:
                    in_flight.discard(fut)
                    finished.put(fut)
        except BaseException as exc:  # e.g. submit on a broken pool: the main thread raises it
            finished.put(exc)
        finally:
            finished.put(None)

    def results_of(item) -> list[dict]:
        try:
            if isinstance(item, BaseException):
                raise item
            return json.loads(item.result())
        except BrokenProcessPool as exc:
            from glovla.errors import JobFailedError

            raise JobFailedError(
                "a worker process died (see its output above); results finished so far were returned, "
                "rerun the command to resume"
            ) from exc

    def collected(block: bool) -> Iterator[dict]:
        while True:
            try:
                item = finished.get(block=block)
            except queue.Empty:
                return
            if item is None:
                finished.put(None)  # the end stays visible to later calls
                return
            yield from results_of(item)

    feeder = threading.Thread(target=feed, name="glovla-feeder", daemon=True)
    feeder.start()
    try:
        while parent_works and (unit := take()) is not None:
            for job in unit:
                yield from collected(block=False)
                yield _here(fn, job)
        yield from collected(block=True)
    finally:
        stop.set()
        with lock:
            todo.clear()
        feeder.join()
        for fut in in_flight:
            fut.cancel()
        pool.shutdown(wait=True, cancel_futures=True)


def _run_ray(fn, jobs: list[dict], workers: int, address: str | None) -> Iterator[dict]:
    import os

    from glovla.extras import require

    ray = require("ray")
    started = False
    if not ray.is_initialized():
        env = {k: os.environ[k] for k in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "GLOVLA_CACHE") if k in os.environ}
        kw = {"include_dashboard": False, "log_to_driver": False, "runtime_env": {"env_vars": env}}
        if address is None:
            kw["num_cpus"] = workers
        ray.init(address=address, **kw)
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(_call)
        fn_path = f"{fn.__module__}:{fn.__name__}"
        pending = [json.dumps([fn_path, job]) for job in jobs][::-1]
        in_flight = []
        while pending or in_flight:
            while pending and len(in_flight) < workers:
                in_flight.append(remote.remote(pending.pop()))
            done, in_flight = ray.wait(in_flight, num_returns=1)
            yield json.loads(ray.get(done[0]))
    finally:
        if started:
            ray.shutdown()


def echo_job(job: dict) -> dict:
    """A job that returns itself with the worker's pid: checks that a backend runs and spreads work.
    ``job["sleep"]`` (s, optional) makes it last that long."""
    import os
    import time

    time.sleep(float(job.get("sleep", 0.0)))

    return {"job": job, "pid": os.getpid()}


def sleep_job(job: dict) -> dict:
    """A job that writes its worker's pid to ``job["pid_file"]`` and sleeps ``job["seconds"]``."""
    import os
    import time
    from pathlib import Path

    Path(job["pid_file"]).write_text(str(os.getpid()))
    time.sleep(float(job["seconds"]))
    return {"pid": os.getpid()}


def crash_job(job: dict) -> dict:
    """A job whose worker dies at once (``os._exit``): checks that a dead worker is an error, not a
    hang. With ``job["spare_pid"]`` the process of that pid survives it (returns ``{"pid": ...}``),
    so a test can crash only the spawned workers of a pool its own process works in."""
    import os

    if job.get("spare_pid") == os.getpid():
        return {"pid": os.getpid()}
    os._exit(3)
