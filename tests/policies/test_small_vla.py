"""Small VLA: tokenizer, model shapes, checkpoints (safetensors + JSON), training and resume.

Runs on a synthetic dataset written in our demo layout, so no simulator is needed.
"""

import json
import shutil

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from glovla import constants as K  # noqa: E402
from glovla.datafile import write_demos  # noqa: E402
from glovla.policies.vla.checkpoint import CheckpointError, load_checkpoint  # noqa: E402
from glovla.policies.vla.data import load_episodes  # noqa: E402
from glovla.policies.vla.model import ModelConfig, SmallVLA, tokenize  # noqa: E402
from glovla.policies.vla.policy import SmallVLAPolicy  # noqa: E402
from glovla.policies.vla.train import TrainConfig, train  # noqa: E402


def _demo(T, rng, gripper_flip):
    acts = np.zeros((T, 7))
    acts[:, 0] = np.linspace(-0.5, 0.5, T)
    acts[:, 6] = np.where(np.arange(T) < gripper_flip, -1.0, 1.0)
    quat = np.tile([1.0, 0, 0, 0], (T, 1))
    return {"actions": acts, "states": rng.normal(size=(T, 10)), "eef_pos": rng.normal(size=(T, 3)),
            "eef_quat": quat, "gripper_qpos": rng.uniform(0, 0.04, (T, 2)), "joint_pos": np.zeros((T, 7)),
            "object_center": np.zeros((T, 3)), "basket_center": np.zeros((T, 3)),
            # the images encode progress through the demo, so the actions are learnable from pixels
            "image": np.broadcast_to(np.linspace(0, 255, T).astype(np.uint8)[:, None, None, None],
                                     (T, 32, 32, 3)).copy(),
            "wrist_image": rng.integers(0, 255, (T, 32, 32, 3), dtype=np.uint8)}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    rng = np.random.default_rng(0)
    path = tmp_path_factory.mktemp("vla") / "toy.hdf5"
    attrs = {"task": "alphabet_soup", "instruction": "pick up the alphabet soup and place it in the basket"}
    demos = [({"init_index": i, "seed": i, "success": True}, _demo(12 + i, rng, 6)) for i in range(3)]
    write_demos(path, attrs, demos)
    return path


def test_tokenizer_is_stable_lowercase_and_padded():
    a = tokenize("Pick up the Ketchup!", 1024, 8)
    assert a == tokenize("pick up the ketchup", 1024, 8)
    assert len(a) == 8 and a[4:] == [0, 0, 0, 0] and all(0 < t < 1024 for t in a[:4])
    assert tokenize("milk", 1024, 8) != tokenize("butter", 1024, 8)


def test_model_maps_two_images_state_and_words_to_a_chunk():
    m = SmallVLA(ModelConfig(image_size=32, horizon=5))
    out = m(torch.rand(2, 3, 32, 32), torch.rand(2, 3, 32, 32), torch.zeros(2, 11), torch.ones(2, 16, dtype=torch.long))
    assert out.shape == (2, 5, 7)
    with pytest.raises(ValueError, match="multiple of 16"):
        ModelConfig(image_size=40)


def test_windows_pad_with_the_demo_last_action(dataset):
    ep = load_episodes([dataset])
    assert len(ep) == 12 + 13 + 14 and ep.instructions == ["pick up the alphabet soup and place it in the basket"]
    w = ep.windows(np.array([10]), 4)  # demo 0 has 12 steps: a_10, a_11, a_11, a_11
    np.testing.assert_array_equal(w[0, :, 0], ep.actions[[10, 11, 11, 11], 0])
    assert ep.state.shape == (39, 8)


def test_held_out_init_states_are_left_out(dataset, tmp_path):
    import h5py

    from glovla.datafile import DemoFileError

    ep = load_episodes([dataset], hold_out_inits=[1])  # demos of 12, 13, 14 steps at init states 0, 1, 2
    assert len(ep) == 12 + 14
    with pytest.raises(DemoFileError, match=r"outside the held-out init states \[0, 1, 2\]"):
        load_episodes([dataset], hold_out_inits=[0, 1, 2])
    bare = tmp_path / "bare.hdf5"
    bare.write_bytes(dataset.read_bytes())
    with h5py.File(bare, "a") as f:
        del f["data/demo_0"].attrs["init_index"]
    assert len(load_episodes([bare])) == 39  # without a hold-out the attribute is not needed
    with pytest.raises(DemoFileError, match="no init_index attribute"):
        load_episodes([bare], hold_out_inits=[1])
    s = train([dataset], tmp_path / "ck", TrainConfig(steps=2, batch_size=4, horizon=4), progress=False,
              hold_out_inits=[2])
    assert s["samples"] == 25 and s["held_out_init_states"] == [2]
    cfg = json.loads((tmp_path / "ck" / "config.json").read_text())
    assert cfg["train"]["held_out_init_states"] == [2]
    assert cfg["train"]["extraction"] is None  # full demos, not clips: no radii for Eq. 12
    clips = tmp_path / "clips.hdf5"  # the same demos as a grasp clip file
    shutil.copy(dataset, clips)
    with h5py.File(clips, "a") as f:
        f["data"].attrs.update({"phase": "grasp", "r_o": 0.2, "r_b": 0.3})
    train([clips], tmp_path / "ck2", TrainConfig(steps=1, batch_size=4, horizon=4), progress=False)
    cfg = json.loads((tmp_path / "ck2" / "config.json").read_text())
    assert cfg["train"]["extraction"] == {"phase": "grasp", "r_o": 0.2, "r_b": 0.3}


def test_index_set_spec():
    from glovla.cli.flags import index_set

    assert index_set("40-49") == list(range(40, 50))
    assert index_set("3,7, 0-1") == [0, 1, 3, 7] and index_set("") == []
    for bad in ("4-2", "x", "-3", "1-"):
        with pytest.raises(ValueError):
            index_set(bad)


def test_training_lowers_the_loss_and_the_checkpoint_round_trips(dataset, tmp_path):
    cfg = TrainConfig(steps=60, batch_size=16, lr=1e-3, warmup=5, horizon=4, ckpt_every=30)
    s = train([dataset], tmp_path / "ck", cfg, progress=False)
    losses = json.loads((tmp_path / "ck" / "train_state.json").read_text())["losses"]
    assert losses[-1][1] < 0.6 * losses[0][1]
    assert (tmp_path / "ck" / "loss.png").stat().st_size > 1000 and s["steps"] == 60
    pol = SmallVLAPolicy(tmp_path / "ck")
    obs = {K.IMAGE: np.zeros((64, 64, 3), np.uint8), K.WRIST_IMAGE: np.zeros((64, 64, 3), np.uint8),  # resized
           K.STATE: np.zeros(8), K.PROMPT: "pick up the alphabet soup and place it in the basket"}
    a = pol.infer(obs)["actions"]
    assert a.shape == (4, 7) and np.all(np.abs(a) <= 1.0)
    model, _ = load_checkpoint(tmp_path / "ck")
    for k, v in model.state_dict().items():
        torch.testing.assert_close(v, pol.model.state_dict()[k])


def test_resumed_training_equals_an_uninterrupted_run(dataset, tmp_path):
    cfg = TrainConfig(steps=8, batch_size=8, horizon=4, ckpt_every=100)
    train([dataset], tmp_path / "a", cfg, progress=False)
    first = train([dataset], tmp_path / "b", cfg, progress=False, stop_at=3)
    assert first["steps"] == 3
    second = train([dataset], tmp_path / "b", cfg, progress=False)
    assert second["resumed_from"] == 3
    # the time per step is over the whole training, both runs (elapsed time is carried over)
    assert second["s_per_step"] == pytest.approx(second["train_s"] / 8, abs=0.05)
    again = train([dataset], tmp_path / "b", cfg, progress=False)  # nothing left to train
    assert again["resumed_from"] == 8 and again["s_per_step"] == pytest.approx(second["s_per_step"], abs=0.05)
    ma, _ = load_checkpoint(tmp_path / "a")
    mb, _ = load_checkpoint(tmp_path / "b")
    for k, v in ma.state_dict().items():
        torch.testing.assert_close(v, mb.state_dict()[k], rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="other data or training settings"):
        train([dataset], tmp_path / "b", TrainConfig(steps=9, batch_size=8, horizon=4), progress=False)


def test_bad_checkpoints_fail_clearly(dataset, tmp_path):
    train([dataset], tmp_path / "c", TrainConfig(steps=2, batch_size=4, horizon=4), progress=False)
    cfg_path = tmp_path / "c" / "config.json"
    cfg = json.loads(cfg_path.read_text())
    cfg["model"]["horizon"] = 6
    cfg_path.write_text(json.dumps(cfg))
    with pytest.raises(CheckpointError, match=r"tensor 'head.4.weight' has shape"):
        load_checkpoint(tmp_path / "c")
    cfg["model"]["horizon"] = 4
    cfg["model"]["state_features"] = "axis_angle"  # normalization stats are for 11 features
    cfg_path.write_text(json.dumps(cfg))
    with pytest.raises(CheckpointError, match="norm state_mean has 11 entries; the model .axis_angle"):
        load_checkpoint(tmp_path / "c")
    cfg["format_version"] = 99
    cfg_path.write_text(json.dumps(cfg))
    with pytest.raises(CheckpointError, match="format_version 99"):
        load_checkpoint(tmp_path / "c")
    with pytest.raises(CheckpointError, match="not a small-VLA checkpoint"):
        load_checkpoint(tmp_path / "nothing")


def test_rot6d_state_features_are_continuous_where_axis_angle_jumps():
    """LIBERO's gripper points down: a rotation of ~pi. Two orientations 4 deg apart on either
    side of pi have axis-angles ~6 apart; their 6D features stay close."""
    from glovla.geometry import axis_angle_from_xyzw
    from glovla.policies.vla.model import state_features

    def state(angle_deg):  # a rotation of angle_deg about a horizontal axis, as the simulator
        u = np.array([0.707, 0.707, 0.0]) / np.linalg.norm([0.707, 0.707, 0.0])  # reports it: w >= 0
        h = np.deg2rad(angle_deg) / 2
        q = np.r_[np.sin(h) * u, np.cos(h)]  # xyzw
        q = q if q[3] >= 0 else -q
        return np.r_[0.1, 0.2, 0.3, axis_angle_from_xyzw(q), 0.04, -0.04]

    a, b = state(178.0), state(182.0)  # 4 deg apart, on either side of pi
    raw_a, raw_b = state_features(a, "axis_angle"), state_features(b, "axis_angle")
    np.testing.assert_array_equal(raw_a, a.astype(np.float32))
    assert np.abs(raw_a - raw_b).max() > 4.0  # the axis flips: (pi - d) u -> -(pi - d) u
    r6_a, r6_b = state_features(a, "rot6d"), state_features(b, "rot6d")
    assert r6_a.shape == (11,)
    assert np.abs(r6_a - r6_b).max() < 0.1
    # a literal rotation: +90 deg about z -> columns (0, 1, 0) and (-1, 0, 0)
    f = state_features(np.array([[1.0, 2.0, 3.0, 0.0, 0.0, np.pi / 2, 0.01, 0.02]]), "rot6d")
    np.testing.assert_allclose(f[0], [1, 2, 3, 0, 1, 0, -1, 0, 0, 0.01, 0.02], atol=1e-6)
    with pytest.raises(ValueError, match="unknown state features"):
        state_features(a, "euler")


def test_checkpoint_configs_written_before_state_features_read_as_axis_angle():
    old = ModelConfig(image_size=32).to_dict()
    del old["state_features"]
    assert ModelConfig.from_dict(old).state_features == "axis_angle"
    assert ModelConfig().state_features == "rot6d"
    assert SmallVLA(ModelConfig.from_dict(old)).state[0].in_features == 8
    assert SmallVLA(ModelConfig(image_size=32)).state[0].in_features == 11


def test_training_records_its_state_features_and_their_normalization(dataset, tmp_path):
    for kind, dim in (("rot6d", 11), ("axis_angle", 8)):
        train([dataset], tmp_path / kind, TrainConfig(steps=2, batch_size=4, horizon=4, state_features=kind),
              progress=False)
        model, cfg = load_checkpoint(tmp_path / kind)
        assert model.cfg.state_features == kind and len(cfg["norm"]["state_mean"]) == dim
        obs = {K.IMAGE: np.zeros((64, 64, 3), np.uint8), K.WRIST_IMAGE: np.zeros((64, 64, 3), np.uint8),
               K.STATE: np.r_[0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.04, -0.04], K.PROMPT: "x"}
        assert SmallVLAPolicy(tmp_path / kind).infer(obs)["actions"].shape == (4, 7)
    with pytest.raises(ValueError, match="state_features must be one of"):
        TrainConfig(state_features="quat")


def test_the_augmentation_recipe_is_stored_in_the_checkpoint_and_reloaded(dataset, tmp_path):
    from glovla.policies.vla.augment import PRESETS
    from glovla.policies.vla.train import augment_config_of

    recipe = PRESETS["robust"].with_overrides(["brightness=0.5,1.5"])
    train([dataset], tmp_path / "r", TrainConfig(steps=2, batch_size=4, horizon=4, augment=recipe), progress=False)
    assert augment_config_of(tmp_path / "r") == recipe
    # resuming with another recipe is another run
    with pytest.raises(ValueError, match="other data or training settings"):
        train([dataset], tmp_path / "r", TrainConfig(steps=3, batch_size=4, horizon=4, augment=PRESETS["plain"]),
              progress=False)
    # a checkpoint from before the recipe had a name: shift only, by its shift_px
    cfg_path = tmp_path / "r" / "config.json"
    cfg = json.loads(cfg_path.read_text())
    tc = cfg["train"]["train_config"]
    del tc["augment"]
    tc["shift_px"] = 3
    cfg_path.write_text(json.dumps(cfg))
    old = augment_config_of(tmp_path / "r")
    assert old.shift_only and old.shift_px == 3


def test_the_plain_recipe_reproduces_the_first_recipe_batches():
    from glovla.policies.vla.augment import PRESETS, augment_batch, shift, to_tensor_images

    imgs = np.random.default_rng(3).integers(0, 255, (6, 32, 32, 3), dtype=np.uint8)
    rng_a, rng_b = np.random.default_rng([0, 7]), np.random.default_rng([0, 7])
    img, wri = augment_batch(imgs, imgs[::-1], rng_a, PRESETS["plain"])
    torch.testing.assert_close(img, to_tensor_images(shift(imgs, rng_b, 4)))
    torch.testing.assert_close(wri, to_tensor_images(shift(imgs[::-1], rng_b, 4)))
    rob, _ = augment_batch(imgs, imgs, np.random.default_rng([0, 7]), PRESETS["robust"])
    assert not torch.allclose(rob, img)


def test_instance_image_norm_is_blind_to_global_gain_and_offset():
    torch.manual_seed(0)
    img, wri = torch.rand(2, 3, 32, 32) * 0.5 + 0.2, torch.rand(2, 3, 32, 32) * 0.5 + 0.2
    args = (torch.zeros(2, 11), torch.ones(2, 16, dtype=torch.long))
    inst = SmallVLA(ModelConfig(image_size=32, horizon=3, image_norm="instance")).eval()
    aff = SmallVLA(ModelConfig(image_size=32, horizon=3)).eval()
    gain = torch.tensor([1.6, 1.2, 0.7]).view(1, 3, 1, 1)  # a brighter, warmer light
    with torch.no_grad():
        torch.testing.assert_close(inst(img * gain + 0.05, wri * 0.5, *args), inst(img, wri, *args),
                                   rtol=1e-4, atol=1e-4)
        assert (aff(img * gain + 0.05, wri * 0.5, *args) - aff(img, wri, *args)).abs().max() > 1e-3
    assert ModelConfig.from_dict({**aff.cfg.to_dict(), "image_norm": "instance"}).image_norm == "instance"
    legacy = aff.cfg.to_dict()
    del legacy["image_norm"]
    assert ModelConfig.from_dict(legacy).image_norm == "affine"  # checkpoints before the field
    with pytest.raises(ValueError, match="image_norm"):
        ModelConfig(image_norm="batch")


def test_a_wrist_only_network_ignores_the_agentview(dataset, tmp_path):
    m = SmallVLA(ModelConfig(image_size=32, horizon=3, cameras=("wrist",))).eval()
    assert not hasattr(m, "agent")
    args = (torch.zeros(1, 11), torch.ones(1, 16, dtype=torch.long))
    wri = torch.rand(1, 3, 32, 32)
    with torch.no_grad():
        torch.testing.assert_close(m(torch.zeros(1, 3, 32, 32), wri, *args), m(torch.rand(1, 3, 32, 32), wri, *args))
        zero = torch.zeros(1, 3, 32, 32)
        assert (m(zero, torch.rand(1, 3, 32, 32), *args) - m(zero, wri, *args)).abs().max() > 1e-4
    train([dataset], tmp_path / "w", TrainConfig(steps=2, batch_size=4, horizon=4, cameras=("wrist",)), progress=False)
    loaded, cfg = load_checkpoint(tmp_path / "w")
    assert loaded.cfg.cameras == ("wrist",) and cfg["model"]["cameras"] == ["wrist"]
    with pytest.raises(ValueError, match="cameras"):
        ModelConfig(cameras=("front",))


def test_shipped_checkpoints_give_the_actions_they_gave_when_trained():
    """The shipped checkpoints (written by an earlier glovla) load and act as before: the actions in
    data/shipped_actions_v1.json were computed by the revision that trained them, on this input
    (``data/shipped_actions.py`` writes them)."""
    import importlib.util
    from pathlib import Path

    here = Path(__file__).resolve().parent
    spec = importlib.util.spec_from_file_location("shipped_actions", here / "data/shipped_actions.py")
    probe = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(probe)
    expected = json.loads((here / "data/shipped_actions_v1.json").read_text())
    got = probe.actions()
    for role in probe.ROLES:
        np.testing.assert_allclose(np.asarray(got[role]), np.asarray(expected[role]), atol=1e-4, err_msg=role)


def test_truncated_or_corrupt_checkpoint_files_name_the_file(dataset, tmp_path):
    src = tmp_path / "c"
    train([dataset], src, TrainConfig(steps=2, batch_size=4, horizon=4, ckpt_every=1), progress=False)
    cases = {"model.safetensors": ("not a readable safetensors file", CheckpointError),
             "config.json": ("not valid JSON", CheckpointError)}
    for name, (match, err) in cases.items():
        for content in (b"", (src / name).read_bytes()[:300], b"\x00\xff" * 50):  # empty, truncated, random
            bad = tmp_path / f"bad-{name}"
            shutil.rmtree(bad, ignore_errors=True)
            shutil.copytree(src, bad)
            (bad / name).write_bytes(content)
            with pytest.raises(err, match=match) as exc:
                load_checkpoint(bad)
            assert str(bad / name) in str(exc.value)
    for name, match in (("train_state.json", "cannot resume from it"),
                        ("optimizer.safetensors", "not a readable safetensors file")):
        bad = tmp_path / f"resume-{name}"
        shutil.rmtree(bad, ignore_errors=True)
        shutil.copytree(src, bad)
        (bad / name).write_bytes((bad / name).read_bytes()[:100])
        with pytest.raises(ValueError, match=match) as exc:
            train([dataset], bad, TrainConfig(steps=2, batch_size=4, horizon=4, ckpt_every=1), progress=False)
        assert name in str(exc.value)


def test_an_out_of_range_action_is_named_by_file_demo_and_step(tmp_path, capsys):
    from glovla.cli import main
    from glovla.datafile import DemoFileError

    rng = np.random.default_rng(1)
    demo = _demo(12, rng, 6)
    demo["actions"][7, 2] = 1.8  # beyond LIBERO's [-1, 1]
    path = tmp_path / "bad.hdf5"
    meta = {"init_index": 0, "seed": 0, "success": True}
    write_demos(path, {"task": "alphabet_soup", "instruction": "pick"}, [(meta, demo)])
    with pytest.raises(DemoFileError, match=r"demo_0/actions: step 7, dimension 2: 1.8 is outside \[-1, 1\]"):
        load_episodes([path])  # what train reads
    for argv in (["demos", "replay", str(path)], ["extract", "--demos", str(path), "--out", str(tmp_path / "c")],
                 ["train", "--data", str(path), "--out", str(tmp_path / "t" / "ck"), "--steps", "2"]):
        assert main(argv) == 2
        assert "step 7, dimension 2" in capsys.readouterr().err
    assert not (tmp_path / "c").exists() and not (tmp_path / "t").exists()  # no debris of failed runs


@pytest.mark.faults
def test_a_kill_between_a_checkpoints_files_still_resumes_to_the_same_weights(dataset, tmp_path):
    """The optimizer file (with the weights and the step) is the checkpoint's commit point: if a
    kill leaves model.safetensors and train_state.json one checkpoint behind it, the resume still
    continues from the newer step and ends where an uninterrupted run does."""
    from safetensors.numpy import load_file

    cfg = TrainConfig(steps=12, batch_size=4, horizon=4, ckpt_every=4, seed=3)
    whole = tmp_path / "whole"
    train([dataset], whole, cfg, progress=False)
    cut = tmp_path / "cut"
    train([dataset], cut, cfg, progress=False, stop_at=4)
    older = {n: (cut / n).read_bytes() for n in ("model.safetensors", "config.json", "train_state.json")}
    train([dataset], cut, cfg, progress=False, stop_at=8)
    for n, b in older.items():  # as if killed right after the step-8 optimizer file was written
        (cut / n).write_bytes(b)
    s = train([dataset], cut, cfg, progress=False)
    assert s["resumed_from"] == 8
    a, b = load_file(str(whole / "model.safetensors")), load_file(str(cut / "model.safetensors"))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.mark.faults
def test_a_resume_sweeps_the_temporaries_a_killed_checkpoint_write_left(dataset, tmp_path):
    """SIGKILL during a checkpoint write leaves that write's temporary file (nothing can remove it
    then); the resumed run removes it and leaves every finished file in place."""
    cfg = TrainConfig(steps=6, batch_size=4, horizon=4, ckpt_every=3)
    out = tmp_path / "ck"
    train([dataset], out, cfg, progress=False, stop_at=3)
    debris = [out / ".model.safetensors.w5vckkqd.safetensors.tmp", out / ".train_state.json.a1b2c3d4.json.tmp",
              out / ".loss.png.zz99yy88.png"]
    for p in debris:
        p.write_bytes(b"half a file")
    (out / "notes.txt").write_text("mine")  # a user's file is not debris
    s = train([dataset], out, cfg, progress=False)
    assert s["resumed_from"] == 3
    assert sorted(p.name for p in out.iterdir()) == ["config.json", "loss.png", "model.safetensors", "notes.txt",
                                                      "optimizer.safetensors", "train_state.json"]


@pytest.mark.faults
def test_a_second_training_into_a_busy_directory_stops_without_touching_it(dataset, tmp_path):
    from glovla.io import StoreLockedError, exclusive_lock

    cfg = TrainConfig(steps=2, batch_size=4, horizon=4)
    out = tmp_path / "ck"
    out.mkdir()
    with exclusive_lock(out, "a run"):  # as another process training into it would hold it
        with pytest.raises(StoreLockedError, match="being written by another glovla process"):
            train([dataset], out, cfg, progress=False)
    assert list(out.iterdir()) == []
    assert train([dataset], out, cfg, progress=False)["steps"] == 2  # free once the other run ended


def _with_masks(src, dst):
    import h5py

    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as f:
        for name in f["data"]:
            obs = f["data"][name]["obs"]
            t, s = obs["agentview_rgb"].shape[:2]
            m = np.zeros((t, s, s), np.uint8)
            m[:, s // 2:] = 1
            obs.create_dataset("agentview_bg", data=m)
            obs.create_dataset("eye_in_hand_bg", data=1 - m)
    return dst


def test_the_background_recipe_trains_on_masked_data_and_names_the_command_otherwise(dataset, tmp_path):
    from glovla.datafile import DemoFileError
    from glovla.policies.vla.augment import PRESETS

    cfg = TrainConfig(steps=2, batch_size=4, horizon=4, augment=PRESETS["robust_bg"])
    with pytest.raises(DemoFileError, match="glovla demos masks"):
        train([dataset], tmp_path / "nomask", cfg, progress=False)
    assert not (tmp_path / "nomask").exists()
    masked = _with_masks(dataset, tmp_path / "masked.hdf5")
    ep = load_episodes([masked], masks=True)
    assert ep.image_bg.shape == ep.image.shape[:3] and ep.wrist_bg.shape == ep.wrist.shape[:3]
    assert ep.image_bg[:, -1].all() and not ep.wrist_bg[:, -1].any()
    assert load_episodes([masked]).image_bg is None  # read only when asked for
    s = train([masked], tmp_path / "bg", cfg, progress=False)
    assert s["steps"] == 2 and np.isfinite(s["final_loss"])


def test_a_run_recorded_before_the_background_fields_resumes(dataset, tmp_path):
    cfg = TrainConfig(steps=4, batch_size=4, horizon=4, ckpt_every=100)
    train([dataset], tmp_path / "old", cfg, progress=False, stop_at=2)
    state_path = tmp_path / "old" / "train_state.json"
    st = json.loads(state_path.read_text())
    for k in ("p_background", "background_alpha"):
        del st["train_config"]["augment"][k]
    state_path.write_text(json.dumps(st))
    assert train([dataset], tmp_path / "old", cfg, progress=False)["resumed_from"] == 2
