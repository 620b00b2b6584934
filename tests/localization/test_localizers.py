"""Localizers: specs, the noisy error model's seeding, and RGB-D back-projection on a literal camera."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.geometry import camera_to_world, pinhole_intrinsics
from glovla.localization import LocalizerSpecError, make_localizer
from glovla.localization.base import apply_estimate
from glovla.localization.depth import backproject, center_from_points, clean_mask

OBS = {K.OBJECT_CENTER: np.array([0.1, -0.2, 0.05]), K.BASKET_CENTER: np.array([0.0, 0.25, 0.07]),
       K.EEF_POS: np.zeros(3)}


def test_specs_name_their_localizers_and_bad_ones_list_the_forms():
    assert make_localizer(None).spec == "privileged" and make_localizer("privileged").period == 1
    assert make_localizer("noisy:2").spec == "noisy:2" and make_localizer("noisy:2.0").spec == "noisy:2"
    assert make_localizer("depth").period == 8
    assert make_localizer("segmenter://127.0.0.1:8010").spec == "segmenter://127.0.0.1:8010"
    for bad, msg in (("oracle", "valid forms"), ("noisy:x", "number of cm"), ("segmenter://nohost", "HOST:PORT")):
        with pytest.raises(LocalizerSpecError, match=msg):
            make_localizer(bad)
    with pytest.raises(ValueError, match=">= 0"):
        make_localizer("noisy:-1")


def test_noisy_bias_is_fixed_per_episode_seeded_and_scales_with_sigma():
    small, big = make_localizer("noisy:1"), make_localizer("noisy:4")
    small.reset(None, seed=7)
    big.reset(None, seed=7)
    a = [small.localize(OBS, None).object_center - OBS[K.OBJECT_CENTER] for _ in range(400)]
    b = [big.localize(OBS, None).object_center - OBS[K.OBJECT_CENTER] for _ in range(400)]
    np.testing.assert_allclose(np.mean(b, axis=0), 4 * np.mean(a, axis=0), atol=4e-4)  # same direction, x4
    assert np.std(np.asarray(a)[:, 0]) == pytest.approx(0.25 * 0.01, rel=0.2)  # jitter sigma / 4
    again = make_localizer("noisy:1")
    again.reset(None, seed=7)
    np.testing.assert_array_equal(again.localize(OBS, None).object_center, OBS[K.OBJECT_CENTER] + a[0])
    other = make_localizer("noisy:1")
    other.reset(None, seed=8)
    assert not np.allclose(other.localize(OBS, None).object_center, OBS[K.OBJECT_CENTER] + a[0])
    zero = make_localizer("noisy:0")
    zero.reset(None, seed=7)
    np.testing.assert_array_equal(zero.localize(OBS, None).basket_center, OBS[K.BASKET_CENTER])


def test_an_estimate_replaces_the_centers_and_keeps_the_truth():
    est = make_localizer("noisy:3")
    est.reset(None, 0)
    out = apply_estimate(OBS, est.localize(OBS, None))
    np.testing.assert_array_equal(out[K.TRUE_OBJECT_CENTER], OBS[K.OBJECT_CENTER])
    assert not np.allclose(out[K.OBJECT_CENTER], OBS[K.OBJECT_CENTER])
    again = apply_estimate(out, est.localize(out, None))  # truth stays the truth
    np.testing.assert_array_equal(again[K.TRUE_OBJECT_CENTER], OBS[K.OBJECT_CENTER])


def test_backprojection_on_a_literal_camera():
    # a camera at (0, 0, 2) looking straight down (MuJoCo: a camera looks along its -z axis and
    # its y axis is the image's up; here both frames are the world's), 90 deg field of view, 4 x 4 px
    xmat = np.eye(3).reshape(-1)
    t = camera_to_world([0, 0, 2.0], xmat)
    k = pinhole_intrinsics(90.0, 4, 4)
    np.testing.assert_allclose(k, [[2, 0, 2], [0, 2, 2], [0, 0, 1]])
    depth = np.full((4, 4), 2.0)  # the floor z = 0
    pts = backproject(depth, np.ones((4, 4), bool), k, t)
    np.testing.assert_allclose(pts[:, 2], 0.0, atol=1e-12)
    # pixel (u=3, v=0) is right and top of the image: world +x, +y; its center is 1.5 px from the
    # principal point on each axis, at f = 2 px and depth 2 m: 1.5 m
    top_right = pts[3]  # row 0, column 3
    np.testing.assert_allclose(top_right, [1.5, 1.5, 0.0])
    np.testing.assert_allclose(pts.mean(axis=0), [0, 0, 0], atol=1e-12)


def test_clean_mask_drops_the_outline_and_far_pixels():
    depth = np.full((7, 7), 1.0)
    depth[3, 3] = 3.0  # a background pixel inside the mask
    mask = np.zeros((7, 7), bool)
    mask[1:6, 1:6] = True
    m = clean_mask(mask, depth)
    assert m.sum() == 8 and not m[1].any() and not m[3, 3]  # the 3 x 3 interior minus the outlier


def test_a_closed_body_is_pushed_back_along_the_ray_and_an_open_one_is_not():
    front = np.array([[1.0, -0.05, 0.0], [1.0, 0.05, 0.1]])  # a 0.1 m wide front face at x = 1
    cam = np.array([3.0, 0.0, 0.5])
    np.testing.assert_allclose(center_from_points(front, cam, closed=False), [1.0, 0.0, 0.05])
    np.testing.assert_allclose(center_from_points(front, cam, closed=True), [0.975, 0.0, 0.05])
