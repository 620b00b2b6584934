"""The approximated LIBERO-Plus axes: seeded draws, LIBERO's own textures, substitutes for new objects."""

import mujoco
import numpy as np
import pytest

from glovla.liberoplus import approx as A

BDDL = """(define (problem LIBERO_Floor_Manipulation)
  (:objects
    butter_1 - butter
    basket_1 - basket
    ketchup_1 - ketchup
    boxed_ink_cartridge__3_1 - boxed_ink_cartridge__3
    bottle_of_alfredo_sauce_1 - bottle_of_alfredo_sauce
    bag_of_yeast_1 bag_of_yeast_2 - bag_of_yeast
  )
  (:init
    (On butter_1 floor_target_object_region)
    (On boxed_ink_cartridge__3_1 floor_add_object_region_8)
    (On bottle_of_alfredo_sauce_1 floor_add_object_region_9)
  )
)"""


def test_new_objects_become_groceries_not_in_the_scene_with_fresh_numbers():
    subs = A.substitutes(BDDL, ["butter", "basket", "ketchup"])
    assert subs == {"boxed_ink_cartridge__3": "alphabet_soup", "bottle_of_alfredo_sauce": "cream_cheese",
                    "bag_of_yeast": "salad_dressing"}
    text, names = A.substitute_bddl(BDDL, subs, {"butter": 1, "ketchup": 1, "basket": 1})
    assert names == {"boxed_ink_cartridge__3_1": "alphabet_soup_1", "bottle_of_alfredo_sauce_1": "cream_cheese_1",
                     "bag_of_yeast_1": "salad_dressing_1", "bag_of_yeast_2": "salad_dressing_2"}
    assert "alphabet_soup_1 - alphabet_soup" in text and "(On cream_cheese_1 floor_add_object_region_9)" in text
    assert "salad_dressing_1 salad_dressing_2 - salad_dressing" in text  # two names on one line
    assert "boxed_ink" not in text and "alfredo" not in text and "yeast" not in text
    assert "butter_1 - butter" in text  # the task's own objects untouched
    # a category already in the scene gets the next number
    text, names = A.substitute_bddl(BDDL, {"boxed_ink_cartridge__3": "ketchup"}, {"ketchup": 1})
    assert A.object_lines(BDDL)[-1] == (["bag_of_yeast_1", "bag_of_yeast_2"], "bag_of_yeast")
    assert names == {"boxed_ink_cartridge__3_1": "ketchup_2"} and "ketchup_2 - ketchup" in text


def test_light_draws_are_seeded_by_the_name_and_in_range():
    a, b = A.sample_light("x_light_1"), A.sample_light("x_light_1")
    assert a["scale"] == b["scale"] and np.array_equal(a["color"], b["color"])
    draws = [A.sample_light(f"x_light_{i}") for i in range(200)]
    scales = np.array([d["scale"] for d in draws])
    lo, hi = A.LIGHT["scale"]
    assert lo <= scales.min() and scales.max() <= hi and scales.std() > 0.1
    assert all(abs(d["color"].mean() - 1) < 1e-12 for d in draws)
    assert 0.3 < np.mean([d["shadows"] for d in draws]) < 0.7
    assert max(d["tilt_rad"] for d in draws) <= np.radians(A.LIGHT["tilt_deg"])


def test_backgrounds_come_from_libero_pools_and_tb_changes_the_wall_too():
    floor = A.pick_background("v_table_3", "table")
    both = A.pick_background("v_tb_3", "tb")
    assert set(floor) == {A.FLOOR_TEXTURE_NAME} and floor[A.FLOOR_TEXTURE_NAME] in A.FLOOR_TEXTURES
    assert set(both) == {A.FLOOR_TEXTURE_NAME, A.WALL_TEXTURE_NAME} and both[A.WALL_TEXTURE_NAME] in A.WALL_TEXTURES
    assert "tile_grigia_caldera_porcelain_floor.png" not in A.FLOOR_TEXTURES  # LIBERO-Object's own floor
    with pytest.raises(ValueError, match="'table' or 'tb'"):
        A.pick_background("v", "wall")


def test_apply_light_scales_from_the_originals_and_is_idempotent():
    raw = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><light pos='0 0 3' dir='0 0 -1' diffuse='0.8 0.8 0.8'/></worldbody></mujoco>")
    orig = A.remember_light(raw)
    light = {"scale": 0.5, "color": np.array([1.2, 1.0, 0.8]), "tilt_axis": np.array([1.0, 0, 0]),
             "tilt_rad": np.radians(30), "shadows": True}
    A.apply_light(raw, orig, light)
    A.apply_light(raw, orig, light)
    np.testing.assert_allclose(raw.light_diffuse[0], [0.48, 0.4, 0.32])
    np.testing.assert_allclose(raw.light_dir[0], [0, np.sin(np.radians(30)), -np.cos(np.radians(30))], atol=1e-12)
    assert bool(raw.light_castshadow[0])


def test_replace_textures_writes_the_model_texture_of_that_size():
    raw = mujoco.MjModel.from_xml_string(
        "<mujoco><asset><texture name='t' type='2d' builtin='flat' width='4' height='2' rgb1='1 1 1'/></asset>"
        "</mujoco>")
    img = np.arange(24, dtype=np.uint8).reshape(2, 4, 3)
    A.replace_textures(raw, None, {"t": img})
    np.testing.assert_array_equal(raw.tex_data[:24], img.reshape(-1))
    with pytest.raises(ValueError, match="2x4x3"):
        A.replace_textures(raw, None, {"t": np.zeros((4, 4, 3), np.uint8)})
    with pytest.raises(KeyError, match="no texture"):
        A.replace_textures(raw, None, {"nope": img})
