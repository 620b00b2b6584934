"""LIBERO-Plus sensor noise (glovla.liberoplus.noise): id table, shapes, randomness, and each corruption's effect."""

import math

import numpy as np
import pytest
from scipy import ndimage

from glovla.liberoplus import noise
from glovla.liberoplus.noise import NOISE_KINDS, UPSTREAM_SIZE, corrupt, noise_kind

# Literal test images, 256 x 256 (UPSTREAM_SIZE) RGB uint8.
_YY, _XX = np.mgrid[0:256, 0:256]
#: 64 px checkerboard (+100) plus gradients: edges to blur and smooth ramps.
TEXTURED = np.stack([
    (((_YY // 64) + (_XX // 64)) % 2) * 100 + _XX // 2,
    (((_YY // 64) + (_XX // 64)) % 2) * 100 + _YY // 2,
    (((_YY // 64) + (_XX // 64)) % 2) * 100 + 60,
], axis=-1).astype(np.uint8)
#: 8 px checkerboard of 40 / 200: texture everywhere, for the glass-blur shuffle.
FINE = np.where(((_YY // 8 + _XX // 8) % 2)[..., None] == 1, 200, 40).repeat(3, axis=2).astype(np.uint8)

RANDOM_KINDS = ("motion_blur", "fog", "glass_blur")


def _ids(kind: str) -> list[int]:
    k = NOISE_KINDS.index(kind)
    return [10 * k + s for s in range(1, 11)]


def _mad(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a.astype(np.float64) - b.astype(np.float64)).mean())


def _skimage_gaussian(x: np.ndarray, sigma: float) -> np.ndarray:
    """What skimage.filters.gaussian(x, sigma, channel_axis=-1) computes (scipy, nearest, truncate 4)."""
    return ndimage.gaussian_filter(x, sigma=(sigma, sigma, 0), mode="nearest", truncate=4.0)


# --- the id table --------------------------------------------------------------------------------


@pytest.mark.parametrize("noise_id, expected", [
    (1, ("motion_blur", 1)), (10, ("motion_blur", 10)), (11, ("gaussian_blur", 1)), (20, ("gaussian_blur", 10)),
    (21, ("zoom_blur", 1)), (35, ("fog", 5)), (41, ("glass_blur", 1)), (50, ("glass_blur", 10)),
])
def test_noise_kind_literal_ids(noise_id, expected):
    assert noise_kind(noise_id) == expected


def test_noise_kind_accepts_numpy_integers():
    assert noise_kind(np.int64(23)) == ("zoom_blur", 3)


@pytest.mark.parametrize("bad", [0, 51, -1, 100, 1.0, True, "3"])
def test_noise_kind_rejects_outside_1_to_50(bad):
    with pytest.raises(ValueError, match="1..50"):
        noise_kind(bad)


def test_corrupt_rejects_bad_images_and_ids():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="1..50"):
        corrupt(FINE, 0, rng)
    with pytest.raises(ValueError, match="uint8"):
        corrupt(FINE.astype(np.float32), 11, rng)
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        corrupt(FINE[..., 0], 11, rng)


def test_severity_tables_have_ten_levels_per_kind():
    assert UPSTREAM_SIZE == 256
    assert set(noise.SEVERITIES) == set(NOISE_KINDS)
    assert all(len(levels) == 10 for levels in noise.SEVERITIES.values())
    # spot checks against LIBERO-Plus, envs/env_wrapper.py
    assert noise.SEVERITIES["motion_blur"][9] == (35, 20)
    assert noise.SEVERITIES["fog"][0] == (0.5, 3)
    assert noise.SEVERITIES["glass_blur"][8] == (2.2, 5, 1)
    # np.arange's float steps sometimes reach the stop, as upstream's do: severity 1 is 1.00 .. 1.11 (12 zooms),
    # severity 6 1.00 .. 1.36 (37); we keep upstream's arange arguments so the lists are the same.
    assert [len(np.arange(*p)) for p in noise.SEVERITIES["zoom_blur"]] == [12, 16, 11, 13, 11, 37, 41, 23, 26, 19]


# --- shapes, dtype, determinism ------------------------------------------------------------------


@pytest.mark.parametrize("kind", NOISE_KINDS)
@pytest.mark.parametrize("shape", [(256, 256, 3), (96, 128, 3)])
def test_shape_dtype_preserved_and_input_untouched(kind, shape):
    image = np.ascontiguousarray(TEXTURED[: shape[0], : shape[1]])
    before = image.copy()
    for noise_id in (_ids(kind)[0], _ids(kind)[-1]):
        out = corrupt(image, noise_id, np.random.default_rng(3))
        assert out.shape == shape and out.dtype == np.uint8
        assert not np.array_equal(out, image)
    np.testing.assert_array_equal(image, before)


@pytest.mark.parametrize("kind", NOISE_KINDS)
def test_same_seed_same_output_and_randomness_only_where_upstream_has_it(kind):
    noise_id = _ids(kind)[4]
    a = corrupt(FINE, noise_id, np.random.default_rng(7))
    b = corrupt(FINE, noise_id, np.random.default_rng(7))
    c = corrupt(FINE, noise_id, np.random.default_rng(8))
    np.testing.assert_array_equal(a, b)
    if kind in RANDOM_KINDS:
        assert not np.array_equal(a, c)
    else:
        np.testing.assert_array_equal(a, c)


# --- severity ------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["motion_blur", "gaussian_blur", "zoom_blur"])
def test_severity_monotone(kind):
    diffs = [_mad(corrupt(TEXTURED, i, np.random.default_rng(0)), TEXTURED) for i in _ids(kind)]
    assert all(b >= a for a, b in zip(diffs, diffs[1:])), diffs
    assert diffs[-1] > diffs[0] + 5, diffs


def test_fog_severity_monotone_until_it_saturates():
    # |fog - clean| = c0 / (max + c0) * |max * plasma - clean|: rising in c0 for one plasma map, but each
    # severity's wibble decay draws a different map, so near saturation (severity 8-10) the order can flip.
    diffs = [np.mean([_mad(corrupt(TEXTURED, i, np.random.default_rng(s)), TEXTURED) for s in range(4)])
             for i in _ids("fog")]
    assert all(b >= a for a, b in zip(diffs[:8], diffs[1:8])), diffs
    assert diffs[-1] > diffs[0] + 20, diffs


def test_glass_blur_severity_monotone_where_the_table_is():
    # LIBERO-Plus's table lowers the iteration count at severity 4 (3 -> 2) and 9 (2 -> 1); between those
    # points sigma, max_delta and iterations never decrease, and there the damage grows.
    diffs = [_mad(corrupt(TEXTURED, i, np.random.default_rng(0)), TEXTURED) for i in _ids("glass_blur")]
    for lo, hi in ((0, 3), (3, 8), (8, 10)):
        seg = diffs[lo:hi]
        assert all(b >= a for a, b in zip(seg, seg[1:])), (lo, hi, diffs)
    assert diffs[-1] > diffs[0] + 3, diffs


# --- Gaussian blur -------------------------------------------------------------------------------


def test_gaussian_blur_is_skimages_formula():
    # upstream: (np.clip(skimage.filters.gaussian(x / 255, sigma, channel_axis=-1), 0, 1) * 255).astype(uint8)
    image = np.ascontiguousarray(TEXTURED[40:104, 40:104])
    for sigma, noise_id in zip(range(1, 11), _ids("gaussian_blur")):
        expected = (np.clip(_skimage_gaussian(image / 255.0, sigma), 0, 1) * 255).astype(np.uint8)
        np.testing.assert_array_equal(corrupt(image, noise_id, np.random.default_rng(0)), expected)


@pytest.mark.parametrize("value", [0, 37, 100, 200, 255])
def test_gaussian_blur_keeps_a_constant_image(value):
    image = np.full((40, 40, 3), value, np.uint8)
    for noise_id in _ids("gaussian_blur"):
        np.testing.assert_array_equal(corrupt(image, noise_id, np.random.default_rng(0)), image)


def test_gaussian_blur_constant_image_within_one_level_like_upstream():
    # Upstream truncates (astype(uint8)) a float that can land just below the integer: 128 -> 127 at sigma 10.
    image = np.full((40, 40, 3), 128, np.uint8)
    out = corrupt(image, 20, np.random.default_rng(0))
    assert np.abs(out.astype(int) - 128).max() <= 1


@pytest.mark.parametrize("sigma", [1, 2, 3])
def test_gaussian_blur_of_a_point_has_variance_sigma_squared(sigma):
    impulse = np.zeros((65, 65, 3), np.uint8)
    impulse[32, 32] = 255
    # float result before quantisation: second moment = sigma^2 per axis (the 4-sigma truncation costs < 0.1 %)
    blurred = noise._gaussian(impulse / 255.0, sigma)[..., 0]
    offset = np.arange(65) - 32
    assert blurred.sum() == pytest.approx(1.0)
    assert (blurred.sum(axis=1) * offset**2).sum() == pytest.approx(sigma**2, rel=2e-3)
    assert (blurred.sum(axis=0) * offset**2).sum() == pytest.approx(sigma**2, rel=2e-3)
    # uint8 result: floor(255 * g(r) g(c)) with g the normalised 1-D kernel of radius round(4 sigma)
    radius = int(4 * sigma + 0.5)
    g = np.exp(-np.arange(-radius, radius + 1) ** 2 / (2.0 * sigma**2))
    g /= g.sum()
    expected = np.zeros((65, 65))
    expected[32 - radius:33 + radius, 32 - radius:33 + radius] = np.floor(255 * np.outer(g, g) + 1e-9)
    out = corrupt(impulse, 10 + sigma, np.random.default_rng(0))
    assert np.abs(out[..., 0] - expected).max() <= 1
    np.testing.assert_array_equal(out[..., 0], out[..., 2])


def test_gaussian_blur_of_a_line_spreads_by_sigma():
    line = np.zeros((65, 65, 3), np.uint8)
    line[32, :] = 255
    offset = np.arange(65) - 32
    for sigma in (1, 2):
        profile = corrupt(line, 10 + sigma, np.random.default_rng(0))[:, 32, 0].astype(float)
        variance = (profile * offset**2).sum() / profile.sum()
        assert variance == pytest.approx(sigma**2, rel=0.12)  # the uint8 floor trims the tails


# --- motion blur ---------------------------------------------------------------------------------


def test_motion_kernel_is_imagemagicks():
    weights, offsets = noise.motion_kernel(5, 2, 0.0)
    assert len(weights) == 11  # 2 * ceil(radius) + 1 taps
    expected = np.exp(-np.arange(11) ** 2 / 8.0)
    np.testing.assert_allclose(weights, expected / expected.sum())
    np.testing.assert_array_equal(offsets, np.stack([np.zeros(11), np.arange(11)], axis=1))
    _, down = noise.motion_kernel(5, 2, 90.0)
    np.testing.assert_array_equal(down, np.stack([np.arange(11), np.zeros(11)], axis=1))
    _, diagonal = noise.motion_kernel(2, 1, 45.0)
    np.testing.assert_array_equal(diagonal, [[0, 0], [1, 1], [1, 1], [2, 2], [3, 3]])  # ceil(x - 0.5)


def test_motion_blur_of_a_point_at_angle_0_is_a_one_sided_row():
    impulse = np.zeros((32, 32, 3), np.uint8)
    impulse[16, 20] = 255
    out = noise.motion_blur(impulse, 5, 2, 0.0)[..., 0]
    w = np.exp(-np.arange(11) ** 2 / 8.0)
    expected = np.zeros((32, 32))
    expected[16, 20 - np.arange(11)] = np.floor(255 * w / w.sum() + 0.5)  # each pixel looks right, 0..10 px
    np.testing.assert_array_equal(out, expected)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_motion_blur_spreads_a_point_along_a_line(seed):
    impulse = np.zeros((128, 128, 3), np.uint8)
    impulse[64, 64] = 255
    out = corrupt(impulse, 7, np.random.default_rng(seed))[..., 0].astype(np.float64)
    rows, cols = np.nonzero(out)
    weight = out[rows, cols]
    pts = np.stack([rows, cols], axis=1).astype(np.float64)
    mean = (pts * weight[:, None]).sum(axis=0) / weight.sum()
    centred = pts - mean
    cov = (centred.T * weight) @ centred / weight.sum()
    small, large = np.linalg.eigvalsh(cov)
    assert math.sqrt(large) > 5 * math.sqrt(max(small, 1e-12))
    assert math.sqrt(large) > 3.0  # px


# --- zoom blur -----------------------------------------------------------------------------------


def test_zoom_per_channel_equals_upstreams_3d_zoom():
    image = np.random.default_rng(0).random((50, 50, 3)).astype(np.float32)
    for factor in np.arange(1, 1.56, 0.03):
        ch = int(np.ceil(50 / float(factor)))
        top = (50 - ch) // 2
        zoomed = ndimage.zoom(image[top:top + ch, top:top + ch], (factor, factor, 1), order=1)
        trim = (zoomed.shape[0] - 50) // 2
        np.testing.assert_array_equal(noise._clipped_zoom(image, factor), zoomed[trim:trim + 50, trim:trim + 50])


@pytest.mark.parametrize("noise_id", [21, 30])
def test_zoom_blur_is_upstreams_formula(noise_id):
    # upstream, on a square image: the mean, in float32, of x and its centre crops zoomed by each factor
    image = np.ascontiguousarray(TEXTURED[32:96, 32:96])
    x = (image / 255.0).astype(np.float32)
    factors = np.arange(*noise.SEVERITIES["zoom_blur"][noise_id - 21])
    total = np.zeros_like(x)
    for factor in factors:
        ch = int(np.ceil(64 / float(factor)))
        top = (64 - ch) // 2
        zoomed = ndimage.zoom(x[top:top + ch, top:top + ch], (factor, factor, 1), order=1)
        trim = (zoomed.shape[0] - 64) // 2
        total += zoomed[trim:trim + 64, trim:trim + 64]
    expected = (np.clip((x + total) / (len(factors) + 1), 0, 1) * 255).astype(np.uint8)
    np.testing.assert_array_equal(corrupt(image, noise_id, np.random.default_rng(0)), expected)


def test_zoom_blur_grows_away_from_the_centre():
    out = corrupt(TEXTURED, 30, np.random.default_rng(0))
    centre = _mad(out[112:144, 112:144], TEXTURED[112:144, 112:144])
    border = np.concatenate([np.abs(out[:32].astype(int) - TEXTURED[:32]).ravel(),
                             np.abs(out[-32:].astype(int) - TEXTURED[-32:]).ravel()]).mean()
    assert border > 2 * centre


# --- fog -----------------------------------------------------------------------------------------


def test_fog_brightens_dark_darkens_bright_and_lowers_contrast():
    image = np.full((256, 256, 3), 20, np.uint8)
    image[:, 128:] = 230
    for noise_id in _ids("fog"):
        out = corrupt(image, noise_id, np.random.default_rng(noise_id)).astype(np.float64)
        assert out[:, :128].mean() > 20 + 5
        assert out[:, 128:].mean() < 230 - 5
        assert out.std() < 0.8 * image.std()
        assert out.max() <= 230  # scaled by max / (max + c0): never brighter than the brightest input


def test_plasma_fractal_is_in_unit_range_and_seeded():
    a = noise.plasma_fractal(64, 2.0, np.random.default_rng(0))
    b = noise.plasma_fractal(64, 2.0, np.random.default_rng(0))
    assert a.shape == (64, 64) and a.min() == 0.0 and a.max() == 1.0
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="power of two"):
        noise.plasma_fractal(48, 2.0, np.random.default_rng(0))


# --- glass blur ----------------------------------------------------------------------------------


def test_upstream_view_swap_is_a_copy():
    # What LIBERO-Plus's `x[h, w], x[h', w'] = x[h', w'], x[h, w]` does on an (H, W, 3) array: the
    # right side holds views, so x[h', w'] gets back its own value.
    x = np.arange(12).reshape(2, 2, 3)
    x[0, 0], x[1, 1] = x[1, 1], x[0, 0]
    np.testing.assert_array_equal(x[0, 0], [9, 10, 11])
    np.testing.assert_array_equal(x[1, 1], [9, 10, 11])


def _sequential_glass_pass(x: np.ndarray, max_delta: int, offsets: np.ndarray) -> None:
    """The upstream loop, pixel by pixel (h and w descending), with its copy semantics."""
    rows = range(min(224, x.shape[0]) - max_delta, max_delta, -1)
    cols = range(min(224, x.shape[1]) - max_delta, max_delta, -1)
    for i, h in enumerate(rows):
        for j, w in enumerate(cols):
            dx, dy = offsets[i, j]
            x[h, w] = x[h + dy, w + dx]


@pytest.mark.parametrize("max_delta, size", [(2, 256), (5, 256), (3, 40)])
def test_glass_shuffle_matches_the_sequential_loop(max_delta, size):
    rng = np.random.default_rng(max_delta)
    image = rng.integers(0, 256, size=(size, size, 3)).astype(np.uint8)
    n = len(noise.glass_shuffle_range(size, max_delta))
    assert n == min(224, size) - 2 * max_delta
    fast, slow = image.copy(), image.copy()
    for _ in range(2):
        offsets = rng.integers(-max_delta, max_delta, size=(n, n, 2))
        assert ((offsets[..., 1] == 0) & (offsets[..., 0] > 0)).any()  # same-row chains are exercised
        noise.glass_shuffle_pass(fast, max_delta, offsets)
        _sequential_glass_pass(slow, max_delta, offsets)
        np.testing.assert_array_equal(fast, slow)
    assert not np.array_equal(fast, image)


@pytest.mark.parametrize("noise_id", [41, 45, 50])
def test_glass_blur_shuffles_only_the_224_px_square(noise_id):
    sigma, max_delta, _ = noise.SEVERITIES["glass_blur"][noise_id - 41]
    out = corrupt(FINE, noise_id, np.random.default_rng(0))
    blurred = (_skimage_gaussian(FINE / 255.0, sigma) * 255).astype(np.uint8)
    pure = (np.clip(_skimage_gaussian(blurred / 255.0, sigma), 0, 1) * 255).astype(np.uint8)
    # The shuffle writes rows/columns d+1 .. 224-d; the second blur carries that int(4 sigma + 0.5) px further.
    edge = 224 - max_delta + 1 + int(4 * sigma + 0.5)
    assert edge <= 230
    np.testing.assert_array_equal(out[edge:], pure[edge:])
    np.testing.assert_array_equal(out[:, edge:], pure[:, edge:])
    assert _mad(out[:200, :200], pure[:200, :200]) > 1.0  # inside, the shuffle shows


def test_glass_shuffle_writes_only_inside_its_band():
    x = FINE.copy()
    rng = np.random.default_rng(0)
    n = len(noise.glass_shuffle_range(256, 4))
    noise.glass_shuffle_pass(x, 4, rng.integers(-4, 4, size=(n, n, 2)))
    changed = np.any(x != FINE, axis=2)
    rows, cols = np.nonzero(changed)
    assert rows.min() >= 5 and cols.min() >= 5
    assert rows.max() <= 220 and cols.max() <= 220
    assert changed.sum() > 1000
