"""The camera axis's agentview pose, checked against LIBERO-Plus's recipe written with SciPy's rotations."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as R

from glovla.liberoplus.camera import FLOOR_AGENTVIEW_POS, FLOOR_AGENTVIEW_QUAT, camera_pose
from glovla.liberoplus.variants import CameraView


def _scipy_recipe(a, e, s, y, p):
    """LIBERO-Plus's four steps (elevation about y through the pivot, azimuth about z, distance
    scale about the pivot, then yaw and pitch of the orientation), rounding to 4 decimals after each."""
    pivot = np.array([0, 0, 0.8])

    def turn(rot, quat, pos=None, about=(0.0, 0.0, 0.0)):
        q = (rot * R.from_quat([quat[1], quat[2], quat[3], quat[0]])).as_quat()
        q = np.round([q[3], q[0], q[1], q[2]], 4)
        c = np.asarray(about)
        return q, (None if pos is None else np.round(rot.apply(np.asarray(pos) - c) + c, 4))

    pos, quat = np.array(FLOOR_AGENTVIEW_POS), np.array(FLOOR_AGENTVIEW_QUAT)
    if e:
        quat, pos = turn(R.from_rotvec(np.radians(-e) * np.array([0, 1, 0])), quat, pos, pivot)
    quat, pos = turn(R.from_euler("z", a, degrees=True), quat, pos)
    if s != 100:
        pos = np.round(pivot + (pos - pivot) * s / 100, 4)
    if y:
        quat = turn(R.from_euler("z", y, degrees=True), quat)[0]
    if p:
        quat = turn(R.from_rotvec(np.radians(-p) * np.array([0, 1, 0])), quat)[0]
    return pos, quat


@pytest.mark.parametrize("view", [(30, 0, 100, 0, 0), (-60, 15, 100, 0, 0), (0, 0, 150, 0, 0),
                                  (0, 0, 100, 10, 350), (75, 15, 200, 352, 6), (0, 15, 115, 0, 0)])
def test_pose_follows_libero_plus_steps(view):
    pos, quat = camera_pose(CameraView(*view))
    ref_pos, ref_quat = _scipy_recipe(*view)
    np.testing.assert_allclose(pos, ref_pos, atol=1e-12)
    # q and -q are the same rotation
    assert min(np.abs(quat - ref_quat).max(), np.abs(quat + ref_quat).max()) < 1e-12


def test_neutral_view_is_the_original_camera_and_azimuth_keeps_the_distance_to_the_z_axis():
    pos, quat = camera_pose(CameraView())
    np.testing.assert_array_equal(pos, FLOOR_AGENTVIEW_POS)
    np.testing.assert_array_equal(quat, FLOOR_AGENTVIEW_QUAT)
    p90, _ = camera_pose(CameraView(azimuth_deg=90))
    np.testing.assert_allclose(p90, [0.0, 0.8966, 0.65], atol=1e-4)  # x turned onto y
    far, _ = camera_pose(CameraView(distance_pct=200))
    np.testing.assert_allclose(far - np.array([0, 0, 0.8]), 2 * (np.array(FLOOR_AGENTVIEW_POS) - [0, 0, 0.8]),
                               atol=1e-4)
