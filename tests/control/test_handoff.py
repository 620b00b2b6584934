"""The clearance-aware grasp handoff on literal boxes (fingers along world y unless said)."""

import numpy as np
import pytest

from glovla.control.handoff import box_corners_xy, clearance_shift, finger_axis, shift_candidates

Y = np.array([0.0, 1.0])
CREAM = box_corners_xy([-0.04, -0.0215, 0.0], [0.04, 0.0215, 0.018])  # 0.080 x 0.043 m box at the origin
# a tall neighbour at +x beside one fingertip: fingertip (0, -0.05) is 0.024 m from it at s = 0
NEAR = ([0.015, -0.10, 0.0], [0.08, -0.074, 0.076])


def test_no_neighbour_means_no_shift():
    np.testing.assert_array_equal(clearance_shift([0.0, 0.0], Y, CREAM, []), [0.0, 0.0])
    far = [([0.3, 0.3, 0.0], [0.4, 0.4, 0.1])]
    np.testing.assert_array_equal(clearance_shift([0.0, 0.0], Y, CREAM, far), [0.0, 0.0])


def test_a_close_neighbour_slides_the_grasp_point_away_along_the_box():
    shift = clearance_shift([0.0, 0.0], Y, CREAM, [NEAR])
    # n = (-1, 0) for fingers along +y, so s > 0 moves to -x, away from the neighbour at +x
    assert shift[0] < -0.005 and shift[1] == 0.0
    cands = {s: c for s, _, c in shift_candidates([0.0, 0.0], Y, CREAM, [NEAR])}
    assert cands[0.0] == pytest.approx(np.hypot(0.015, 0.024))  # the nearest corner of the neighbour
    assert cands[0.02] > cands[0.0]


def test_a_shift_stays_inside_the_target_footprint():
    narrow = box_corners_xy([-0.012, -0.03, 0.0], [0.012, 0.03, 0.1])  # 2.4 cm across the closing line
    assert [s for s, _, _ in shift_candidates([0.0, 0.0], Y, narrow, [NEAR])] == [0.0]
    np.testing.assert_array_equal(clearance_shift([0.0, 0.0], Y, narrow, [NEAR]), [0.0, 0.0])


def test_the_shift_is_across_the_fingers_whatever_their_heading():
    x = np.array([1.0, 0.0])  # fingers along x (n = (0, 1)); the neighbour beside a fingertip at +y
    near_y = ([-0.10, 0.015, 0.0], [-0.074, 0.08, 0.076])
    cream_t = box_corners_xy([-0.0215, -0.04, 0.0], [0.0215, 0.04, 0.018])
    shift = clearance_shift([0.0, 0.0], x, cream_t, [near_y])
    assert shift[1] < -0.005 and shift[0] == 0.0


def test_finger_axis_is_the_end_effectors_x_axis_in_xy():
    np.testing.assert_allclose(finger_axis([0.0, 0.0, 0.0, 1.0]), [1.0, 0.0])
    s = np.sin(np.pi / 4)
    np.testing.assert_allclose(finger_axis([0.0, 0.0, s, s]), [0.0, 1.0], atol=1e-12)  # yaw 90 deg
    # LIBERO's start: pointing down (180 deg about x) then turned: the axis keeps its xy heading
    np.testing.assert_allclose(finger_axis([1.0, 0.0, 0.0, 0.0]), [1.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="no xy direction"):
        finger_axis([0.0, s, 0.0, s])  # x axis turned onto world -z


def test_the_release_height_lifts_a_tall_carried_object_clear_of_the_rim_and_keeps_z_p_otherwise():
    from glovla.control.handoff import RELEASE_ABOVE_RIM_M, release_height

    assert RELEASE_ABOVE_RIM_M == pytest.approx(0.05)
    # basket center z 0.07, rim 0.141; a carton hanging 0.103 m under the hand
    z = release_height(0.18, 0.07, 0.141, ee_z=0.258, object_bottom_z=0.155)
    assert z == pytest.approx(0.141 + 0.05 + 0.103 - 0.07)  # 0.224: its bottom 5 cm above the rim
    assert release_height(0.18, 0.07, 0.141, 0.258, 0.155, clearance=0.035) == pytest.approx(0.209)
    # a can hanging 0.04 m under the hand: z_p = 0.18 already leaves 0.18 + 0.07 - 0.04 - 0.141 = 6.9 cm
    assert release_height(0.18, 0.07, 0.141, ee_z=0.25, object_bottom_z=0.21) == 0.18


def test_the_estimated_release_height_equals_the_boxed_one_for_objects_that_stood_on_the_support():
    from glovla.control.handoff import release_height, release_height_estimated

    # the carton above: rested with its center at 0.065 (bottom on the floor, z 0), now lifted to
    # 0.22 (bottom 0.155); the basket's center 0.0705 on the floor, so its rim at 0.141
    est = release_height_estimated(0.18, 0.0705, ee_z=0.258, object_center_z=0.22, rest_z=0.065)
    assert est == pytest.approx(release_height(0.18, 0.0705, 0.141, 0.258, 0.155))
    assert est == pytest.approx(0.141 + 0.05 + 0.103 - 0.0705)
    # the same scene on a table 0.9 m up: the same height above the basket center
    assert release_height_estimated(0.18, 0.9705, 1.158, 1.12, 0.965, support_z=0.9) == pytest.approx(est)
    # a support assumed 1 cm too high puts the rim 1 cm lower and the object's bottom 1 cm higher (it
    # hangs 1 cm less): an error in support_z counts twice
    assert release_height_estimated(0.18, 0.0705, 0.258, 0.22, 0.065, support_z=0.01) == pytest.approx(est - 0.02)
    # a can that hangs 4 cm under the hand keeps z_p
    assert release_height_estimated(0.18, 0.0705, ee_z=0.25, object_center_z=0.23, rest_z=0.02) == 0.18
