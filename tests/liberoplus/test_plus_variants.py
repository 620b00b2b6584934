"""LIBERO-Plus variant names parse into one axis and its parameters; bad names say what was expected."""

from collections import Counter

import pytest

from glovla.liberoplus import AXES, VariantNameError, parse_variant, select

B = "pick_up_the_butter_and_place_it_in_the_basket"


@pytest.mark.parametrize("suffix, axis, field, value", [
    ("_view_0_0_100_0_0_initstate_11", "robot_init", "robot_init", 11),
    ("_view_0_0_100_0_0_initstate_0_noise_37", "noise", "noise", 37),
    ("_language_17_view_0_0_100_0_0_initstate_0", "language", "language", 17),
    ("_light_5", "light", "light", 5),
    ("_table_12", "background", "background", 12),
    ("_tb_3", "background", "background", 3),
    ("_add_4", "layout", "added", 4),
    ("_level3_sample2", "layout", "level", 3),
])
def test_each_suffix_names_its_axis_and_value(suffix, axis, field, value):
    v = parse_variant(B + suffix)
    assert (v.base, v.axis, getattr(v, field)) == (B, axis, value)


def test_a_camera_view_keeps_all_five_parameters():
    v = parse_variant(B + "_view_30_15_150_2_350_initstate_0")
    assert v.axis == "camera" and v.robot_init == 0
    c = v.camera
    assert (c.azimuth_deg, c.elevation_deg, c.distance_pct, c.yaw_deg, c.pitch_deg) == (30, 15, 150, 2, 350)
    assert not c.neutral and parse_variant(B + "_view_0_0_100_0_0_initstate_4").camera.neutral


def test_exact_and_approximate_axes():
    assert parse_variant(B + "_level1_sample1").exact and not parse_variant(B + "_add_1").exact
    assert not parse_variant(B + "_light_1").exact and parse_variant(B + "_view_0_0_100_0_0_initstate_0_noise_1").exact
    assert parse_variant(B + "_language_2_view_0_0_100_0_0_initstate_0").bddl_stem == B + "_language_2"
    assert parse_variant(B + "_view_0_0_100_0_0_initstate_3").bddl_stem == B


@pytest.mark.parametrize("name, msg", [
    ("", "non-empty"),
    (B, "not a LIBERO-Plus variant name"),
    (B + "_view_0_0_100_0_0_initstate_0", "exactly one axis"),  # nothing perturbed
    (B + "_view_30_0_100_0_0_initstate_5", "exactly one axis"),  # two at once
    (B + "_view_0_0_100_initstate_0", "not a LIBERO-Plus variant name"),  # a short view
])
def test_bad_names_are_refused_with_the_reason(name, msg):
    with pytest.raises(VariantNameError, match=msg):
        parse_variant(name)


def test_the_object_suite_has_libero_plus_counts_per_axis(plus_data):
    """LIBERO-Plus's own task_classification.json counts for libero_object (its category per name)."""
    variants = select(None, plus_data)
    assert len(variants) == 2518
    assert Counter(v.axis for v in variants) == {
        "camera": 396, "robot_init": 398, "language": 354, "light": 297, "background": 248, "noise": 422,
        "layout": 403}
    assert sum(v.exact for v in variants) == 1765
    assert list(AXES) == ["camera", "robot_init", "language", "light", "background", "noise", "layout"]


def test_select_intersects_axes_with_tasks(plus_data):
    got = select(["noise", "butter"], plus_data)
    assert got and all(v.axis == "noise" and v.base == B for v in got)
    assert len(select(["exact", "milk"], plus_data)) == sum(
        v.exact for v in select(["milk"], plus_data))
    with pytest.raises(KeyError, match="unknown LIBERO-Plus key 'fog'"):
        select(["fog"], plus_data)
