"""A `glovla eval` killed with SIGKILL midway and resumed ends with the records of an uninterrupted run."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.sim

TIMING = ("wall_s", "policy_time_s")


def _cmd(out):
    return [sys.executable, "-m", "glovla.cli", "eval", "--method", "glovla", "--policy", "oracle",
            "--tasks", "tomato_sauce", "--runs", "1", "--episodes", "4", "--image-size", "32",
            "--workers", "2", "--json", "--out", str(out)]


def _records(out):
    rows = [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines()]
    return {r["init_index"]: {k: v for k, v in r.items() if k not in TIMING} for r in rows}


def test_sigkill_midway_then_resume_equals_an_uninterrupted_run(tmp_path):
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    killed = tmp_path / "killed"
    p = subprocess.Popen(_cmd(killed), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline:  # wait for the first finished episode, then kill everything
        f = killed / "records.jsonl"
        if f.is_file() and f.read_text().count("\n") >= 1:
            break
        if p.poll() is not None:
            break
        time.sleep(0.2)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait(timeout=30)
    n_before = (killed / "records.jsonl").read_text().count("\n")
    assert 1 <= n_before < 4, "the kill should land midway"
    subprocess.run(_cmd(killed), env=env, check=True, capture_output=True, timeout=600)
    full = tmp_path / "full"
    subprocess.run(_cmd(full), env=env, check=True, capture_output=True, timeout=600)
    a, b = _records(killed), _records(full)
    assert sorted(a) == [0, 1, 2, 3]
    lines = (killed / "records.jsonl").read_text().splitlines()
    assert len(lines) == 4, "no episode recorded twice"
    assert a == b
