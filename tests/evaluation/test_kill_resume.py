"""A `glovla eval` killed with SIGKILL midway and resumed ends with the records of an uninterrupted run.

CI runs a small setting (1 task x clean + 2 challenge scenes x 2 episodes, 2 workers: a worker runs
the episodes of one (task, scene) and returns them together, so with three groups the third is
still to run when the first record lands, and the kill is midway whatever the machine's speed).
The issue's full check (2 tasks x 3 scenes x 10 episodes, 2 workers) runs with
``GLOVLA_KILL_CHECK=full``.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from glovla.evaluation.records import MACHINE_FIELDS as TIMING  # not outcomes

pytestmark = pytest.mark.sim


FULL = os.environ.get("GLOVLA_KILL_CHECK") == "full"
TASKS = ["tomato_sauce", "butter"] if FULL else ["tomato_sauce"]
SCENES = ["clean", "clutter-2", "illumination-3"]
EPISODES = 10 if FULL else 2
TOTAL = len(TASKS) * len(SCENES) * EPISODES


def _cmd(out):
    return [sys.executable, "-m", "glovla.cli", "eval", "--suite", "libero_challenge", "--scenes", *SCENES,
            "--method", "glovla", "--policy", "oracle", "--tasks", *TASKS, "--runs", "1",
            "--episodes", str(EPISODES), "--image-size", "32", "--workers", "2", "--json", "--out", str(out)]


def _records(out):
    rows = [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines()]
    return {(r["task"], r["scene"], r["init_index"]): {k: v for k, v in r.items() if k not in TIMING}
            for r in rows}


@pytest.mark.faults
def test_sigkill_midway_then_resume_equals_an_uninterrupted_run(tmp_path):
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    killed = tmp_path / "killed"
    p = subprocess.Popen(_cmd(killed), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline:  # wait for the first finished episode, then kill everything
        f = killed / "records.jsonl"
        if f.is_file() and f.read_text().count("\n") >= (TOTAL // 3 if FULL else 1):
            break
        if p.poll() is not None:
            break
        time.sleep(0.2)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait(timeout=30)
    n_before = (killed / "records.jsonl").read_text().count("\n")
    assert 1 <= n_before < TOTAL, "the kill should land midway"
    subprocess.run(_cmd(killed), env=env, check=True, capture_output=True, timeout=600)
    full = tmp_path / "full"
    subprocess.run(_cmd(full), env=env, check=True, capture_output=True, timeout=600)
    a, b = _records(killed), _records(full)
    assert len(a) == TOTAL and sorted(a, key=str) == sorted(b, key=str)
    lines = (killed / "records.jsonl").read_text().splitlines()
    assert len(lines) == TOTAL, "no episode recorded twice"
    assert all(r["error"] is None for r in a.values())
    assert a == b
    print(f"killed after {n_before}/{TOTAL} records; resumed records equal the uninterrupted run's")
