"""The demo/clip file schema: env_args round trips, older files, bad metadata (no simulator)."""

import json

import h5py
import pytest

from glovla.datafile import DemoFileError, env_args, env_args_of, sim_config_of
from glovla.sim import SimConfig, get_task


def test_env_args_describe_the_simulator_and_the_scene():
    cfg = SimConfig(image_size=96, render_profile="fast")
    args = env_args(get_task("butter"), cfg, scene="hard-03")
    kw = args["env_kwargs"]
    assert args["type"] == "libero" and args["env_name"] == get_task("butter").name
    assert (kw["camera_heights"], kw["camera_widths"], kw["scene"]) == (96, 96, "hard-03")
    assert kw["camera_names"] == ["agentview", "robot0_eye_in_hand"] and kw["control_freq"] == 20
    assert sim_config_of(json.loads(json.dumps(args))) == cfg  # through JSON, as stored


def test_files_from_before_the_sim_config_rebuild_from_the_camera_size():
    old = {"type": "libero", "env_name": "x", "env_kwargs": {"camera_heights": 128, "camera_widths": 128,
                                                              "controller": "OSC_POSE"}}
    assert sim_config_of(old) == SimConfig(image_size=128)
    with pytest.raises(ValueError, match="square"):
        sim_config_of({"env_kwargs": {"camera_heights": 128, "camera_widths": 64}})


def _file(path, **attrs):
    with h5py.File(path, "w") as f:
        g = f.create_group("data")
        for k, v in attrs.items():
            g.attrs[k] = v
    return path


def test_env_args_of_names_the_file_and_the_fault(tmp_path):
    good = _file(tmp_path / "good.hdf5", env_args=json.dumps(env_args(get_task("milk"))))
    assert env_args_of(good)["env_kwargs"]["camera_heights"] == SimConfig().image_size
    with pytest.raises(DemoFileError, match="no.hdf5: data: no env_args"):
        env_args_of(_file(tmp_path / "no.hdf5"))
    with pytest.raises(DemoFileError, match="not JSON"):
        env_args_of(_file(tmp_path / "bad.hdf5", env_args="{oops"))
    with pytest.raises(DemoFileError, match="no env_kwargs"):
        env_args_of(_file(tmp_path / "flat.hdf5", env_args=json.dumps({"type": 1})))
