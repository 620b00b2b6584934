"""The texture cap: the shrink on literal images, the XML rewrite, and frames of a capped build."""

import mmap
import sys

import numpy as np
import pytest
from PIL import Image

from glovla.sim.textures import (
    box_downscale,
    cap_textures_in_xml,
    linear_to_srgb,
    release_pages,
    shrink_factor,
    srgb_to_linear,
)


@pytest.mark.parametrize("w, h, cap, f", [
    (4096, 4096, 2048, 2), (4096, 4096, 1024, 4), (2048, 2048, 2048, 1), (1270, 1270, 1024, 2), (1275, 1275, 1024, 1),
    (512, 3072, 2048, 2), (4096, 2048, 2048, 2), (1000, 1000, 256, 4),
])
def test_shrink_factor_is_the_smallest_power_of_two_that_divides_and_fits(w, h, cap, f):
    assert shrink_factor(w, h, cap) == f


def test_srgb_round_trip_and_the_mean_is_taken_in_linear_light():
    v = np.linspace(0, 1, 256)
    np.testing.assert_allclose(linear_to_srgb(srgb_to_linear(v)), v, atol=1e-12)
    # black and white side by side: half the light, which sRGB encodes as 188 (not 128)
    img = np.zeros((2, 2, 3), dtype=np.uint8)
    img[:, 1] = 255
    assert box_downscale(img, 2).tolist() == [[[188, 188, 188]]]
    flat = np.full((4, 6, 3), 77, dtype=np.uint8)
    np.testing.assert_array_equal(box_downscale(flat, 2), np.full((2, 3, 3), 77))
    with pytest.raises(ValueError, match="does not divide"):
        box_downscale(np.zeros((6, 6, 3), np.uint8), 4)


def test_the_xml_rewrite_shrinks_2d_png_textures_only_and_caches_the_copy(tmp_path):
    big = np.random.default_rng(0).integers(0, 256, (8, 8, 3), dtype=np.uint8)
    src = tmp_path / "big.png"
    Image.fromarray(big).save(src)
    xml = (f'<mujoco><asset><texture file="{src}" type="2d" name="a"/>'
           f'<texture file="{src}" type="cube" name="b"/>'
           f'<texture builtin="flat" width="512" height="512" name="c"/></asset></mujoco>')
    out = cap_textures_in_xml(xml, 4, tmp_path / "cache")
    files = [part.split('"')[0] for part in out.split('file="')[1:]]
    assert files[1] == str(src)  # a cube texture keeps its file: its faces are laid out in it
    assert files[0] != str(src) and files[0].startswith(str(tmp_path / "cache"))
    np.testing.assert_array_equal(np.asarray(Image.open(files[0])), box_downscale(big, 2))
    assert 'builtin="flat" width="512"' in out
    assert cap_textures_in_xml(xml, 4, tmp_path / "cache") == out  # the cached copy is reused
    assert cap_textures_in_xml(xml, 8, tmp_path / "cache") == xml  # within the cap: unchanged


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="madvise(MADV_DONTNEED) is Linux's")
def test_release_pages_zeroes_the_whole_pages_inside_a_view_and_keeps_its_partial_ends():
    page = mmap.PAGESIZE
    buf = np.full(64 * page, 7, dtype=np.uint8)  # large enough to be its own anonymous mapping
    start = buf.ctypes.data
    lo = 1000 + (-(start + 1000)) % page  # first page boundary inside the view (offset into buf)
    view = buf[1000:1000 + 5 * page + 123]
    n = release_pages(view)
    hi = (start + 1000 + view.nbytes) // page * page - start
    assert n == hi - lo and n >= 4 * page
    assert (buf[lo:hi] == 0).all()  # released pages read as zeros
    assert (buf[:lo] == 7).all() and (buf[hi:] == 7).all()  # nothing outside them touched
    buf[lo:hi] = 9  # and take writes again
    assert (buf[lo:hi] == 9).all()
    assert release_pages(buf[1:page - 1]) == 0  # no whole page inside
    with pytest.raises(ValueError):
        release_pages(buf.reshape(64, page)[:, :10])


@pytest.mark.sim
def test_a_capped_build_renders_within_two_levels_of_robosuites_own(sim):
    """``faithful`` builds the model with the basket's 4096 px texture halved; ``reference`` builds
    it as LIBERO ships it. Frames of the same states differ by at most 2 of 255 levels."""
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    def basket_size(s):
        import mujoco

        m = s.raw_env.env.sim.model._model
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TEXTURE, "basket_1_tex-basket")
        return int(m.tex_width[i]), int(m.tex_height[i])

    with simulator(SimConfig(image_size=64, render_profile="reference")) as ref:
        sim.reset("alphabet_soup", 1)
        ref.reset("alphabet_soup", 1)
        assert basket_size(sim) == (2048, 2048) and basket_size(ref) == (4096, 4096)
        diffs = []
        for _ in range(3):
            a, b = sim.observe(pixels=True), ref.observe(pixels=True)
            for cam in ("image", "wrist_image"):
                diffs.append(np.abs(a[cam].astype(int) - b[cam].astype(int)))
            for s in (sim, ref):
                for _ in range(15):
                    s.step(np.array([0.4, 0.1, -0.5, 0, 0, 0, -1.0]))
        d = np.stack(diffs)
        assert d.max() <= 2 and d.mean() < 0.05
