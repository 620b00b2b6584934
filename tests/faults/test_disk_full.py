"""A full disk under extract, train, eval and demos generate: a clear error, no temporary file,
nothing lost (a rerun with space again completes the job)."""

from __future__ import annotations

import json

import pytest
from faults_helpers import glovla_cmd, listing, needs_tmpfs, on_full_disk, synthetic_demo_file

pytestmark = [pytest.mark.faults, needs_tmpfs]

NO_SPACE = "no space left on the device"


def _assert_clean_failure(run: dict, where: str) -> None:
    assert run["rc"] == 2, run["stderr"][-3000:]
    assert f"glovla: error: cannot write {where}" in run["stderr"] and NO_SPACE in run["stderr"], run["stderr"]
    assert "Traceback" not in run["stderr"] and "Segmentation" not in run["stderr"]


def _no_temporaries(files: list[str]) -> None:
    assert not [f for f in files if f.endswith(".tmp")], files


@pytest.fixture(scope="module")
def demo_file(tmp_path_factory):
    return synthetic_demo_file(tmp_path_factory.mktemp("faults") / "toy_demo.hdf5", "butter", demos=3, steps=40,
                               seed=0)


def test_extract_onto_a_full_disk(demo_file, tmp_path):
    run = on_full_disk(tmp_path / "mnt", glovla_cmd("extract", "--demos", str(demo_file), "--out", "$D/clips")
                       + "; rc=$?; LIST; exit $rc")
    _assert_clean_failure(run, f"{tmp_path}/mnt/clips/")
    assert listing(run["stdout"]) == []  # not even the output directory stays


def test_train_onto_a_full_disk(demo_file, tmp_path):
    cmd = glovla_cmd("train", "--data", str(demo_file), "--out", "$D/ckpt", "--steps", "2", "--batch-size", "4",
                     "--threads", "1", "--json")
    run = on_full_disk(tmp_path / "mnt", cmd + "; rc=$?; LIST; exit $rc")
    _assert_clean_failure(run, f"{tmp_path}/mnt/ckpt/")
    _no_temporaries(listing(run["stdout"]))


@pytest.mark.sim
def test_eval_onto_a_full_disk_loses_no_episode(tmp_path):
    """The record cannot be written: rc 2; with space again, the rerun records the episode once."""
    cmd = glovla_cmd("eval", "--method", "glovla", "--policy", "oracle", "--tasks", "ketchup", "--runs", "1",
                     "--episodes", "1", "--out", "$D/ev")
    run = on_full_disk(tmp_path / "mnt", f"{cmd}; echo first=$?; LIST; rm $D/.fill; {cmd}; echo second=$?; "
                                         f"LIST; cat $D/ev/records.jsonl", timeout=900)
    assert "first=2" in run["stdout"] and "second=0" in run["stdout"], run["stderr"][-3000:]
    assert f"cannot write {tmp_path}/mnt/ev/records.jsonl: {NO_SPACE}" in run["stderr"]
    assert "Traceback" not in run["stderr"]
    _no_temporaries(listing(run["stdout"], 0))
    _no_temporaries(listing(run["stdout"], 1))
    lines = run["stdout"].split("---\n")[-1].splitlines()
    recs = [json.loads(x) for x in lines if x.startswith("{")]
    assert len(recs) == 1 and recs[0]["task"] == "ketchup" and recs[0]["success"] is True


@pytest.mark.sim
def test_demos_generate_onto_a_full_disk_resumes(tmp_path):
    cmd = glovla_cmd("demos", "generate", "--task", "ketchup", "--num", "1", "--image-size", "32", "--out",
                     "$D/demos", "--json")
    run = on_full_disk(tmp_path / "mnt", f"{cmd} > /dev/null; echo first=$?; LIST; rm $D/.fill; {cmd} > /dev/null; "
                                         f"echo second=$?; LIST", timeout=900)
    assert "first=2" in run["stdout"] and "second=0" in run["stdout"], run["stderr"][-3000:]
    assert NO_SPACE in run["stderr"] and "Traceback" not in run["stderr"]
    _no_temporaries(listing(run["stdout"], 0))
    assert listing(run["stdout"], 1) == ["./demos", "./demos/ketchup_demo.hdf5"]  # no shards left
