"""The camera axis: where LIBERO-Plus puts the agentview camera for a :class:`CameraView`.

LIBERO-Plus moves the agentview camera of the floor scene (LIBERO-Object's) in four steps,
rounding every position and quaternion to 4 decimals after each step, as its scene code does;
we follow the same steps and roundings, so the pose matches to float precision:

1. elevation E: turn position and orientation by -E deg about the axis parallel to world y
   through the pivot (0, 0, 0.8) m;
2. azimuth A: turn position and orientation by A deg about world z;
3. distance S: scale the pivot-to-camera vector by S / 100 (orientation unchanged);
4. extra yaw Y, then extra pitch P: turn the orientation only, by Y deg about world z, then by
   -P deg about world y.

The wrist camera never moves. Quaternions are (w, x, y, z), MuJoCo's order.
"""

from __future__ import annotations

import math

import numpy as np

from glovla.geometry import Rotation
from glovla.liberoplus.variants import CameraView

#: LIBERO's agentview camera of the floor scene (``libero_floor_manipulation``), m and (w, x, y, z).
FLOOR_AGENTVIEW_POS = (0.8965773716836134, 5.216182733499864e-07, 0.65)
FLOOR_AGENTVIEW_QUAT = (0.6182166934013367, 0.3432307541370392, 0.3432314395904541, 0.6182177066802979)
#: The point LIBERO-Plus turns and scales the camera about, m.
PIVOT = (0.0, 0.0, 0.8)
#: Decimals LIBERO-Plus rounds to after each step.
DECIMALS = 4


def _about(axis, degrees: float) -> Rotation:
    return Rotation.from_axis_angle(np.asarray(axis, dtype=np.float64), math.radians(degrees))


def _r(v) -> np.ndarray:
    return np.round(np.asarray(v, dtype=np.float64), DECIMALS)


def _turn(turn: Rotation, quat, pos=None, about=(0.0, 0.0, 0.0)):
    """``turn`` applied on the left of ``quat`` (world frame) and to ``pos`` about ``about``."""
    q = (turn * Rotation.from_wxyz(quat)).wxyz()
    if pos is None:
        return q, None
    c = np.asarray(about, dtype=np.float64)
    return q, turn.apply(np.asarray(pos, dtype=np.float64) - c) + c


def camera_pose(view: CameraView, pos=FLOOR_AGENTVIEW_POS, quat=FLOOR_AGENTVIEW_QUAT) -> tuple[np.ndarray, np.ndarray]:
    """The agentview's position (3,) m and quaternion (4,) (w, x, y, z; not normalized, as the
    scene XML gets it) for ``view``; the original pose for a neutral view (see the module docstring)."""
    pos = np.asarray(pos, dtype=np.float64)
    quat = np.asarray(quat, dtype=np.float64)
    if view.neutral:
        return pos.copy(), quat.copy()
    y_axis, z_axis = (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    if view.elevation_deg:
        q, p = _turn(_about(y_axis, -view.elevation_deg), quat, pos, PIVOT)
        pos, quat = _r(p), _r(q)
    q, p = _turn(_about(z_axis, view.azimuth_deg), quat, pos)
    pos, quat = _r(p), _r(q)
    if view.distance_pct != 100:
        c = np.asarray(PIVOT)
        pos = _r(c + (pos - c) * (view.distance_pct / 100.0))
    if view.yaw_deg:
        quat = _r(_turn(_about(z_axis, view.yaw_deg), quat)[0])
    if view.pitch_deg:
        quat = _r(_turn(_about(y_axis, -view.pitch_deg), quat)[0])
    return pos, quat
