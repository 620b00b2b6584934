"""Demo files: generation (atomic, successful demos only), info, replay fidelity, bad files."""

import json
import shutil

import h5py
import numpy as np
import pytest

from glovla.datafile import DemoFileError, open_demos, read_demo
from glovla.expert.recording import info, replay
from glovla.expert.rollout import generate_demos

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def demo_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    path, results = generate_demos("alphabet_soup", 2, out, image_size=32, seed=3, progress=False)
    return path, results


def test_generate_writes_the_libero_layout(demo_file):
    path, results = demo_file
    s = info(path)
    assert s["demos"] == 2 and s["successes"] == 2 and s["task"] == "alphabet_soup"
    assert s["image_size"] == [32, 32] and s["has_centers"]
    assert s["expert_config"]["max_grasp_depth_m"] == 0.02  # the expert's settings travel with the demos
    with h5py.File(path, "r") as f:
        data = f["data"]
        assert json.loads(data.attrs["env_args"])["env_kwargs"]["controller"] == "OSC_POSE"
        assert "(:goal" in data.attrs["bddl_file_content"]
        g = data["demo_0"]
        T = g.attrs["num_samples"]
        assert g["actions"].shape == (T, 7) and g["states"].shape[0] == T
        assert g["obs/agentview_rgb"].shape == (T, 32, 32, 3) and g["obs/agentview_rgb"].compression == "gzip"
        for k, w in [("ee_pos", 3), ("ee_ori", 3), ("gripper_states", 2), ("joint_states", 7),
                     ("object_center", 3), ("basket_center", 3)]:
            assert g[f"obs/{k}"].shape == (T, w), k
        assert g["dones"][-1] == 1 and g["rewards"][-1] == 1.0
        assert data.attrs["total"] == sum(data[n].attrs["num_samples"] for n in ("demo_0", "demo_1"))
    # only the output file is left behind: no shards, no temporaries
    assert sorted(p.name for p in __import__("pathlib").Path(path).parent.iterdir()) == ["alphabet_soup_demo.hdf5"]


def test_replay_reproduces_the_recorded_states(demo_file, sim):
    rep = replay(demo_file[0], sim=sim)
    assert rep["all_ok"]
    assert all(r["max_state_error"] == 0.0 and r["success"] for r in rep["demos"])


def test_the_file_rebuilds_the_simulator_it_was_recorded_in(demo_file):
    from glovla.datafile import simulator_of

    sim, task, scene = simulator_of(demo_file[0])
    with sim:
        assert (sim.config.image_size, task.short_name, scene) == (32, "alphabet_soup", None)
        rep = replay(demo_file[0], sim=sim)  # and the demos replay in it exactly
    assert rep["all_ok"] and all(r["max_state_error"] == 0.0 for r in rep["demos"])


def test_replay_detects_tampered_actions(demo_file, sim, tmp_path):
    bad = tmp_path / "tampered.hdf5"
    shutil.copy(demo_file[0], bad)
    with h5py.File(bad, "r+") as f:
        a = f["data/demo_1/actions"]
        a[20:40, 2] = np.clip(a[20:40, 2] + 0.5, -1, 1)
    rep = replay(bad, sim=sim)
    assert not rep["all_ok"]
    assert rep["demos"][0]["ok"] and not rep["demos"][1]["ok"]
    assert rep["demos"][1]["max_state_error"] > 1e-3


def test_missing_keys_and_bad_values_name_file_demo_and_key(demo_file, tmp_path):
    bad = tmp_path / "bad.hdf5"
    shutil.copy(demo_file[0], bad)
    with h5py.File(bad, "r+") as f:
        del f["data/demo_0/states"]
        f["data/demo_1/actions"][3, 0] = np.nan
        short = f["data/demo_1/obs/basket_center"][:3]
        del f["data/demo_1/obs/basket_center"]
        f["data/demo_1/obs/basket_center"] = short
    with open_demos(bad) as f:
        with pytest.raises(DemoFileError, match=r"bad.hdf5: demo_0/states: missing key"):
            read_demo(f, "demo_0")
        with pytest.raises(DemoFileError, match=r"demo_1/actions: non-finite"):
            read_demo(f, "demo_1")
        with pytest.raises(DemoFileError, match=r"demo_1/obs/basket_center: length 3 differs"):
            read_demo(f, "demo_1", keys=("basket_center",))


def test_truncated_file_is_a_clear_error(demo_file, tmp_path):
    bad = tmp_path / "trunc.hdf5"
    raw = open(demo_file[0], "rb").read()
    bad.write_bytes(raw[: len(raw) // 3])
    with pytest.raises(DemoFileError, match="truncated or corrupt"):
        info(bad)


def test_unwritable_output_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises((FileExistsError, NotADirectoryError, FileNotFoundError)):
        generate_demos("alphabet_soup", 1, blocker / "sub", image_size=32, progress=False)

