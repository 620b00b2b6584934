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


def _textures_all_kinds(n, size, gen):
    """The first recipe's textures: all three kinds computed for every texture, then one picked."""
    import math

    import torch
    from torch.nn import functional as F

    from glovla.policies.vla.augment import _uniform

    ys, xs = torch.meshgrid(torch.linspace(0, 1, size), torch.linspace(0, 1, size), indexing="ij")
    cells = int(torch.randint(2, 9, (1,), generator=gen))
    noise = F.interpolate(torch.rand(n, 3, cells, cells, generator=gen), size=(size, size), mode="bilinear",
                          align_corners=True)
    theta = _uniform(gen, n, 0.0, math.pi)[:, None, None]
    freq = _uniform(gen, n, 2.0, 12.0)[:, None, None]
    phase = _uniform(gen, n, 0.0, 2 * math.pi)[:, None, None]
    u = xs[None] * torch.cos(theta) + ys[None] * torch.sin(theta)
    v = -xs[None] * torch.sin(theta) + ys[None] * torch.cos(theta)
    stripes = 0.5 + 0.5 * torch.sin(2 * math.pi * freq * u + phase)
    checker = (torch.sign(torch.sin(2 * math.pi * freq * u + phase) * torch.sin(2 * math.pi * freq * v)) + 1) / 2
    c0, c1 = torch.rand(n, 3, 1, 1, generator=gen), torch.rand(n, 3, 1, 1, generator=gen)
    kind = torch.randint(0, 3, (n,), generator=gen)[:, None, None, None]
    two_tone = torch.where(kind == 1, stripes[:, None], checker[:, None])
    return torch.where(kind == 0, noise, c0 + (c1 - c0) * two_tone).clamp(0.0, 1.0)


@pytest.mark.parametrize("n", [1, 5, 64])
def test_textures_computed_per_kind_equal_the_first_recipes_bit_for_bit(n):
    """Checkpoints trained before stay reproducible: the same draws, the same pixels."""
    import torch

    for seed in range(40):
        for size in (16, 64):
            a = procedural_textures(n, size, torch.Generator().manual_seed(seed))
            b = _textures_all_kinds(n, size, torch.Generator().manual_seed(seed))
            assert torch.equal(a, b), (seed, size)
    assert torch.equal(procedural_textures(3, 8, _gen()), procedural_textures(3, 8, _gen()))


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


# ------------------------------------------------------------------ background replacement
def _half_mask(b=8, s=32):
    m = torch.zeros(b, 1, s, s)
    m[:, :, s // 2:] = 1.0  # the bottom half is arena (floor), the top half robot and objects
    return m


def test_background_replacement_changes_the_arena_only():
    x, m = _batch(), _half_mask()
    cfg = AugmentConfig(shift_px=0, p_background=1.0, background_alpha=(1.0, 1.0))
    y = augment(x, _gen(), cfg, m)
    keep = m.expand_as(x) < 0.5
    assert torch.equal(y[keep], x[keep])
    changed = (y - x).abs().mean(dim=1)[m[:, 0] > 0.5]
    assert float((changed > 0.02).float().mean()) > 0.8  # nearly every arena pixel is new
    assert y.min() >= 0.0 and y.max() <= 1.0
    # p = 0 leaves every image alone; p = 1 without masks is refused
    assert torch.equal(augment(x, _gen(), AugmentConfig(shift_px=0, p_background=0.0), m), x)
    with pytest.raises(ValueError, match="masks"):
        augment(x, _gen(), cfg)


def test_the_replaced_arena_keeps_the_image_shadows():
    s = 32
    x = torch.full((16, 3, s, s), 0.6)
    x[:, :, 20:30, 2:14] = 0.2  # a shadow on the floor
    m = _half_mask(16, s)
    y = augment(x, _gen(3), AugmentConfig(shift_px=0, p_background=1.0, background_alpha=(1.0, 1.0)), m)
    shadow = gray(y)[:, 0, 22:28, 4:12].mean()
    lit = gray(y)[:, 0, 22:28, 20:28].mean()
    assert float(shadow) < 0.6 * float(lit)


def test_masks_travel_with_their_images_through_the_shift():
    from glovla.policies.vla.augment import augment_batch

    b, s = 6, 32
    img = np.zeros((b, s, s, 3), np.uint8)
    img[:, :12] = (255, 0, 0)  # foreground: pure red, the top rows
    img[:, 12:] = (90, 90, 90)  # arena
    mask = np.zeros((b, s, s), np.uint8)
    mask[:, 12:] = 1
    cfg = AugmentConfig(shift_px=4, p_background=1.0, background_alpha=(1.0, 1.0))
    out, _ = augment_batch(img, img.copy(), np.random.default_rng(0), cfg, masks=(mask, mask.copy()))
    shifted = shift(img, np.random.default_rng(0), 4)  # the same shift draws
    red = np.all(shifted == (255, 0, 0), axis=3)
    got = (out.permute(0, 2, 3, 1).numpy() * 255).round().astype(int)
    assert np.all(got[red] == (255, 0, 0))  # the foreground untouched, wherever the shift moved it
    assert np.abs(got[~red] - 90).mean() > 10  # the arena replaced


def test_a_recipe_without_background_replacement_ignores_masks():
    from glovla.policies.vla.augment import augment_batch

    imgs = np.random.default_rng(3).integers(0, 255, (4, 32, 32, 3), dtype=np.uint8)
    masks = (np.ones((4, 32, 32), np.uint8),) * 2
    a = augment_batch(imgs, imgs, np.random.default_rng(1), PRESETS["robust"])
    b = augment_batch(imgs, imgs, np.random.default_rng(1), PRESETS["robust"], masks=masks)
    assert all(torch.equal(u, v) for u, v in zip(a, b, strict=True))
    with pytest.raises(ValueError, match="glovla demos masks"):
        augment_batch(imgs, imgs, np.random.default_rng(1), PRESETS["robust_bg"])
    assert PRESETS["robust_bg"].needs_masks and not PRESETS["robust"].needs_masks
    # robust_bg is robust plus the background part, nothing else
    assert PRESETS["robust_bg"].with_overrides(["p_background=0"]) == PRESETS["robust"].with_overrides(
        ["background_alpha=0.7,1.0"])


def test_recipes_written_before_background_replacement_read_without_it():
    old = {k: v for k, v in PRESETS["robust"].to_dict().items() if not k.startswith(("p_background", "background"))}
    assert AugmentConfig.from_dict(old) == PRESETS["robust"] and not AugmentConfig.from_dict(old).needs_masks
    for bad in (dict(p_background=1.5), dict(background_alpha=(0.5, 1.2)), dict(background_alpha=(0.9, 0.5))):
        with pytest.raises(ValueError):
            AugmentConfig(**bad)
