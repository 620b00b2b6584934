"""Our LeRobot datasets against LeRobot itself: its ``LeRobotDataset`` loads our export, and our
reader imports a dataset its own writer made. Runs where LeRobot is installed (``make test-lerobot``,
its own environment: LeRobot 0.4.4 needs torch < 2.11); skips elsewhere."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

pytestmark = pytest.mark.lerobot
pytest.importorskip("lerobot")
pytest.importorskip("pyarrow")

from lerobot_files import LENGTHS, SIZE, write_demo_file  # noqa: E402

from glovla.formats.lerobot import export_lerobot, import_lerobot  # noqa: E402
from glovla.sim.tasks import get_task  # noqa: E402


def test_lerobots_dataset_class_loads_our_export(tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    src = tmp_path / "ketchup_demo.hdf5"
    demos = write_demo_file(src)
    export_lerobot([src], tmp_path / "ds", progress=False)
    ds = LeRobotDataset("local/glovla_ketchup", root=tmp_path / "ds", video_backend="pyav")
    assert (ds.num_episodes, ds.num_frames, ds.fps) == (3, sum(LENGTHS), 20)
    assert ds.meta.stats["action"]["mean"].shape == (7,)
    errors, i = [], 0
    for e, d in enumerate(demos):
        for t in range(LENGTHS[e]):
            item = ds[i]
            i += 1
            assert int(item["episode_index"]) == e and int(item["frame_index"]) == t
            assert item["task"] == "pick up the ketchup and place it in the basket"
            assert np.array_equal(item["action"].numpy(), d["actions"][t].astype(np.float32))
            state = np.concatenate([d["obs/ee_pos"][t], d["obs/ee_ori"][t], d["obs/gripper_states"][t]])
            assert np.array_equal(item["observation.state"].numpy(), state.astype(np.float32))
            # LeRobot hands every float feature out as float32 (the file keeps float64: our import reads it)
            assert np.array_equal(item["glovla.sim_state"].numpy(), d["states"][t].astype(np.float32))
            for key, cam in (("observation.images.image", "obs/agentview_rgb"),
                             ("observation.images.image2", "obs/eye_in_hand_rgb")):
                img = item[key].numpy()  # (3, H, W) float in [0, 1]
                assert img.shape == (3, SIZE, SIZE)
                err = [np.abs(img.transpose(1, 2, 0) * 255 - d[cam][s]).mean() for s in range(LENGTHS[e])]
                assert int(np.argmin(err)) == t  # the frame of this time step, not a neighbour
                errors.append(err[t])
    assert max(errors) < 6.0, max(errors)  # AV1 at CRF 30, decoded by LeRobot's pyav backend


def test_our_reader_imports_a_dataset_lerobots_writer_made(tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    features = {"observation.images.image": {"dtype": "video", "shape": (SIZE, SIZE, 3),
                                             "names": ["height", "width", "channels"]},
                "observation.images.image2": {"dtype": "video", "shape": (SIZE, SIZE, 3),
                                              "names": ["height", "width", "channels"]},
                "observation.state": {"dtype": "float32", "shape": (8,), "names": None},
                "action": {"dtype": "float32", "shape": (7,), "names": None}}
    ds = LeRobotDataset.create("local/theirs", fps=20, features=features, root=tmp_path / "theirs",
                               robot_type="panda", use_videos=True)
    src = tmp_path / "src.hdf5"
    demos = write_demo_file(src, lengths=(4, 6))
    tasks = ["milk", "ketchup"]
    for d, task in zip(demos, tasks, strict=True):
        for t in range(len(d["actions"])):
            ds.add_frame({"observation.images.image": d["obs/agentview_rgb"][t],
                          "observation.images.image2": d["obs/eye_in_hand_rgb"][t],
                          "observation.state": np.concatenate([d["obs/ee_pos"][t], d["obs/ee_ori"][t],
                                                               d["obs/gripper_states"][t]]).astype(np.float32),
                          "action": d["actions"][t].astype(np.float32), "task": get_task(task).instruction})
        ds.save_episode()
    ds.finalize()
    res = import_lerobot(tmp_path / "theirs", tmp_path / "ours", progress=False)
    assert sorted(p.rsplit("/", 1)[-1] for p in res["outputs"]) == ["ketchup_demo.hdf5", "milk_demo.hdf5"]
    for d, task in zip(demos, tasks, strict=True):
        with h5py.File(tmp_path / "ours" / f"{task}_demo.hdf5") as f:
            g = f["data/demo_0"]
            assert f["data"].attrs["task"] == task and json.loads(f["data"].attrs["env_args"])["type"] == "libero"
            assert np.array_equal(g["actions"][()], d["actions"].astype(np.float32).astype(np.float64))
            assert np.array_equal(g["obs/gripper_states"][()],
                                  d["obs/gripper_states"].astype(np.float32).astype(np.float64))
            assert "states" not in g  # LeRobot's LIBERO features carry no MuJoCo state
            err = np.abs(g["obs/agentview_rgb"][()].astype(int) - d["obs/agentview_rgb"]).mean()
            assert err < 4.0, err
