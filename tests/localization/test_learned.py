"""The learned localizer without a simulator: lifting on a literal camera, the heatmap decoding, the
checkpoint format, the spec, resumable training and that training learns (synthetic frames)."""

import json
import math

import numpy as np
import pytest

from glovla.geometry import pinhole_intrinsics
from glovla.localization import LocalizerSpecError, make_localizer
from glovla.localization.error import error_table
from glovla.localization.frames import category, project, read_shards, write_shard
from glovla.localization.learned import (
    LocalizerCheckpointError,
    build_model,
    decode,
    lift,
    load_checkpoint,
    predict,
    save_checkpoint,
)
from glovla.localization.train import LocalizerTrainConfig, augment_recipe, train_localizer

torch = pytest.importorskip("torch")


def _camera(size=128):
    """A camera at (1, 0, 1.5) m looking back toward -x, pitched 50 deg down (OpenCV axes)."""
    a = math.radians(50)
    z = np.array([-math.cos(a), 0.0, -math.sin(a)])
    x = np.array([0.0, -1.0, 0.0])
    c2w = np.eye(4)
    c2w[:3, :3] = np.stack([x, np.cross(z, x), z], 1)
    c2w[:3, 3] = [1.0, 0.0, 1.5]
    return pinhole_intrinsics(45.0, size, size), c2w


def test_lift_inverts_project_and_the_image_center_ray_hits_where_the_optical_axis_does():
    k, c2w = _camera()
    pts = np.array([[0.1, 0.2, 0.05], [-0.2, 0.1, 0.3], [0.0, 0.0, 0.0]])
    uv = project(pts, k, c2w)
    np.testing.assert_allclose(lift(uv, pts[:, 2], k, c2w), pts, atol=1e-12)
    # the principal point (64, 64) looks along the optical axis: from (1, 0, 1.5) down 50 deg
    hit = lift(np.array([64.0, 64.0]), np.array(0.0), k, c2w)
    np.testing.assert_allclose(hit, [1.0 - 1.5 / math.tan(math.radians(50)), 0.0, 0.0], atol=1e-12)
    # a point to the camera's right (x_cam = -y_world) projects right of the center
    assert project(np.array([[0.0, -0.2, 0.0]]), k, c2w)[0, 0] > 64
    level = np.eye(4)  # a camera looking along the floor: its center ray never reaches z = 0
    level[:3, :3] = np.stack([[0, -1, 0], [0, 0, -1], [1, 0, 0]], 1)
    level[:3, 3] = [0, 0, 1]
    assert not np.all(np.isfinite(lift(np.array([64.0, 64.0]), np.array(0.0), k, level)))


def test_decode_a_peaked_heatmap_gives_its_cell_center_its_height_and_full_confidence():
    logits = torch.full((1, 2, 32, 32), -30.0)
    logits[0, 0, 10, 20] = 30.0  # class 0: one cell
    logits[0, 1, 5, 5] = logits[0, 1, 5, 6] = 30.0  # class 1: two neighbouring cells
    heights = torch.zeros(1, 2, 32, 32)
    heights[0, 0, 10, 20] = 2.0
    uv, z, conf = decode(logits, heights, 128, z_mean=0.05, z_std=0.01)
    np.testing.assert_allclose(uv[0, 0].numpy(), [20.5 * 4, 10.5 * 4])  # cells of 4 px, centers at +0.5
    np.testing.assert_allclose(uv[0, 1].numpy(), [6.0 * 4, 5.5 * 4])  # halfway between the two
    assert z[0, 0].item() == pytest.approx(0.07) and z[0, 1].item() == pytest.approx(0.05)
    assert conf[0, 0].item() == pytest.approx(1.0) and conf[0, 1].item() == pytest.approx(1.0)
    flat = decode(torch.zeros(1, 1, 32, 32), torch.zeros(1, 1, 32, 32), 128, 0.0, 1.0)[2]
    assert flat.item() == pytest.approx(9 / 1024)  # uniform: the mass of a 3 x 3 box


def _meta(classes, size=32, width=8):
    return {"classes": classes, "size": size, "width": width, "z_mean": 0.05, "z_std": 0.02, "camera": "agentview"}


def test_checkpoint_round_trip_and_bad_checkpoints_say_why(tmp_path):
    torch.manual_seed(0)
    model = build_model(3, 8)
    save_checkpoint(tmp_path / "ck", model, _meta(["a", "b", "basket"]))
    loaded, cfg = load_checkpoint(tmp_path / "ck")
    imgs = np.random.default_rng(0).integers(0, 255, (2, 32, 32, 3), dtype=np.uint8)
    model.eval()
    want = predict(model, cfg, imgs)
    got = predict(loaded, cfg, imgs)
    for a, b in zip(want, got):
        np.testing.assert_array_equal(a, b)
    assert got[0].shape == (2, 3, 2) and got[1].shape == (2, 3)
    with pytest.raises(LocalizerCheckpointError, match="no config.json"):
        load_checkpoint(tmp_path / "nothing")
    bad = json.loads((tmp_path / "ck" / "config.json").read_text())
    (tmp_path / "ck" / "config.json").write_text(json.dumps({**bad, "format": "glovla-small-vla"}))
    with pytest.raises(LocalizerCheckpointError, match="expected 'glovla-localizer'"):
        load_checkpoint(tmp_path / "ck")
    (tmp_path / "ck" / "config.json").write_text(json.dumps({**bad, "classes": ["a"]}))  # 1 class, 3 in the weights
    with pytest.raises(LocalizerCheckpointError, match="cannot load the weights"):
        load_checkpoint(tmp_path / "ck")


def test_learned_specs(tmp_path):
    with pytest.raises(LocalizerSpecError, match="needs a checkpoint directory"):
        make_localizer("learned:")
    with pytest.raises(LocalizerCheckpointError, match="glovla localizer train"):
        make_localizer(f"learned:{tmp_path}")
    save_checkpoint(tmp_path / "ck", build_model(2, 8), _meta(["alphabet_soup", "basket"]))
    loc = make_localizer(f"learned:{tmp_path / 'ck'}")
    assert loc.spec == f"learned:{tmp_path / 'ck'}" and loc.period == 8  # every policy chunk
    assert loc.class_index("alphabet_soup_1") == 0 and loc.class_index("basket_1") == 1
    with pytest.raises(LocalizerSpecError, match="not 'ketchup'"):
        loc.class_index("ketchup_1")


def test_categories_and_the_error_table():
    assert category("alphabet_soup_1") == "alphabet_soup" and category("basket_12") == "basket"
    assert category("milk") == "milk"
    rows = [{"scene": None, "object_error_cm": e, "basket_error_cm": 1.0} for e in (1.0, 2.0, 3.0)]
    rows += [{"scene": "clutter-1", "object_error_cm": 5.0, "basket_error_cm": 2.0}]
    t = error_table(rows)
    assert t["groups"]["clean"]["object_median_cm"] == 2.0 and t["groups"]["clean"]["episodes"] == 3
    assert t["groups"]["clutter"]["object_p95_cm"] == 5.0
    assert t["markdown"].splitlines()[2].startswith("| clean | 3 | 2.0 |")


def test_the_recipe_keeps_the_photometry_and_drops_the_geometry():
    r = augment_recipe("robust")
    assert r.shift_px == 0 and r.rotate_deg == 0 and r.zoom == (1.0, 1.0)
    assert r.p_photometric > 0 and r.brightness[0] < 0.7  # the policies' wide photometric jitter stays


def _synthetic(n=96, size=32, seed=0):
    """Frames with a red and a blue square on gray at random places; their 'centers' are the
    floor points (z = 0.05 and 0.0 m) the square centers' pixels see through a literal camera."""
    rng = np.random.default_rng(seed)
    k, c2w = _camera(size)
    img = np.full((n, size, size, 3), 120, np.uint8)
    center = np.zeros((n, 2, 3))
    for i in range(n):
        for c, (colour, z) in enumerate((((230, 20, 20), 0.05), ((20, 20, 230), 0.0))):
            u, v = rng.uniform(4, size - 4, 2)
            img[i, int(v) - 2:int(v) + 2, int(u) - 2:int(u) + 2] = colour
            center[i, c] = lift(np.array([int(u), int(v)], float), np.array(z), k, c2w)
    return {"image": img, "K": np.repeat(k[None], n, 0), "cam_to_world": np.repeat(c2w[None], n, 0),
            "center": center, "visible": np.ones((n, 2), bool), "task": np.zeros(n, int),
            "classes": np.asarray(["red", "blue"])}


CFG = LocalizerTrainConfig(steps=12, batch=8, width=8, checkpoint_every=4, threads=1, lr=3e-3, augment="plain")


def test_a_killed_training_resumes_to_the_same_weights(tmp_path):
    data = _synthetic(n=24)
    train_localizer(data, tmp_path / "full", CFG, progress=False)
    assert train_localizer(data, tmp_path / "cut", CFG, progress=False, stop_at=6) == {"stopped_at": 6}
    state = json.loads((tmp_path / "cut" / "train_state.json").read_text())
    assert state["step"] == 4  # the last checkpoint before the "kill"
    train_localizer(data, tmp_path / "cut", CFG, progress=False)
    st = pytest.importorskip("safetensors.torch")
    a = st.load_file(str(tmp_path / "full" / "model.safetensors"))
    b = st.load_file(str(tmp_path / "cut" / "model.safetensors"))
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key


def test_a_background_recipe_replaces_the_arena_masks_pixels_only(tmp_path, monkeypatch):
    """robust_bg reads the frames' arena masks: it needs them, gets the batch's own, and the
    pixels it may change are the arena's (the squares, off the arena, reach the network as they were)."""
    from glovla.errors import InvalidValueError
    from glovla.localization import train as lt
    from glovla.policies.vla import augment as aug

    data = _synthetic(n=12)
    cfg = LocalizerTrainConfig(**{**CFG.__dict__, "steps": 3, "augment": "robust_bg"})
    with pytest.raises(InvalidValueError, match="no arena masks"):
        train_localizer(data, tmp_path / "none", cfg, progress=False)
    arena = data["image"][..., 0] == 120  # the grey floor; the two squares are not arena
    data["arena"] = arena
    seen = []
    real = aug.augment

    def spy(x, gen, c, mask=None):
        seen.append((x.clone(), mask.clone()))
        return real(x, gen, c, mask=mask)

    monkeypatch.setattr(aug, "augment", spy)
    train_localizer(data, tmp_path / "bg", cfg, progress=False)
    assert len(seen) == 3
    recipe = lt.augment_recipe("robust_bg")
    for step, (x, mask) in enumerate(seen):
        idx = np.random.default_rng([cfg.seed, step]).integers(0, 12, cfg.batch)
        np.testing.assert_array_equal(mask[:, 0].numpy().astype(bool), arena[idx])
        assert torch.equal(x, torch.from_numpy(data["image"][idx]).permute(0, 3, 1, 2).float() / 255)
        # the background step alone: off the arena nothing changes; on it, some image changed
        gen = torch.Generator().manual_seed(0)
        y = aug._background(x, mask, gen, 1.0, recipe.background_alpha)
        off = ~mask.bool().expand_as(x)
        assert torch.equal(y[off], x[off]) and not torch.equal(y, x)


def test_training_learns_to_find_the_squares(tmp_path):
    data = _synthetic(n=160)
    cfg = LocalizerTrainConfig(steps=250, batch=16, width=8, checkpoint_every=250, threads=1, lr=5e-3, augment="plain")
    first = train_localizer(data, tmp_path / "a", LocalizerTrainConfig(**{**cfg.__dict__, "steps": 1}), progress=False)
    done = train_localizer(data, tmp_path / "b", cfg, progress=False)
    # chance (a uniform heatmap decodes to the frame's middle) is several cm; learned: well below
    assert first["train_error_cm"]["median"] > 4.0
    assert done["train_error_cm"]["median"] < 0.5 * first["train_error_cm"]["median"]


def test_shards_round_trip_and_must_share_their_classes(tmp_path):
    data = _synthetic(n=4)
    write_shard(tmp_path / "a.npz", data)
    write_shard(tmp_path / "b.npz", data)
    both = read_shards([tmp_path / "a.npz", tmp_path / "b.npz"])
    assert both["image"].shape[0] == 8 and list(both["classes"]) == ["red", "blue"]
    write_shard(tmp_path / "c.npz", {**data, "classes": np.asarray(["x", "y"])})
    with pytest.raises(ValueError, match="differ"):
        read_shards([tmp_path / "a.npz", tmp_path / "c.npz"])
    assert not list(tmp_path.glob(".*tmp"))


def test_the_heatmap_loss_is_lowest_for_a_heatmap_peaked_at_the_target():
    from glovla.localization.train import heatmap_ce

    uv = torch.tensor([[[82.0, 42.0]]])  # the center of cell (row 10, col 20) of a 32 x 32 map on 128 px
    rows, cols = torch.meshgrid(torch.arange(32.0), torch.arange(32.0), indexing="ij")
    right = (-0.5 * ((rows - 10) ** 2 + (cols - 20) ** 2)).view(1, 1, 32, 32)  # the target's own log-Gaussian
    wrong = (-0.5 * ((rows - 20) ** 2 + (cols - 10) ** 2)).view(1, 1, 32, 32)
    flat = heatmap_ce(torch.zeros(1, 1, 32, 32), uv, 128)
    assert heatmap_ce(right, uv, 128) < flat < heatmap_ce(wrong, uv, 128)
    assert flat.item() == pytest.approx(math.log(1024), rel=1e-6)  # uniform: log of the cell count


def test_the_depth_check_keeps_a_center_near_the_surface_and_moves_one_far_behind_it():
    from glovla.localization.learned import BEHIND_SURFACE_M, depth_checked

    k, c2w = _camera()
    obj = np.array([0.2, 0.05, 0.25])  # a carried object, well above the floor
    uv = project(obj[None], k, c2w)[0]
    z_obj = float((np.linalg.inv(c2w) @ np.r_[obj, 1.0])[2])
    depth = np.full((128, 128), z_obj)  # its visible surface at its own depth
    np.testing.assert_allclose(depth_checked(obj, uv, depth, k, c2w), obj)  # believed
    wrong = lift(uv, np.array(0.08), k, c2w)  # the same pixel lifted at a floor-level height
    fixed = depth_checked(wrong, uv, depth, k, c2w)
    assert np.linalg.norm(wrong - obj) > 0.1
    assert np.linalg.norm(fixed - obj) == pytest.approx(BEHIND_SURFACE_M, rel=0.3)  # on the ray, just behind
    np.testing.assert_allclose(project(fixed[None], k, c2w)[0], uv, atol=1e-9)  # the same pixel
    far = np.full((128, 128), 10.0)  # background behind the pixel: the lifted center stands
    np.testing.assert_allclose(depth_checked(wrong, uv, far, k, c2w), wrong)


def test_frames_made_before_the_camera_settings_existed_are_still_reused(tmp_path, monkeypatch):
    """A frames.json without ``camera_shift_m`` / ``camera_turn_deg`` was made with the randomized
    look's 0.02 m / 2 deg: the defaults match it; other values are refused."""
    import dataclasses
    import json

    from glovla.errors import InvalidValueError
    from glovla.localization import frames as fr
    from glovla.localization import train as lt

    old_cfg = {k: v for k, v in dataclasses.asdict(fr.FrameConfig()).items()
               if k not in ("camera_shift_m", "camera_turn_deg")}
    classes = fr.suite_classes([0])
    (tmp_path / "frames").mkdir()
    (tmp_path / "frames/frames.json").write_text(json.dumps(
        {"config": old_cfg, "classes": classes, "tasks": ["alphabet_soup"]}))
    monkeypatch.setattr(lt.fr, "read_shards", lambda paths: (_ for _ in ()).throw(RuntimeError("reused")))
    monkeypatch.setattr("glovla.parallel.run_jobs", lambda fn, jobs, workers=1: iter(()))
    with pytest.raises(RuntimeError, match="reused"):  # got past the settings check to the frames
        lt.run(tmp_path, ["alphabet_soup"], fr.FrameConfig(), lt.LocalizerTrainConfig(), progress=False)
    with pytest.raises(InvalidValueError, match="other settings"):
        lt.run(tmp_path, ["alphabet_soup"], fr.FrameConfig(camera_shift_m=0.1), lt.LocalizerTrainConfig(),
               progress=False)
