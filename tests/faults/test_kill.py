"""kill -9 at random points of training and demo generation: the rerun finishes the job as an
uninterrupted run would, and no temporary file or shard is left."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from faults_helpers import synthetic_demo_file

pytestmark = pytest.mark.faults

STEPS = 40


def _temporaries(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.name.endswith(".tmp"))


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return synthetic_demo_file(tmp_path_factory.mktemp("kill") / "toy_demo.hdf5", "milk", demos=2, steps=30, seed=1)


def _train_cmd(data: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "glovla.cli", "train", "--data", str(data), "--out", str(out), "--steps", str(STEPS),
            "--ckpt-every", "5", "--batch-size", "4", "--threads", "1", "--json"]


def _weights(ckpt: Path) -> dict:
    from safetensors.numpy import load_file

    return load_file(str(ckpt / "model.safetensors"))


@pytest.fixture(scope="module")
def uninterrupted(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "ckpt"
    subprocess.run(_train_cmd(data, out), check=True, capture_output=True, timeout=600)
    return _weights(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_training_killed_at_a_random_point_resumes_to_the_same_weights(data, uninterrupted, tmp_path, seed):
    out = tmp_path / "ckpt"
    proc = subprocess.Popen(_train_cmd(data, out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 300
    while not (out / "train_state.json").is_file() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)  # the first checkpoint is written
    time.sleep(float(np.random.default_rng(seed).uniform(0.0, 1.5)))  # then anywhere in the run
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    r = subprocess.run(_train_cmd(data, out), capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert _temporaries(tmp_path) == []
    got = _weights(out)
    assert got.keys() == uninterrupted.keys()
    for k in got:  # batches are drawn by (seed, step) and the optimizer state is restored
        np.testing.assert_array_equal(got[k], uninterrupted[k], err_msg=k)


@pytest.mark.sim
def test_demo_generation_killed_midway_resumes_without_shards(tmp_path):
    out = tmp_path / "demos"
    cmd = [sys.executable, "-m", "glovla.cli", "demos", "generate", "--task", "ketchup", "--num", "2",
           "--image-size", "32", "--out", str(out), "--json"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 600
    while proc.poll() is None and time.time() < deadline and not list(out.glob(".shards-*/k*.json")):
        time.sleep(0.05)  # the first episode is finished and recorded
    assert proc.poll() is None, "finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    shards = list(out.glob(".shards-*/k*.json"))
    assert len(shards) == 1
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    import json

    summary = json.loads(r.stdout)
    assert summary["demos"] == 2 and summary["successes"] == 2
    assert summary["attempts"] >= 2
    assert sorted(p.name for p in out.iterdir()) == ["ketchup_demo.hdf5"]  # shards gone, no temporaries


@pytest.mark.sim
def test_feasibility_killed_after_its_first_pair_runs_only_the_rest(tmp_path):
    import json

    out = tmp_path / "feas"
    cmd = [sys.executable, "-m", "glovla.cli", "challenge", "feasibility", "--scenes", "clutter-1", "--tasks",
           "ketchup", "milk", "--episodes", "1", "--out", str(out), "--json"]
    records = out / "feasibility.jsonl"
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 600
    while proc.poll() is None and time.time() < deadline and not (records.is_file() and records.read_text().strip()):
        time.sleep(0.05)  # the first (scene, task) pair is recorded
    assert proc.poll() is None, "finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    first = [json.loads(x) for x in records.read_text().splitlines() if x.strip()]
    assert len(first) == 1
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert r.returncode in (0, 1), r.stderr[-2000:]  # 1: a pair below the bar is a result, not a failure
    rows = [json.loads(x) for x in records.read_text().splitlines() if x.strip()]
    assert sorted(x["task"] for x in rows) == ["ketchup", "milk"]  # the first pair was not run again
    assert rows[0] == first[0] and json.loads(r.stdout)["summary"]["episodes"] == 2
    assert _temporaries(tmp_path) == []
