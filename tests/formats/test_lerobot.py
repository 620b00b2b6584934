"""LeRobot datasets both ways, without LeRobot: our demo and clip files -> a v3.0 dataset -> our files.

The check against LeRobot's own reader and writer is ``test_lerobot_compat.py`` (``make test-lerobot``).
"""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

pytest.importorskip("pyarrow")
pytest.importorskip("imageio_ffmpeg")

from lerobot_files import LENGTHS, SIZE, write_demo_file  # noqa: E402

from glovla.datafile import DemoFileError  # noqa: E402
from glovla.formats.lerobot import (  # noqa: E402
    ExportConfig,
    LeRobotDatasetReader,
    LeRobotFormatError,
    export_lerobot,
    hdf5_inputs,
    import_lerobot,
)


def test_a_demo_file_round_trips_through_a_lerobot_dataset(tmp_path):
    src = tmp_path / "ketchup_demo.hdf5"
    demos = write_demo_file(src)
    s = export_lerobot([src], tmp_path / "ds", progress=False)
    assert (s["kind"], s["episodes"], s["frames"], s["image_size"]) == ("demos", 3, sum(LENGTHS), SIZE)
    info = json.loads((tmp_path / "ds/meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["total_frames"] == sum(LENGTHS)
    assert info["features"]["observation.state"]["shape"] == [8]
    assert info["features"]["observation.images.image"]["info"]["video.codec"] == "av1"
    stats = json.loads((tmp_path / "ds/meta/stats.json").read_text())
    all_actions = np.concatenate([d["actions"] for d in demos]).astype(np.float32)
    assert np.allclose(stats["action"]["max"], all_actions.max(0)) and stats["action"]["count"] == [sum(LENGTHS)]
    assert np.array(stats["observation.images.image"]["mean"]).shape == (3, 1, 1)

    res = import_lerobot(tmp_path / "ds", tmp_path / "back", progress=False)
    assert res["kind"] == "demos" and [p.rsplit("/", 1)[-1] for p in res["outputs"]] == ["ketchup_demo.hdf5"]
    with h5py.File(res["outputs"][0]) as f:
        assert f["data"].attrs["task"] == "ketchup" and f["data"].attrs["total"] == sum(LENGTHS)
        assert sorted(f["data"]) == ["demo_0", "demo_1", "demo_2"]
        errors = []
        for i, d in enumerate(demos):
            g = f[f"data/demo_{i}"]
            assert (g.attrs["init_index"], g.attrs["seed"], g.attrs["num_samples"]) == (10 + i, 100 + i, LENGTHS[i])
            # float32 in LeRobot's action and state features; our float64 extras exactly
            assert np.array_equal(g["actions"][()], d["actions"].astype(np.float32).astype(np.float64))
            assert np.array_equal(g["obs/ee_pos"][()], d["obs/ee_pos"].astype(np.float32).astype(np.float64))
            for k in ("states", "obs/object_center", "obs/basket_center", "obs/joint_states"):
                assert np.array_equal(g[k][()], d[k]), k
            assert g["rewards"][-1] == 1 and g["dones"][()].tolist() == [0] * (LENGTHS[i] - 1) + [1]
            for cam in ("obs/agentview_rgb", "obs/eye_in_hand_rgb"):
                assert g[cam].shape == d[cam].shape and g[cam].dtype == np.uint8
                errors.append(np.abs(g[cam][()].astype(int) - d[cam]).mean())
    assert max(errors) < 4.0, errors  # AV1 at CRF 30 on smooth frames: a few grey levels


def test_clip_files_come_back_as_clip_files(tmp_path):
    src = tmp_path / "grasp_clips.hdf5"
    write_demo_file(src, lengths=(4, 6), clip_phase="grasp")
    assert export_lerobot([src], tmp_path / "ds", progress=False)["kind"] == "clips"
    reader = LeRobotDatasetReader(tmp_path / "ds")
    assert reader.kind == "clips" and [e.task for e in reader] == ["pick up the ketchup"] * 2
    res = import_lerobot(tmp_path / "ds", tmp_path / "back", progress=False)
    with h5py.File(res["outputs"][0]) as f:
        assert res["outputs"][0].endswith("grasp_clips.hdf5")
        assert f["data"].attrs["phase"] == "grasp" and f["data"].attrs["r_o"] == 0.12
        g = f["data/demo_1"]
        assert (g.attrs["phase"], g.attrs["t0"], g.attrs["t1"], g.attrs["source_demo"]) == ("grasp", 3, 9, "demo_1")
    with pytest.raises(LeRobotFormatError, match="dataset of clips; this command takes demos"):
        hdf5_inputs([tmp_path / "ds"], tmp_path / "work", kind="demos", progress=False)


def test_hdf5_inputs_imports_a_dataset_once_and_passes_files_through(tmp_path):
    src = tmp_path / "ketchup_demo.hdf5"
    write_demo_file(src, lengths=(3, 4))
    export_lerobot([src], tmp_path / "ds", progress=False)
    other = tmp_path / "milk_demo.hdf5"
    first = hdf5_inputs([tmp_path / "ds", other], tmp_path / "work", kind="demos", progress=False)
    assert first[1] == str(other) and first[0].endswith("ketchup_demo.hdf5")
    mtime = (tmp_path / "work").glob("*/ketchup_demo.hdf5").__next__().stat().st_mtime_ns
    assert hdf5_inputs([tmp_path / "ds"], tmp_path / "work", progress=False) == first[:1]
    assert next((tmp_path / "work").glob("*/ketchup_demo.hdf5")).stat().st_mtime_ns == mtime  # not imported again


def test_two_files_keep_their_names_and_tasks(tmp_path):
    a, b = tmp_path / "ketchup_demo.hdf5", tmp_path / "milk_demo.hdf5"
    write_demo_file(a, "ketchup", lengths=(3,))
    write_demo_file(b, "milk", lengths=(4, 5), seed=1)
    s = export_lerobot([a, b], tmp_path / "ds", progress=False)
    assert s["tasks"] == [f"pick up the {t} and place it in the basket" for t in ("ketchup", "milk")]
    reader = LeRobotDatasetReader(tmp_path / "ds")
    assert [len(e.arrays["actions"]) for e in reader] == [3, 4, 5]
    assert reader.task_names() == {0: s["tasks"][0], 1: s["tasks"][1]}
    res = import_lerobot(tmp_path / "ds", tmp_path / "back", progress=False)
    with h5py.File(tmp_path / "back/milk_demo.hdf5") as f:
        assert len(f["data"]) == 2 and f["data"].attrs["task"] == "milk"
    assert len(res["outputs"]) == 2


def test_bad_inputs_say_what_is_wrong(tmp_path):
    demo, clip = tmp_path / "ketchup_demo.hdf5", tmp_path / "grasp_clips.hdf5"
    write_demo_file(demo, lengths=(3,))
    write_demo_file(clip, lengths=(3,), clip_phase="grasp")
    with pytest.raises(LeRobotFormatError, match="mix demo files and clip files"):
        export_lerobot([demo, clip], tmp_path / "ds", progress=False)
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    with pytest.raises(LeRobotFormatError, match="exists and is not an empty directory"):
        export_lerobot([demo], tmp_path / "full", progress=False)
    with pytest.raises(ValueError, match="crf 99"):
        ExportConfig(crf=99)
    export_lerobot([demo], tmp_path / "ds", progress=False)
    assert not list(tmp_path.glob(".ds.tmp-*"))  # the build directory was renamed, nothing left over
    info_path = tmp_path / "ds/meta/info.json"
    info = json.loads(info_path.read_text())
    info_path.write_text(json.dumps({**info, "codebase_version": "v2.1"}))
    with pytest.raises(LeRobotFormatError, match="version v2.1"):
        LeRobotDatasetReader(tmp_path / "ds")
    info["features"].pop("action")
    info_path.write_text(json.dumps(info))
    with pytest.raises(LeRobotFormatError, match="no feature for actions"):
        LeRobotDatasetReader(tmp_path / "ds")
    with pytest.raises(LeRobotFormatError, match="not a LeRobot dataset"):
        LeRobotDatasetReader(tmp_path)


def test_a_failed_export_leaves_nothing(tmp_path):
    bad = tmp_path / "ketchup_demo.hdf5"
    write_demo_file(bad, lengths=(3, 4))
    with h5py.File(bad, "a") as f:
        del f["data/demo_1/obs/eye_in_hand_rgb"]
    with pytest.raises(DemoFileError, match="demo_1/obs/eye_in_hand_rgb: missing key"):
        export_lerobot([bad], tmp_path / "ds", progress=False)
    assert not (tmp_path / "ds").exists() and not list(tmp_path.glob(".ds.tmp-*"))


def test_the_cli_exports_and_imports(tmp_path, capsys):
    from glovla.cli import main

    src = tmp_path / "ketchup_demo.hdf5"
    write_demo_file(src, lengths=(3, 4))
    assert main(["demos", "export", str(src), "--format", "lerobot", "--out", str(tmp_path / "ds"), "--crf", "20",
                 "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert (s["episodes"], s["frames"], s["kind"]) == (2, 7, "demos")
    assert main(["demos", "import", str(tmp_path / "ds"), "--out", str(tmp_path / "back"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["outputs"] == [str(tmp_path / "back" / "ketchup_demo.hdf5")]
    assert main(["demos", "export", str(src), "--out", str(tmp_path / "ds")]) == 2  # exists: an error, no traceback
    assert "exists and is not an empty directory" in capsys.readouterr().err
