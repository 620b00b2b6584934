"""Multi-object demos are cut per target: each target's part of the demo is a demo of its own.

A hand-built demo of the pair task cream_cheese+alphabet_soup (no simulator): the reference
trajectory of ``test_rules`` (T = 30, indices 5/10/16/18/20/29 worked out by hand) twice in a row,
the second time with target 1 current (``obs/target_index`` 1) and its object elsewhere.
"""

import json

import h5py
import numpy as np
import pytest

from glovla.datafile import DemoFileError
from glovla.extraction.dataset import extract
from glovla.sim import get_task

PAIR = "cream_cheese+alphabet_soup"
OPEN, CLOSE, WIDE, SHUT = -1.0, 1.0, 0.04, 0.01
X = [0.5] * 5 + [0.1] * 5 + [0.0] * 3 + [0.1] * 2 + [0.3] + [0.5] * 2 + [0.9] * 12
A = [OPEN] * 10 + [CLOSE] * 10 + [OPEN] * 10
Q = [WIDE] * 10 + [0.03, 0.015] + [SHUT] * 9 + [WIDE] * 9
SECOND_OBJECT_Y = 0.5  # m: target 1 sits (and the hand works) 0.5 m along y from target 0


def _segment(y: float) -> dict:
    T = len(X)
    eef = np.stack([X, np.full(T, y), np.zeros(T)], axis=1)
    return {"eef": eef, "actions": np.concatenate([np.zeros((T, 6)), np.array(A)[:, None]], axis=1),
            "fingers": np.stack([Q, -np.array(Q)], axis=1),
            "object": np.tile([0.0, y, 0.0], (T, 1)), "basket": np.tile([1.0, y, 0.0], (T, 1))}


def _write(path, target_index=None, task=PAIR):
    segs = [_segment(0.0), _segment(SECOND_OBJECT_Y)]
    cat = {k: np.concatenate([s[k] for s in segs]) for k in segs[0]}
    T = len(cat["eef"])
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs["task"] = task
        g = data.create_group("demo_0")
        g.attrs["init_index"] = 3
        g["actions"] = cat["actions"]
        g["states"] = np.zeros((T, 4))
        g["rewards"] = np.zeros(T)
        g["dones"] = np.zeros(T, dtype=np.uint8)
        o = g.create_group("obs")
        o["ee_pos"] = cat["eef"]
        o["gripper_states"] = cat["fingers"]
        o["object_center"] = cat["object"]
        o["basket_center"] = cat["basket"]
        o["step_id"] = np.arange(T)
        if target_index is not None:
            o["target_index"] = target_index
    return path


def test_each_target_segment_yields_its_own_clips_at_the_hand_computed_steps(tmp_path):
    task = get_task(PAIR)
    src = _write(tmp_path / "pair_demo.hdf5", target_index=np.repeat([0, 1], 30))
    m = extract([src], tmp_path / "clips", progress=False)
    rows = m["demos"]
    assert [r["target"] for r in rows] == list(task.targets)
    assert [r["segment"] for r in rows] == [[0, 30], [30, 60]]
    for r, offset in zip(rows, (0, 30)):  # the reference indices, shifted to demo steps
        assert (r["t_g0"], r["t_gc"], r["t_g1"], r["t_p0"], r["t_pr"], r["t_p1"]) == \
            tuple(v + offset for v in (5, 10, 16, 18, 20, 29))
        assert r["retained"] and r["grasp_len"] == 11 and r["place_len"] == 11
    s = m["summary"]
    assert (s["demos"], s["segments"], s["retained"]) == (1, 2, 2)
    assert s["per_task"][PAIR]["segments"] == 2 and s["per_task"][PAIR]["demos"] == 1
    with h5py.File(tmp_path / "clips/grasp_clips.hdf5", "r") as fg, h5py.File(src, "r") as fs:
        instr = [fg[f"data/demo_{i}"].attrs["instruction"] for i in range(2)]
        assert instr == ["pick up the cream cheese", "pick up the alphabet soup"]
        second = fg["data/demo_1"]
        assert (second.attrs["t0"], second.attrs["t1"]) == (35, 46)
        assert second.attrs["target"] == task.targets[1] and second.attrs["init_index"] == 3
        np.testing.assert_array_equal(second["obs/step_id"][()], np.arange(35, 46))
        np.testing.assert_array_equal(second["obs/ee_pos"][()], fs["data/demo_0/obs/ee_pos"][35:46])
    with h5py.File(tmp_path / "clips/place_clips.hdf5", "r") as fp:
        assert [fp[f"data/demo_{i}"].attrs["instruction"] for i in range(2)] == ["place it in the basket"] * 2
        np.testing.assert_array_equal(fp["data/demo_1/obs/step_id"][()], np.arange(48, 59))
    on_disk = json.loads((tmp_path / "clips/manifest.json").read_text())
    assert on_disk["demos"] == rows


def test_with_one_whole_demo_as_the_object_center_the_second_grasp_is_never_found(tmp_path):
    """Why the cut matters: read as one single-object demo (target 0's center throughout), the
    second pick-up is inside no object region, so only the first target's clips would exist."""
    src = _write(tmp_path / "as_single.hdf5", task="cream_cheese")
    m = extract([src], tmp_path / "clips", progress=False)
    assert len(m["demos"]) == 1 and m["demos"][0]["t_g0"] == 5 and m["demos"][0]["t_p1"] == 29


@pytest.mark.parametrize("target_index, match", [
    (None, "obs/target_index: missing key"),
    (np.repeat([1, 0], 30), "in order"),
    (np.repeat([0, 2], 30), "in order"),
])
def test_a_multi_object_demo_without_usable_target_indices_is_refused(tmp_path, target_index, match):
    src = _write(tmp_path / "bad.hdf5", target_index=target_index)
    with pytest.raises(DemoFileError, match=match):
        extract([src], tmp_path / "clips", progress=False)
    assert not (tmp_path / "clips").exists()
