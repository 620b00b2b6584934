"""The clearance planner on literal boxes, and the hybrid policy following its waypoints."""

import numpy as np
import pytest

from glovla.constants import BASKET_CENTER, EEF_POS, GRIPPER_QPOS, OBJECT_BOUNDS, OBJECT_CENTER, OBSTACLES, PROMPT
from glovla.control import HybridPolicy, TransportConfig
from glovla.control.planning import PlannerConfig, clearance_path, inflate, path_is_free, segment_hits_box

CFG = PlannerConfig(radius=0.05, below=0.05, margin=0.02, z_max=0.45)
#: a 0.13 m tall obstacle halfway between (0, 0) and (0.4, 0)
POST = (np.array([0.18, -0.03, 0.0]), np.array([0.22, 0.03, 0.13]))


def test_slab_test_on_literal_segments():
    lo, hi = np.zeros(3), np.ones(3)
    assert segment_hits_box([-1, 0.5, 0.5], [2, 0.5, 0.5], lo, hi)  # straight through
    assert not segment_hits_box([-1, 1.5, 0.5], [2, 1.5, 0.5], lo, hi)  # beside it
    assert segment_hits_box([-1, -1, -1], [2, 2, 2], lo, hi)  # diagonal through a corner region
    assert not segment_hits_box([-1, 0.5, 0.5], [-0.1, 0.5, 0.5], lo, hi)  # stops short
    assert segment_hits_box([1.0, 1.0, 1.0], [3, 3, 3], lo, hi)  # starts on the boundary
    assert not segment_hits_box([0.5, 0.5, 1.2], [0.6, 0.5, 1.2], lo, hi)  # parallel above the top
    lo2, hi2 = inflate(lo, hi, 0.05, 0.1, 0.02)
    np.testing.assert_allclose(lo2, [-0.07, -0.07, -0.02])
    np.testing.assert_allclose(hi2, [1.07, 1.07, 1.12])  # the hanging column grows the top


def test_a_free_path_is_the_straight_segment_unchanged():
    start, goal = np.array([0.0, 0.2, 0.3]), np.array([0.4, 0.2, 0.25])  # 0.2 m beside the post
    path = clearance_path(start, goal, [POST], CFG)
    assert len(path) == 1 and np.array_equal(path[0], goal)
    assert clearance_path(start, goal, [], CFG)[0] is not None


def test_a_path_through_an_obstacle_is_lifted_over_it_and_then_free():
    start, goal = np.array([0.0, 0.0, 0.12]), np.array([0.4, 0.0, 0.12])
    assert not path_is_free(start, [goal], [POST], CFG)
    path = clearance_path(start, goal, [POST], CFG)
    top = 0.13 + 0.05 + 0.02  # obstacle top + column below the hand + margin
    np.testing.assert_allclose([p[2] for p in path], [top + 0.02, top + 0.02, 0.12])
    np.testing.assert_allclose(path[0][:2], start[:2])
    np.testing.assert_allclose(path[1][:2], goal[:2])
    assert np.array_equal(path[-1], goal)
    assert path_is_free(start, path, [POST], CFG)
    # a carried object hanging 0.15 m under the hand needs more height
    carried = clearance_path(start, goal, [POST], CFG, below=0.15)
    assert carried[0][2] == pytest.approx(0.13 + 0.15 + 0.04)


def test_boxes_around_the_goal_are_ignored_and_the_height_is_capped():
    goal = np.array([0.2, 0.0, 0.16])  # inside the inflated post: a handoff point just above it
    path = clearance_path(np.array([0.0, 0.0, 0.12]), goal, [POST], CFG)
    assert len(path) == 1
    tall = (np.array([0.18, -0.03, 0.0]), np.array([0.22, 0.03, 0.6]))
    capped = clearance_path(np.array([0.0, 0.0, 0.12]), np.array([0.4, 0.0, 0.12]), [tall], CFG)
    assert capped[0][2] == pytest.approx(0.45)


class Still:
    def infer(self, obs):
        return {"actions": np.zeros((8, 7))}

    def reset(self):
        pass


def _obs(eef):
    return {EEF_POS: np.asarray(eef, float), OBJECT_CENTER: np.array([0.4, 0.0, 0.02]),
            BASKET_CENTER: np.array([0.0, 0.3, 0.05]), GRIPPER_QPOS: np.array([0.04, -0.04]), PROMPT: "x",
            OBSTACLES: np.array([np.stack(POST)]), OBJECT_BOUNDS: np.array([[0.38, -0.02, 0.0], [0.42, 0.02, 0.04]])}


def test_the_hybrid_policy_drives_over_the_obstacle_and_hands_off_at_the_same_point():
    straight = HybridPolicy(Still(), Still(), TransportConfig(), "g", "p")
    planned = HybridPolicy(Still(), Still(), TransportConfig(planner="clearance"), "g", "p")
    start = _obs([0.0, 0.0, 0.12])
    for p in (straight, planned):
        p.reset(start)
        p.advance(start)
    a_straight, a_planned = straight.act(start), planned.act(start)
    assert a_straight[0] > 0.9 and a_planned[0] == 0.0 and a_planned[2] == 1.0  # up first, not forward
    assert len(planned.paths) == 1 and planned.paths[0]["mode"] == "app"
    assert straight.paths == []
    # simulate: move the hand by S * action each step; the planned run never enters the inflated post
    eef = np.array([0.0, 0.0, 0.12])
    lo, hi = inflate(*POST, 0.05, 0.05, 0.0)
    for _ in range(200):
        o = _obs(eef)
        planned.advance(o)
        if planned.mode != "app":
            break
        eef = eef + 0.05 * planned.act(o)[:3]
        assert not (np.all(eef >= lo) and np.all(eef <= hi))
    assert planned.mode == "grasp"
    np.testing.assert_allclose(planned.handoffs[0]["target"], [0.4, 0.0, 0.14])  # c_hat + delta_o, unchanged
    with pytest.raises(ValueError, match="planner must be one of"):
        TransportConfig(planner="rrt")


def test_a_moving_target_replans():
    p = HybridPolicy(Still(), Still(), TransportConfig(planner="clearance"), "g", "p")
    o = _obs([0.0, 0.0, 0.12])
    p.reset(o)
    p.advance(o)
    p.act(o)
    p.act(o)
    assert len(p.paths) == 1
    moved = {**o, OBJECT_CENTER: np.array([0.45, 0.0, 0.02])}
    p.act(moved)
    assert len(p.paths) == 2 and p.paths[1]["waypoints"][-1][0] == pytest.approx(0.45)
