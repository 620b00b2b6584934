"""A small spawn-based worker pool: each worker builds its own simulator once, lazily.

EGL contexts do not survive ``fork``, so workers are spawned. Jobs and results cross the process
boundary as JSON strings only (no pickled objects of ours); bulk data (demos) goes through files.
"""

from __future__ import annotations

import json
import multiprocessing as mp
from typing import Callable, Iterable, Iterator

_WORKER_STATE: dict = {}


def worker_state() -> dict:
    """Per-process cache (e.g. the worker's :class:`~glovla.sim.LiberoSim`)."""
    return _WORKER_STATE


def _call(payload: str) -> str:
    fn_path, job = json.loads(payload)
    module, name = fn_path.rsplit(":", 1)
    import importlib

    fn = getattr(importlib.import_module(module), name)
    return json.dumps(fn(job))


def run_jobs(fn: Callable[[dict], dict], jobs: Iterable[dict], workers: int = 1) -> Iterator[dict]:
    """Run ``fn(job) -> dict`` over JSON-serializable ``jobs``; yield results as they finish.

    ``fn`` must be a module-level function (it is looked up by name in each worker). With
    ``workers <= 1`` everything runs in this process, in order.
    """
    jobs = list(jobs)
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            yield json.loads(json.dumps(fn(job)))
        return
    fn_path = f"{fn.__module__}:{fn.__name__}"
    ctx = mp.get_context("spawn")
    with ctx.Pool(processes=min(workers, len(jobs))) as pool:
        payloads = [json.dumps([fn_path, job]) for job in jobs]
        for out in pool.imap_unordered(_call, payloads, chunksize=1):
            yield json.loads(out)
