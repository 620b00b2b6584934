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
from concurrent.futures import ProcessPoolExecutor, as_completed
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


def _die_with_parent(parent_pid: int) -> None:
    """Worker initializer: on Linux, ask the kernel to SIGKILL this worker when its parent dies.

    Without it, a ``kill -9`` of ``glovla eval`` left its spawned workers running their jobs to
    the end (seen here: two orphans of a killed sweep, still alive two hours later), burning the
    cores of the resumed run for results nobody collects.
    """
    import signal
    import sys

    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no prctl: keep the old behaviour
        return
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)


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
             max_batch: int = 0, cost: Callable[[dict], float] | None = None) -> Iterator[dict]:
    """Run ``fn(job) -> dict`` over JSON-serializable ``jobs``; yield results as they finish.

    Args:
        fn: a module-level function (looked up by name in each worker).
        jobs: JSON-serializable dicts.
        workers: local processes, or Ray tasks in flight at once. With the local backend and
            ``workers <= 1`` everything runs in this process, in order.
        backend: ``local`` or ``ray`` (extra ``ray``).
        address: Ray cluster address (``ray start --head`` prints it); ``None`` starts a local one.
        group: with local workers, jobs with equal ``group(job)`` (JSON-comparable) run in one
            worker, one after another (:func:`group_batches`), e.g. the episodes of one
            (task, scene), so a worker builds each simulator scene once instead of every worker
            building every scene; their results come back together when the batch ends.
        max_batch: largest batch (0 = whole groups): bounds what a crash loses.
        cost: with ``group``, a job's expected run time in any unit; batches start longest first
            (``None``: every job costs the same).
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid: {list(BACKENDS)}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    jobs = list(jobs)
    if backend == "ray":
        yield from _run_ray(fn, jobs, workers, address)
        return
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            yield json.loads(json.dumps(fn(job)))
        return
    fn_path = f"{fn.__module__}:{fn.__name__}"
    ctx = mp.get_context("spawn")
    # concurrent.futures rather than multiprocessing.Pool: a worker that dies (a segfault in a
    # driver, the OOM killer) breaks the pool with an error instead of hanging it forever.
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx,
                             initializer=_die_with_parent, initargs=(os.getpid(),)) as pool:
        if group is None:
            futures = [pool.submit(_call, json.dumps([fn_path, job])) for job in jobs]
        else:
            futures = [pool.submit(_call_batch, json.dumps([fn_path, batch]))
                       for batch in group_batches(jobs, group, max_batch, cost)]
        try:
            for fut in as_completed(futures):
                if group is None:
                    yield json.loads(fut.result())
                else:
                    yield from json.loads(fut.result())
        except BrokenProcessPool as exc:
            from glovla.errors import JobFailedError

            raise JobFailedError(
                "a worker process died (see its output above); results finished so far were returned, "
                "rerun the command to resume"
            ) from exc
        finally:
            for fut in futures:
                fut.cancel()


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
    """A job whose worker dies at once (``os._exit``): checks that a dead worker is an error, not a hang."""
    import os

    os._exit(3)
