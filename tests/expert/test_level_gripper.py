"""The expert holds a tilted start level (LIBERO-Plus's robot-init starts) and LIBERO's own starts as they are."""

import numpy as np

from glovla.expert.scripted import level_gripper
from glovla.geometry import Rotation

DOWN = np.array([0.0, 0.0, -1.0])


def _hand(tilt_deg: float, heading_deg: float) -> np.ndarray:
    """A gripper pointing down, turned to ``heading_deg`` about z, then tilted about x by ``tilt_deg``."""
    down = Rotation.from_axis_angle(np.array([1.0, 0, 0]), np.pi)  # z axis to -z
    turn = Rotation.about_z(np.radians(heading_deg))
    tilt = Rotation.from_axis_angle(np.array([1.0, 0, 0]), np.radians(tilt_deg))
    return (tilt * turn * down).matrix()


def test_a_small_tilt_is_kept_exactly():
    r = _hand(3.5, 30)
    assert level_gripper(r, 10.0) is r


def test_a_large_tilt_is_levelled_and_the_heading_kept():
    r = _hand(25.0, 30)
    out = level_gripper(r, 10.0)
    np.testing.assert_allclose(out[:, 2], DOWN, atol=1e-12)  # approach axis straight down
    np.testing.assert_allclose(out.T @ out, np.eye(3), atol=1e-12)
    heading = np.degrees(np.arctan2(out[1, 0], out[0, 0]))
    ref = _hand(0.0, 30)
    assert abs(heading - np.degrees(np.arctan2(ref[1, 0], ref[0, 0]))) < 3.0  # the hand's heading about z stays
    # the smallest turn: exactly the tilt
    assert np.isclose(Rotation.from_matrix(out @ r.T).angle_to(Rotation.identity()), np.radians(25.0), atol=1e-9)
