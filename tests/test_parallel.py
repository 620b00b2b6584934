"""Worker backends: local spawn and Ray (inside a private network namespace, loopback only)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from glovla.parallel import crash_job, echo_job, group_batches, run_jobs


def test_local_backend_runs_every_job_once():
    jobs = [{"i": i} for i in range(5)]
    out = list(run_jobs(echo_job, jobs, workers=2))
    assert sorted(r["job"]["i"] for r in out) == list(range(5))
    assert os.getpid() in {r["pid"] for r in out} and len({r["pid"] for r in out}) == 2  # this one + 1 spawned
    out = list(run_jobs(echo_job, jobs, workers=2, parent_works=False))
    assert sorted(r["job"]["i"] for r in out) == list(range(5))
    assert all(r["pid"] != os.getpid() for r in out)  # spawned workers only
    assert [r["job"]["i"] for r in run_jobs(echo_job, jobs, workers=1)] == list(range(5))  # in process, in order


def test_grouped_jobs_run_in_one_worker_and_give_the_same_results():
    jobs = [{"scene": s, "i": i, "sleep": 0.15} for s in ("a", "b", "c", "d") for i in range(3)]

    def pids_per_scene(out):
        return {s: len({r["pid"] for r in out if r["job"]["scene"] == s}) for s in "abcd"}

    ungrouped = list(run_jobs(echo_job, jobs, workers=2))
    assert max(pids_per_scene(ungrouped).values()) == 2  # dealt one by one, a scene spans both workers
    out = list(run_jobs(echo_job, jobs, workers=2, group=lambda j: j["scene"]))
    def dumped(js):
        return sorted(json.dumps(j, sort_keys=True) for j in js)

    assert dumped(r["job"] for r in out) == dumped(jobs)
    assert pids_per_scene(out) == {s: 1 for s in "abcd"}  # one worker per scene
    assert len({r["pid"] for r in out}) == 2  # and both workers had work


def test_group_batches_keep_order_inside_cap_size_and_put_the_largest_first():
    jobs = [{"g": g, "i": i} for g, n in (("x", 2), ("y", 5), ("z", 1)) for i in range(n)]
    batches = group_batches(jobs, lambda j: j["g"], max_batch=3)
    assert [[(j["g"], j["i"]) for j in b] for b in batches] == [
        [("y", 0), ("y", 1), ("y", 2)], [("x", 0), ("x", 1)], [("y", 3), ("y", 4)], [("z", 0)]]
    assert [len(b) for b in group_batches(jobs, lambda j: j["g"])] == [5, 2, 1]


def test_group_batches_with_costs_start_the_longest_batch_first():
    jobs = [{"g": g, "c": c} for g, n, c in (("easy", 3, 1.0), ("hard", 2, 2.0), ("mid", 2, 1.3), ("one", 1, 9.0))
            for _ in range(n)]
    batches = group_batches(jobs, lambda j: j["g"], cost=lambda j: j["c"])
    assert [b[0]["g"] for b in batches] == ["one", "hard", "easy", "mid"]  # 9 > 4 > 3 > 2.6
    # equal costs keep the plan's order; without costs the largest batch comes first
    assert [b[0]["g"] for b in group_batches(jobs, lambda j: j["g"], cost=lambda j: 1.0)] == \
        ["easy", "hard", "mid", "one"]


def test_the_evaluation_plan_costs_hard_scenes_above_medium_above_easy_and_clean():
    from glovla.evaluation.protocol import episode_cost

    costs = [episode_cost({"scene": s}) for s in ("hard-03", "medium-07", "clutter-3", "clean", None,
                                                   "look-1", "my-scene.json")]
    assert costs == [2.0, 1.3, 1.0, 1.0, 1.0, 1.0, 1.0]
    from glovla.challenge.perturbations import DIFFICULTIES
    from glovla.constants import EPISODE_COST_BY_DIFFICULTY

    assert set(EPISODE_COST_BY_DIFFICULTY) == set(DIFFICULTIES)  # every difficulty weighed


def test_a_dead_worker_is_an_error_not_a_hang():
    with pytest.raises(RuntimeError, match="a worker process died"):
        list(run_jobs(crash_job, [{"i": i} for i in range(3)], workers=2, parent_works=False))
    # with this process working too, the spawned worker's death is still the same error
    with pytest.raises(RuntimeError, match="a worker process died"):
        list(run_jobs(crash_job, [{"i": i, "spare_pid": os.getpid()} for i in range(4)], workers=2))


def test_the_parent_and_the_spawned_workers_share_one_longest_first_queue():
    """The working parent takes the next batch when it is free, like a spawned worker: with one
    long batch and many short ones, whoever gets the long one does nothing else, and every
    other batch goes to the other process (a static split would give each half)."""
    # the long batch outlasts a spawned worker's start-up on loaded cores
    jobs = [{"g": "long", "sleep": 6.0}] + [{"g": f"s{i}", "sleep": 0.1} for i in range(8)]
    out = list(run_jobs(echo_job, jobs, workers=2, group=lambda j: j["g"], cost=lambda j: j["sleep"]))
    assert sorted(r["job"]["g"] for r in out) == sorted(j["g"] for j in jobs)
    pids = {r["job"]["g"]: r["pid"] for r in out}
    assert os.getpid() in pids.values() and len(set(pids.values())) == 2
    assert all(p != pids["long"] for g, p in pids.items() if g != "long")


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has finished
    except FileNotFoundError:
        return False


def test_a_worker_outlives_the_thread_that_spawned_it():
    """The pool spawns a worker from the thread that submits (run_jobs' feeder thread, which ends
    before the pool is shut down); the worker must live until the pool is done, not die with that
    thread (Linux's PR_SET_PDEATHSIG, used before, killed it, and a shutdown could then hang)."""
    import multiprocessing as mp
    import threading
    from concurrent.futures import ProcessPoolExecutor

    from glovla.parallel import _die_with_parent

    pool = ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"), initializer=_die_with_parent,
                               initargs=(os.getpid(),))
    try:
        first = []
        t = threading.Thread(target=lambda: first.append(pool.submit(os.getpid).result(timeout=120)))
        t.start()
        t.join()
        time.sleep(1.0)  # the spawning thread has ended
        assert first and pool.submit(os.getpid).result(timeout=60) == first[0]  # the same worker, alive
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def test_workers_die_with_a_killed_parent(tmp_path):
    """kill -9 of the parent must not leave its workers running their jobs to the end."""
    files = [tmp_path / f"w{i}.pid" for i in range(2)]
    jobs = [{"pid_file": str(f), "seconds": 60} for f in files]
    code = ("import json, sys; from glovla.parallel import run_jobs, sleep_job; "
            f"list(run_jobs(sleep_job, json.loads({json.dumps(json.dumps(jobs))}), workers=2, parent_works=False))")
    parent = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.time() + 60
        while not all(f.exists() and f.read_text() for f in files):
            assert time.time() < deadline, "workers did not start"
            assert parent.poll() is None, "the parent exited early"
            time.sleep(0.2)
        pids = [int(f.read_text()) for f in files]
        assert all(_alive(p) for p in pids)
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        deadline = time.time() + 10
        while any(_alive(p) for p in pids) and time.time() < deadline:
            time.sleep(0.1)
        assert not any(_alive(p) for p in pids), "a worker outlived its killed parent"
    finally:
        if parent.poll() is None:
            parent.kill()


def test_bad_backend_and_workers():
    with pytest.raises(ValueError, match="unknown backend 'dask'"):
        list(run_jobs(echo_job, [{}], backend="dask"))
    with pytest.raises(ValueError, match="workers must be >= 1"):
        list(run_jobs(echo_job, [{}], workers=0))


def _netns_available() -> bool:
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return False
    r = subprocess.run(["unshare", "-n", "true"], capture_output=True)
    return r.returncode == 0


needs_ray_netns = pytest.mark.skipif(
    not _netns_available() or __import__("importlib").util.find_spec("ray") is None,
    reason="needs `unshare -n` (root) and the ray extra",
)


def in_private_netns(code: str, timeout: int = 300) -> subprocess.CompletedProcess:
    """Run Python ``code`` in a new network namespace with only loopback up (no route out)."""
    script = "ip link set lo up && exec \"$0\" -c \"$1\""
    return subprocess.run(["unshare", "-n", "sh", "-c", script, sys.executable, code],
                          capture_output=True, text=True, timeout=timeout)


@needs_ray_netns
def test_ray_backend_in_a_private_network_namespace():
    code = (
        "import json, subprocess\n"
        "from glovla.parallel import crash_job, echo_job, run_jobs\n"
        "out = list(run_jobs(echo_job, [{'i': i} for i in range(6)], workers=2, backend='ray'))\n"
        "ip = subprocess.run(['ip', '-o', '-4', 'addr', 'show'], capture_output=True, text=True).stdout\n"
        "addrs = sorted({w.split('/')[0] for line in ip.splitlines() for w in line.split()[3:4]})\n"
        "print('RESULT', json.dumps({'ids': sorted(r['job']['i'] for r in out), "
        "'pids': sorted({r['pid'] for r in out}), 'driver': __import__('os').getpid(), 'addrs': addrs}))\n"
    )
    r = in_private_netns(code)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout.split("RESULT", 1)[1])
    assert res["ids"] == list(range(6))
    assert 1 <= len(res["pids"]) <= 2 and res["driver"] not in res["pids"]  # ran in Ray's workers
    assert res["addrs"] == ["127.0.0.1"]  # the only address Ray could bind


@needs_ray_netns
@pytest.mark.sim
def test_ray_eval_records_equal_local_records(tmp_path):
    from glovla.cli import main

    args = ["eval", "--method", "glovla", "--policy", "oracle", "--tasks", "butter", "--runs", "1",
            "--episodes", "2", "--json"]
    assert main(args + ["--out", str(tmp_path / "local")]) == 0
    code = ("import sys\nfrom glovla.cli import main\n"
            f"sys.exit(main({args + ['--out', str(tmp_path / 'ray'), '--backend', 'ray', '--workers', '2']!r}))\n")
    r = in_private_netns(code, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]

    def load(d):
        rows = [json.loads(x) for x in (tmp_path / d / "records.jsonl").read_text().splitlines()]
        keep = ("init_index", "success", "steps", "steps_per_mode", "mode_timeline", "policy_queries", "error")
        return sorted(({k: r[k] for k in keep} for r in rows), key=lambda r: r["init_index"])

    assert load("local") == load("ray")


def test_rss_mb_sees_memory_this_process_touches():
    import sys

    import numpy as np

    from glovla.parallel import rss_mb

    if not sys.platform.startswith("linux"):
        assert rss_mb() is None
        return
    before = rss_mb()
    block = np.ones(40_000_000)  # 305 MiB, all pages written
    assert rss_mb() - before > 250
    del block
