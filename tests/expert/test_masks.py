"""Background masks of demo files (``glovla demos masks``): aligned with the recorded pixels,
resumable, refused for a file whose pixels the simulator does not reproduce."""

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from glovla.datafile import MASK_KEYS, DemoFileError, simulator_of
from glovla.expert.recording import add_background_masks
from glovla.expert.rollout import generate_demos

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def masked(tmp_path_factory):
    out = tmp_path_factory.mktemp("mdemos")
    path, _ = generate_demos("alphabet_soup", 1, out, image_size=32, seed=3, progress=False)
    path = Path(path)
    pristine = out / "pristine.hdf5"
    shutil.copy(path, pristine)
    summary = add_background_masks(path)
    return path, pristine, summary


def test_masks_are_added_beside_untouched_demo_data(masked):
    path, pristine, s = masked
    assert (s["masked"], s["kept"], s["orientation"]) == (1, 0, "as_rendered")
    assert s["frame_diff_max"] <= 3.0
    with h5py.File(path, "r") as f, h5py.File(pristine, "r") as p:
        g, q = f["data/demo_0"], p["data/demo_0"]
        T = g["actions"].shape[0]
        for key in MASK_KEYS.values():
            m = g[f"obs/{key}"][()]
            assert m.shape == (T, 32, 32) and m.dtype == np.uint8 and set(np.unique(m)) == {0, 1}
        assert np.array_equal(g["actions"][()], q["actions"][()])
        assert np.array_equal(g["obs/agentview_rgb"][()], q["obs/agentview_rgb"][()])
        assert dict(f["data"].attrs) == dict(p["data"].attrs)
        assert set(q["obs"]) | set(MASK_KEYS.values()) == set(g["obs"])
    # most of the agentview is floor and walls; much of the wrist view is the gripper and the target
    assert 0.5 < s["background_fraction"][0] < 0.98 and 0.2 < s["background_fraction"][1] < 0.95


def test_every_object_is_not_background_where_the_camera_sees_it(masked):
    """Each LIBERO object's origin, projected with the camera's calibration, lands on a pixel the
    mask calls foreground (with the columns or rows in the wrong order, 4 of the 7 land on floor)."""
    path = masked[0]
    with h5py.File(path, "r") as f:
        g = f["data/demo_0"]
        state, mask, init = g["states"][0], g["obs/agentview_bg"][0], int(g.attrs["init_index"])
    sim, task, _ = simulator_of(path)
    with sim:
        sim.reset(task, init, warmup=False)
        env = sim.raw_env.env
        env.sim.set_state_from_flattened(state)
        env.sim.forward()
        k, cam_to_world = sim.camera_calibration("agentview", 32)
        origins = {name: np.array(env.sim.data.body_xpos[i]) for name, i in env.obj_body_id.items()}
    assert len(origins) == 7  # the basket and six objects
    for name, c in origins.items():
        p = np.linalg.inv(cam_to_world) @ np.append(c, 1.0)
        u, v = k[0, 0] * p[0] / p[2] + k[0, 2], k[1, 1] * p[1] / p[2] + k[1, 2]  # OpenCV pixel
        assert mask[int(v), 31 - int(u)] == 0, name  # the stored images' 180-degree turn mirrors columns


def test_a_rerun_keeps_what_is_masked(masked):
    path = masked[0]
    before = path.stat().st_mtime_ns
    s = add_background_masks(path)
    assert (s["masked"], s["kept"]) == (0, 1)
    assert path.stat().st_mtime_ns == before  # nothing rewritten


def test_a_file_whose_pixels_are_not_reproduced_is_refused_untouched(masked, tmp_path):
    bad = tmp_path / "alphabet_soup_demo.hdf5"
    shutil.copy(masked[1], bad)
    with h5py.File(bad, "r+") as f:
        img = f["data/demo_0/obs/agentview_rgb"]
        img[...] = np.clip(img[()].astype(int) + 60, 0, 255).astype(np.uint8)
    before = bad.read_bytes()
    with pytest.raises(DemoFileError, match="differs from the recorded frame"):
        add_background_masks(bad)
    assert bad.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["alphabet_soup_demo.hdf5"]  # no temporaries


def test_clips_cut_from_masked_demos_carry_their_masks(masked, tmp_path):
    from glovla.extraction.dataset import extract

    m = extract([masked[0]], tmp_path / "clips", progress=False)
    with h5py.File(masked[0], "r") as f, h5py.File(m["outputs"]["grasp"], "r") as c:
        clip = c["data/demo_0"]
        t0, t1 = int(clip.attrs["t0"]), int(clip.attrs["t1"])
        for key in MASK_KEYS.values():
            assert np.array_equal(clip[f"obs/{key}"][()], f[f"data/demo_0/obs/{key}"][t0:t1])


def test_the_command_masks_files_and_reports_them(masked, tmp_path, capsys):
    import json

    from glovla.cli import main

    f = tmp_path / "alphabet_soup_demo.hdf5"
    shutil.copy(masked[1], f)
    assert main(["demos", "masks", str(f), "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert (row["masked"], row["kept"]) == (1, 0)
    assert row["background_fraction"] == masked[2]["background_fraction"]  # the same masks as the library call
    assert main(["demos", "masks", str(tmp_path / "none.hdf5")]) == 2  # a missing file: one line, exit 2
    assert "no such file" in capsys.readouterr().err
