import math

import numpy as np
import pytest

from glovla.geometry import axis_angle_from_xyzw
from glovla.policies.base import check_actions
from glovla.sim.env import InvalidActionError, validate_action


def test_valid_action_passes_and_round_off_is_clipped():
    a = validate_action([0.1, -0.2, 0.3, 0, 0, 0, -1])
    assert a.dtype == np.float64 and a.shape == (7,)
    assert validate_action([1 + 1e-9, 0, 0, 0, 0, 0, 1])[0] == 1.0


@pytest.mark.parametrize(
    "action, match",
    [
        ([0.0] * 6, "shape"),
        ([[0.0] * 7], "shape"),
        ([np.nan] + [0.0] * 6, "non-finite"),
        ([0.0] * 6 + [np.inf], "non-finite"),
        ([1.5] + [0.0] * 6, "outside"),
    ],
)
def test_bad_actions_raise(action, match):
    with pytest.raises(InvalidActionError, match=match):
        validate_action(action)


def test_quat_to_axis_angle_matches_a_known_rotation():
    # 90 deg about z: q = (0, 0, sin 45, cos 45)
    s = math.sqrt(0.5)
    np.testing.assert_allclose(axis_angle_from_xyzw([0, 0, s, s]), [0, 0, math.pi / 2], atol=1e-12)
    np.testing.assert_allclose(axis_angle_from_xyzw([0, 0, 0, 1]), [0, 0, 0])


def test_check_actions_accepts_chunks_and_rejects_bad_shapes():
    assert check_actions(np.zeros((10, 7))).shape == (10, 7)
    assert check_actions(np.zeros(7)).shape == (1, 7)
    with pytest.raises(ValueError, match=r"shape \(3, 6\)"):
        check_actions(np.zeros((3, 6)), who="remote")
    with pytest.raises(ValueError, match="non-finite"):
        check_actions(np.full((2, 7), np.nan))
