"""The image augmentation recipe: literal batches in, values checked (no simulator)."""

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from glovla.policies.vla.augment import (  # noqa: E402
    PRESETS,
    AugmentConfig,
    augment,
    get_preset,
    gray,
    procedural_textures,
    rotate_hue,
    shift,
)


def _batch(b=8, s=32, seed=0):
    g = torch.Generator().manual_seed(seed)
    return 0.2 + 0.6 * torch.rand(b, 3, s, s, generator=g)  # away from 0 and 1


def _gen(seed=1):
    return torch.Generator().manual_seed(seed)


def test_brightness_scaled_batch_stays_in_range_and_differs():
    x = _batch()
    cfg = AugmentConfig(p_photometric=1.0, brightness=(2.0, 2.5))
    y = augment(x, _gen(), cfg)
    assert y.shape == x.shape and y.min() >= 0.0 and y.max() <= 1.0
    assert torch.all(y.mean(dim=(1, 2, 3)) > x.mean(dim=(1, 2, 3)) + 0.1)  # every image brighter
    dark = augment(x, _gen(), AugmentConfig(p_photometric=1.0, brightness=(0.4, 0.5)))
    assert torch.all(dark <= x * 0.5 + 1e-6)  # a pure gain: no pixel above half its value
    assert torch.equal(x, _batch())  # the input is not modified


def test_identity_recipe_returns_the_input():
    x = _batch()
    assert torch.equal(augment(x, _gen(), AugmentConfig(shift_px=0)), x)
    assert AugmentConfig().shift_only and not PRESETS["robust"].shift_only


def test_same_seed_same_batch_other_seed_other_batch():
    x, cfg = _batch(), PRESETS["robust"]
    a, b, c = augment(x, _gen(5), cfg), augment(x, _gen(5), cfg), augment(x, _gen(6), cfg)
    assert torch.equal(a, b)
    assert not torch.allclose(a, c)
    assert a.min() >= 0.0 and a.max() <= 1.0


def test_hue_rotation_keeps_gray_and_luma_and_a_full_turn_is_identity():
    x = _batch()
    g = gray(x).expand(-1, 3, -1, -1).contiguous()
    assert torch.allclose(rotate_hue(g, torch.full((8,), 0.3)), g, atol=1e-5)
    y = rotate_hue(x, torch.full((8,), 0.25))
    assert torch.allclose(gray(y), gray(x), atol=1e-5)
    assert (y - x).abs().max() > 0.05
    assert torch.allclose(rotate_hue(x, torch.ones(8)), x, atol=1e-5)


def test_saturation_zero_gives_gray_images():
    x = _batch()
    y = augment(x, _gen(), AugmentConfig(shift_px=0, p_photometric=1.0, saturation=(0.0, 0.0)))
    assert torch.allclose(y[:, 0], y[:, 1], atol=1e-5) and torch.allclose(y[:, 1], y[:, 2], atol=1e-5)


def test_cutout_changes_only_rectangles_within_the_size_range():
    x = torch.full((16, 3, 32, 32), 0.5)
    y = augment(x, _gen(), AugmentConfig(shift_px=0, p_cutout=1.0, cutout_max=1, cutout_size=(0.25, 0.25)))
    changed = (y - x).abs().sum(1) > 1e-6  # (B, S, S)
    for m in changed:
        rows, cols = torch.nonzero(m.any(1)).flatten(), torch.nonzero(m.any(0)).flatten()
        assert len(rows) <= 8 and len(cols) <= 8  # a 0.25 x 32 = 8 px square at most
        assert m.sum() >= 8 * 8 * 0.5  # most of the square differs from gray 0.5
    assert changed.float().mean() < 0.07


def test_blur_smooths_and_noise_adds_variance():
    x = torch.zeros(4, 3, 32, 32)
    x[:, :, :, 16:] = 1.0  # a vertical edge
    y = augment(x, _gen(), AugmentConfig(shift_px=0, p_blur=1.0, blur_sigma_px=(1.0, 1.0)))
    assert 0.1 < float(y[0, 0, 5, 15]) < 0.5 and 0.5 < float(y[0, 0, 5, 16]) < 0.9
    flat = torch.full((4, 3, 32, 32), 0.5)
    z = augment(flat, _gen(), AugmentConfig(shift_px=0, noise_std=0.1))
    assert float(z.std()) > 0.01


def test_rotation_and_zoom_move_content_but_keep_the_center():
    x = torch.zeros(2, 3, 33, 33)
    x[:, :, 16, :] = 1.0  # a horizontal line through the center
    y = augment(x, _gen(), AugmentConfig(shift_px=0, rotate_deg=20.0, zoom=(1.0, 1.0)))
    assert float(y[:, :, 16, 16].min()) > 0.5  # the center stays on the line
    assert (y - x).abs().sum() > 1.0  # but the line turned


def test_textures_are_in_range_and_varied():
    t = procedural_textures(12, 32, _gen())
    assert t.shape == (12, 3, 32, 32) and t.min() >= 0.0 and t.max() <= 1.0
    assert float(t.std(dim=(1, 2, 3)).min()) > 0.01  # no flat texture
    assert float((t[0] - t[1]).abs().mean()) > 0.02


def test_shift_is_the_first_recipe():
    imgs = np.arange(2 * 8 * 8 * 3, dtype=np.uint8).reshape(2, 8, 8, 3)
    rng = np.random.default_rng(0)
    out = shift(imgs, rng, 2)
    ox, oy = np.random.default_rng(0).integers(0, 5, size=(2, 2))
    padded = np.pad(imgs, ((0, 0), (2, 2), (2, 2), (0, 0)), mode="edge")
    assert np.array_equal(out[1], padded[1, oy[1]:oy[1] + 8, ox[1]:ox[1] + 8])


def test_config_round_trips_through_json_and_overrides():
    cfg = PRESETS["robust"]
    again = AugmentConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert again == cfg
    o = cfg.with_overrides(["brightness=0.5,2", "p_blur=0", "cutout_max=3"])
    assert (o.brightness, o.p_blur, o.cutout_max) == ((0.5, 2.0), 0.0, 3)


@pytest.mark.parametrize("bad", [dict(p_blur=1.5), dict(brightness=(0.0, 2.0)), dict(contrast=(1.2, 0.8)),
                                 dict(hue=-0.1), dict(shift_px=-1)])
def test_bad_settings_are_refused(bad):
    with pytest.raises(ValueError):
        AugmentConfig(**bad)


def test_bad_names_are_refused():
    with pytest.raises(ValueError, match="unknown augmentation recipe"):
        get_preset("strong")
    with pytest.raises(ValueError, match="NAME=VALUE"):
        PRESETS["robust"].with_overrides(["brightnes=1,2"])
    with pytest.raises(ValueError, match="LOW,HIGH"):
        PRESETS["robust"].with_overrides(["brightness=2"])
    with pytest.raises(ValueError, match="unknown augmentation settings"):
        AugmentConfig.from_dict({"sharpness": 1.0})
