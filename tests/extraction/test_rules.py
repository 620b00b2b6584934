"""Clip rules of Sec. III-B on hand-built trajectories whose indices are worked out by hand.

Every demo moves the end effector along x: eef = (x, 0, 0); the object sits at the origin and the
basket at (1, 0, 0), so d_o = |x| and d_b = |1 - x|. With the default radii 0.20 m, x = 0.1 or 0 is
inside the object region, x = 0.9 inside the basket region, x = 0.3 and 0.5 outside both.
Gripper actions use LIBERO's sign (-1 open, +1 close); the two fingers sit at (q, -q).
"""

import json
import math

import numpy as np
import pytest

from glovla.extraction import ClipIndices, ExtractionConfig, distances, extract_clip_indices

OPEN, CLOSE = -1.0, 1.0
WIDE, SHUT = 0.04, 0.01  # finger aperture, m: observed open (>= 0.02) and observed closed


def extract(x, a, q, config=None):
    config = config or ExtractionConfig()
    x, a, q = (np.asarray(v, dtype=float) for v in (x, a, q))
    assert len(x) == len(a) == len(q), "test demo is malformed"
    eef = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    fingers = np.stack([q, -q], axis=1)
    return extract_clip_indices(eef, a, fingers, np.zeros(3), np.array([1.0, 0.0, 0.0]), config)


# The reference demo, T = 30:
#   t  0-4   far (x 0.5), open             t 15     exits the object region (x 0.3)
#   t  5-9   in object region (x 0.1), open t 16-17  transport (x 0.5)
#   t 10-12  at the object (x 0), close     t 18-19  in basket region (x 0.9), holding
#   t 13-14  lifting, still inside (x 0.1)  t 20-29  in basket region, release commanded at t 20
X = [0.5] * 5 + [0.1] * 5 + [0.0] * 3 + [0.1] * 2 + [0.3] + [0.5] * 2 + [0.9] * 12
A = [OPEN] * 10 + [CLOSE] * 10 + [OPEN] * 10
Q = [WIDE] * 10 + [0.03, 0.015] + [SHUT] * 9 + [WIDE] * 9


def test_reference_demo_yields_the_hand_computed_indices():
    c = extract(X, A, Q)
    assert (c.t_g0, c.t_gc, c.t_g1, c.t_p0, c.t_pr, c.t_p1) == (5, 10, 16, 18, 20, 29)
    assert c.T == 30 and c.retained and c.reason is None
    assert c.grasp_slice == slice(5, 16)
    assert c.place_slice == slice(18, 29)


def test_grasp_clip_includes_the_exit_step():
    c = extract(X, A, Q)
    assert X[15] == 0.3  # first step outside r_o after the close command
    assert 15 in range(30)[c.grasp_slice] and 16 not in range(30)[c.grasp_slice]


def test_grasp_clip_covers_the_remainder_when_the_end_effector_never_exits():
    x = [0.5] * 5 + [0.1] * 25
    c = extract(x, A, Q)
    assert (c.t_g0, c.t_gc, c.t_g1) == (5, 10, 30)
    assert c.grasp_slice == slice(5, 30)
    assert math.isinf(c.t_p0) and math.isinf(c.t_pr) and math.isinf(c.t_p1)
    assert not c.retained and c.reason.startswith("no place start")


def test_region_boundary_is_inclusive():
    x = [0.5] * 5 + [0.25] * 5 + X[10:]
    assert extract(x, A, Q, ExtractionConfig(r_o=0.25)).t_g0 == 5
    # With r_o = 0.24 the first in-region step is t 10 (x 0), but the close command is already on.
    assert math.isinf(extract(x, A, Q, ExtractionConfig(r_o=0.24)).t_g0)


def test_place_start_counts_commanded_open_but_observed_closed_as_holding():
    # Release commanded at t 18, on entering the basket region; the fingers stay shut until t 22.
    a = [OPEN] * 10 + [CLOSE] * 8 + [OPEN] * 12
    q = [WIDE] * 10 + [SHUT] * 12 + [WIDE] * 8
    c = extract(X, a, q)
    assert (c.t_p0, c.t_pr, c.t_p1) == (18, 18, 27)
    assert c.retained


def test_place_start_counts_commanded_closed_but_observed_open_as_holding():
    # A missed grasp: the command stays closed but the fingers never read below 0.02 m.
    q = [WIDE] * 30
    c = extract(X, A, q)
    assert (c.t_g0, c.t_gc, c.t_g1, c.t_p0, c.t_pr, c.t_p1) == (5, 10, 16, 18, 20, 29)


def test_place_needs_holding_by_at_least_one_signal():
    # Released (commanded at t 16, observed at t 17) before reaching the basket region at t 18.
    a = [OPEN] * 10 + [CLOSE] * 6 + [OPEN] * 14
    q = [WIDE] * 10 + [SHUT] * 7 + [WIDE] * 13
    c = extract(X, a, q)
    assert c.t_g1 == 16 and math.isinf(c.t_p0)
    assert c.reason == (
        "no place start: end effector never within r_b=0.20 m of the basket "
        "while holding (commanded or observed closed) after t_g1=16"
    )


def test_release_tail_is_clamped_to_T():
    a = [OPEN] * 10 + [CLOSE] * 15 + [OPEN] * 5  # release at t 25; 25 + 9 = 34 > 30
    c = extract(X, a, Q)
    assert (c.t_p0, c.t_pr, c.t_p1) == (18, 25, 30)
    assert c.place_slice == slice(18, 30)


def test_place_tail_is_configurable():
    assert extract(X, A, Q, ExtractionConfig(place_tail=3)).t_p1 == 23


def test_no_grasp_start_when_never_inside_the_object_region():
    c = extract([0.5] * 30, A, Q)
    assert all(math.isinf(v) for v in (c.t_g0, c.t_gc, c.t_g1, c.t_p0, c.t_pr, c.t_p1))
    assert not c.retained
    assert c.reason == (
        "no grasp start: end effector never within r_o=0.20 m of the object "
        "with the gripper open by both signals"
    )
    assert c.grasp_slice is None and c.place_slice is None


def test_grasp_start_needs_the_gripper_observed_open_too():
    # Commanded open throughout the approach, but the fingers only open wide at t 7.
    q = [SHUT] * 7 + Q[7:]
    assert extract(X, A, q).t_g0 == 7


def test_no_close_command_after_grasp_start():
    c = extract(X, [OPEN] * 30, Q)
    assert c.t_g0 == 5 and math.isinf(c.t_gc) and math.isinf(c.t_g1)
    assert c.reason == "no close command after t_g0=5"
    assert c.grasp_slice is None


def test_no_release_command_after_place_start():
    c = extract(X, [OPEN] * 10 + [CLOSE] * 20, Q)
    assert c.t_p0 == 18 and math.isinf(c.t_pr) and math.isinf(c.t_p1)
    assert c.reason == "no release command after t_p0=18"
    assert c.place_slice is None


def test_libero_minus_one_means_open():
    # Flipping the sign reads the approach (t 0-9) as closed and the close (t 10-19) as open:
    # the grasp would "start" at t 10 and "close" at t 20, and the release at t 21-29 is missed.
    f = extract(X, [-v for v in A], Q)
    assert (f.t_g0, f.t_gc, f.t_g1, f.t_p0) == (10, 20, 21, 21) and math.isinf(f.t_pr)
    # a = 0 is g = 0.5, not > 0.5: closed; a = -0.01 is g = 0.505: open.
    assert math.isinf(extract(X, [0.0] * 10 + A[10:], Q).t_g0)
    assert extract(X, [-0.01] * 10 + A[10:], Q).t_g0 == 5


def test_empty_sets_become_none_in_json():
    d = extract(X, [OPEN] * 30, Q).to_dict()
    assert d == {
        "t_g0": 5, "t_gc": None, "t_g1": None, "t_p0": None, "t_pr": None, "t_p1": None,
        "T": 30, "retained": False, "reason": "no close command after t_g0=5",
    }
    json.dumps(d)


def test_per_step_centers_are_accepted():
    T = len(X)
    eef = np.stack([np.asarray(X), np.zeros(T), np.zeros(T)], axis=1)
    fingers = np.stack([np.asarray(Q), -np.asarray(Q)], axis=1)
    c = extract_clip_indices(eef, A, fingers, np.zeros((T, 3)), np.tile([1.0, 0.0, 0.0], (T, 1)))
    assert isinstance(c, ClipIndices) and c.place_slice == slice(18, 29)


def test_distances_are_euclidean():
    d = distances([[3.0, 4.0, 0.0], [0.0, 0.0, 2.0]], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(d, [5.0, 2.0])
    with pytest.raises(ValueError, match="center"):
        distances([[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])


def _good():
    T = 30
    return dict(
        eef_pos=np.zeros((T, 3)), gripper_action=np.zeros(T), finger_qpos=np.zeros((T, 2)),
        object_center=np.zeros(3), basket_center=np.zeros((T, 3)),
    )


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("eef_pos", np.zeros((30, 2)), r"eef_pos must have shape \(T, 3\)"),
        ("gripper_action", np.zeros(29), "gripper_action has 29 steps but eef_pos has T=30"),
        ("gripper_action", np.zeros((30, 7)), r"gripper_action must have shape \(T,\)"),
        ("finger_qpos", np.full((30, 2), np.nan), "finger_qpos contains non-finite values"),
        ("object_center", np.zeros(2), r"object_center must have shape \(3,\)"),
        ("basket_center", np.zeros((29, 3)), r"basket_center must have shape \(30, 3\)"),
        ("basket_center", np.full(3, np.inf), "basket_center contains non-finite values"),
    ],
)
def test_bad_inputs_raise_naming_the_key(key, value, message):
    arrays = _good()
    arrays[key] = value
    with pytest.raises(ValueError, match=message):
        extract_clip_indices(**arrays)


def test_empty_demo_is_rejected():
    with pytest.raises(ValueError, match="T >= 1"):
        extract_clip_indices(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 2)), np.zeros(3), np.zeros(3))


@pytest.mark.parametrize("field, value", [("r_o", 0.0), ("r_b", -0.1), ("r_o", math.nan), ("place_tail", 0)])
def test_config_rejects_nonpositive_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"ExtractionConfig.{field}"):
        ExtractionConfig(**{field: value})
