"""Scene planning without the simulator: which assets, the BDDL edit, placement rules."""

import math

import numpy as np
import pytest

from glovla.challenge import (
    ChallengeScene,
    assets,
    get_scene,
    parse_scene,
    plan_objects,
)
from glovla.challenge.bddl import scene_bddl
from glovla.challenge.placement import PLACEMENT, Footprint, gap_between
from glovla.geometry import Rotation, convex_hull, radial_profile, segment_distance
from glovla.sim import TASKS, get_task

BDDL = """(define (problem LIBERO_Floor_Manipulation)
  (:regions
      (bin_region
          (:target floor)
      )
  )
  (:objects
    ketchup_1 - ketchup
    basket_1 - basket
  )
  (:init
    (On ketchup_1 floor_target_object_region)
  )
  (:goal
    (And (In ketchup_1 basket_1_contain_region))
  )
)
"""


def test_plan_uses_the_right_pools_and_is_deterministic():
    scene = get_scene("hard-06")  # clutter 5, distraction 4, obstruction 3
    for task in TASKS:
        a, b = plan_objects(scene, task), plan_objects(scene, task)
        assert a == b
        roles = [o.role for o in a]
        assert roles == ["obstacle"] * 1 + ["distractor"] * 2 + ["clutter"] * 6  # placement order (levels: 1, 2, 6)
        scene_objects = {t.short_name for t in TASKS} | {"basket"}
        for o in a:
            assert o.category not in scene_objects  # nothing of the task's own kind
            if o.role == "distractor":
                assert o.category in assets.LOOKALIKES[task.short_name]
            if o.role == "obstacle":
                assert assets.OBSTACLES[o.category] <= 0.14
        assert len({o.name for o in a}) == len(a)


def test_obstacle_height_follows_severity():
    heights = []
    for sev in range(1, 6):
        spec = parse_scene({"id": "o-1", "difficulty": "easy", "seed": 5,
                            "perturbations": [{"type": "obstruction", "severity": sev}]})
        level = spec.get("obstruction").params
        hs = set()
        for task in TASKS:
            (o,) = plan_objects(spec, task)
            hs.add(assets.OBSTACLES[o.category])
        assert all(level["min_height"] < h <= level["max_height"] for h in hs)
        heights.append(min(hs))
    assert heights == sorted(heights)  # higher severity, taller obstacle


def test_bddl_keeps_goal_and_appends_objects_last():
    added = plan_objects(get_scene("clutter-2"), get_task("ketchup"))
    out = scene_bddl(BDDL, added)
    assert "(In ketchup_1 basket_1_contain_region)" in out
    objects = out[out.index("(:objects"):out.index("(:init")]
    lines = [ln.strip() for ln in objects.splitlines() if " - " in ln]
    assert lines[:2] == ["ketchup_1 - ketchup", "basket_1 - basket"]  # the task's objects first
    assert lines[2:] == [f"{o.name} - {o.category}" for o in added]
    for i, o in enumerate(added):
        assert f"(On {o.name} floor_glovla_park_{i})" in out
        assert f"(glovla_park_{i}" in out
    assert out.count("(") == out.count(")")
    assert scene_bddl(BDDL, ()) == BDDL


def test_look_depends_on_the_scene_only():
    spec = get_scene("hard-08")  # illumination 5 bright, visual shift 5
    a = ChallengeScene(spec, get_task(0)).look
    b = ChallengeScene(spec, get_task(7)).look
    assert a["light"]["mode"] == "bright" and a["light"]["scale"] == pytest.approx(2.40)
    np.testing.assert_allclose(a["camera"]["shift"], b["camera"]["shift"])
    assert np.linalg.norm(a["camera"]["shift"]) == pytest.approx(0.10)
    assert a["materials"]["retexture"] is True
    assert "light" not in ChallengeScene(get_scene("clutter-1"), get_task(0)).look


def test_geometry_helpers():
    q = (Rotation.about_z(math.pi / 2) * Rotation.about_z(math.pi / 2)).wxyz()
    np.testing.assert_allclose(np.abs(q), [0, 0, 0, 1], atol=1e-12)  # two quarter turns = a half turn
    assert segment_distance(np.array([0.0, 1.0]), np.array([-1.0, 0.0]), np.array([1.0, 0.0])) == pytest.approx(1.0)
    assert segment_distance(np.array([3.0, 0.0]), np.array([-1.0, 0.0]), np.array([1.0, 0.0])) == pytest.approx(2.0)
    assert PLACEMENT["gap_basket"] > 0


def test_assets_tables_are_consistent():
    assert set(assets.LOOKALIKES) == {t.short_name for t in TASKS}
    groceries = {t.short_name for t in TASKS}
    assert not (set(assets.CLUTTER) & groceries)
    assert all(0 < h < 0.15 for h in assets.OBSTACLES.values())


def test_radial_footprint_packs_a_mug_tighter_than_its_circle():
    # a disc of radius 0.04 plus a handle reaching 0.07 along +x
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    disc = 0.04 * np.c_[np.cos(t), np.sin(t)]
    handle = np.c_[np.linspace(0.04, 0.07, 10), np.zeros(10)]
    prof = radial_profile(np.r_[disc, handle], np.zeros(2))
    assert prof.max() == pytest.approx(0.07, abs=1e-3)
    assert prof[36] == pytest.approx(0.04, abs=1e-3)  # toward -x: the disc only
    mug = Footprint(np.zeros(2), 0.07, prof, yaw=0.0)
    bottle = Footprint(np.array([-0.07, 0.0]), 0.02)
    assert gap_between(mug, bottle) == pytest.approx(0.01, abs=1e-3)  # fits on the disc side
    turned = Footprint(np.zeros(2), 0.07, prof, yaw=math.pi)  # handle now toward the bottle
    assert gap_between(turned, bottle) < 0
    circle = Footprint(np.zeros(2), 0.07)
    assert gap_between(circle, bottle) < 0


def test_radial_footprint_of_a_thin_box_covers_its_faces():
    """A box geom gives only its corners; the profile must still reach its faces (hull boundary)."""
    corners = np.array([[sx * 0.014, sy * 0.055] for sx in (-1, 1) for sy in (-1, 1)])
    assert len(convex_hull(np.r_[corners, corners * 0.5])) == 4  # interior points dropped
    prof = radial_profile(corners, np.zeros(2))
    assert prof.min() >= 0.014 - 1e-9  # across the faces: at least the half thickness
    assert prof.max() == pytest.approx(math.hypot(0.014, 0.055), abs=1e-6)
    book = Footprint(np.zeros(2), float(prof.max()), prof, yaw=0.0)
    can = Footprint(np.array([0.04, 0.0]), 0.03)  # 4 cm away across the book's face
    assert gap_between(book, can) < 0  # overlapping: the can would stand in the book
    far = Footprint(np.array([0.04 + 0.06, 0.0]), 0.03)
    assert gap_between(book, far) > 0


def test_radial_profile_falls_back_to_the_circle_outside_the_hull():
    pts = np.array([[0.1, 0.0], [0.2, 0.0], [0.15, 0.05]])
    prof = radial_profile(pts, np.zeros(2))
    np.testing.assert_allclose(prof, np.full(72, 0.2))
