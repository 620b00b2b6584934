"""Handoffs where the expert's demos are (beyond the paper): a clearance-aware grasp handoff that
slides rho_o sideways, away from neighbours, and a place height set by the carried object.

The paper's handoff point is a fixed object-centric offset, p^h_o = c_hat_o + delta_o (Eq. 7),
and it names adaptive handoff selection as future work. Why we need it: the scripted expert does
not grasp every object at its center. Where a neighbour stands within a gripper's width of the
target, it slides its grasp point across the fingers' closing line so that the open fingertips
clear the neighbour (cream cheese beside tomato sauce: 1.1 cm, in 5 of the first 10 official init
states). The local grasp policy, started by the controller straight above the center, descends
there and its gripper lands on the neighbour; those five are exactly the five init states where
GloVLA's cream-cheese grasp fails ("grasp: no lift").

The rule, shared with the expert (:class:`glovla.expert.scripted.ScriptedExpert` picks its grasp
point by it), in the world xy plane, m:

- ``axis``: the fingers' closing line (unit), ``n`` its normal;
- candidates: grasp points g = c + s n for s in :data:`SHIFTS_M`, keeping only those at least
  :data:`EDGE_M` inside the target's footprint along ``n`` (s = 0 is always a candidate);
- the fingertips of a candidate: g -/+ ``finger_reach`` axis;
- its clearance: the smallest xy distance from a fingertip to a neighbour's box;
- its score: min(clearance, ``min_clearance``) - :data:`SHIFT_COST` |s| (the expert adds its yaw
  and fit terms); the highest wins, the first in :data:`SHIFTS_M` order on a tie.

So a target with no neighbour near (clearance >= ``min_clearance`` at s = 0) is never shifted.
GloVLA applies the winning shift to rho_o once per approach (``TransportConfig.handoff =
"clearance"``); the local policy then descends from there. It reads privileged geometry (the
neighbours' and the target's boxes), as the clearance planner does.

The place height (``TransportConfig.place_height = "release"``, :func:`release_height`): the
expert's demos release every object with its bottom about 5 cm above the basket rim, whatever its
height; the fixed z_p = 0.18 m above the basket center leaves a tall carton's bottom 1.4 cm above
the rim, below every demo, and there the carton can stay on an open fingertip after the release
(orange juice: 5 of 10 clean episodes). The release height raises z_p, once per transport, so that the
carried object's bottom is :data:`RELEASE_ABOVE_RIM_M` above the rim; shorter objects keep z_p.
``release`` reads the carried object's and the basket's boxes from the simulator;
``release_estimated`` (:func:`release_height_estimated`) needs only the two centers a localizer
estimates, the hand's height and the height of the plane the objects stand on.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from glovla.geometry import Rotation, xy_box_distance

#: lateral grasp-point shifts tried, in order, m
SHIFTS_M = (0.0, 0.01, -0.01, 0.02, -0.02, 0.03, -0.03)
#: a shifted grasp point stays this far inside the target's footprint along the shift, m
EDGE_M = 0.01
#: score cost per m of shift (prefer the center when clearances tie)
SHIFT_COST = 0.05
#: half-distance between the open fingertips incl. pads, m (the expert's ``finger_reach_m``)
FINGER_REACH_M = 0.05
#: fingertip clearance to a neighbour that counts as enough, m (the expert's ``min_clearance_m``)
MIN_CLEARANCE_M = 0.03
#: the carried object's bottom above the basket rim where the expert's demos release it, m:
#: 5.2 +- 0.9 cm over 500 place clips, 4.9-5.4 cm per task (docs/results/diagnostics/release_clearance.py)
RELEASE_ABOVE_RIM_M = 0.05


def shift_candidates(center_xy, axis_xy, corners_xy, others: Sequence, finger_reach: float = FINGER_REACH_M,
                     ) -> Iterator[tuple[float, np.ndarray, float]]:
    """The admissible grasp-point shifts: ``(s, s * n, clearance)`` in :data:`SHIFTS_M` order.

    Args:
        center_xy: the target's center, (2,) m.
        axis_xy: the fingers' closing line, (2,) unit.
        corners_xy: the target's footprint corners, (K, 2) m.
        others: the neighbours' boxes, each ``(lo, hi)`` with at least xy, m.
        finger_reach: half-distance between the open fingertips, m.
    """
    center = np.asarray(center_xy, dtype=float)[:2]
    axis = np.asarray(axis_xy, dtype=float)[:2]
    perp = np.array([-axis[1], axis[0]])
    along = (np.asarray(corners_xy, dtype=float)[:, :2] - center) @ perp  # extent across the closing line
    for shift in SHIFTS_M:
        if not (along.min() + EDGE_M <= shift <= along.max() - EDGE_M) and shift != 0.0:
            continue
        grasp = center + shift * perp
        tips = [grasp + s * finger_reach * axis for s in (-1.0, 1.0)]
        clearance = min((xy_box_distance(p, np.asarray(lo)[:2], np.asarray(hi)[:2])
                         for p in tips for lo, hi in others), default=1.0)
        yield shift, shift * perp, clearance


def clearance_shift(center_xy, axis_xy, corners_xy, others: Sequence, finger_reach: float = FINGER_REACH_M,
                    min_clearance: float = MIN_CLEARANCE_M) -> np.ndarray:
    """The best grasp-point shift for fingers along ``axis_xy`` (see the module), (2,) m."""
    best, best_score = np.zeros(2), -np.inf
    for s, vec, clearance in shift_candidates(center_xy, axis_xy, corners_xy, others, finger_reach):
        score = min(clearance, min_clearance) - SHIFT_COST * abs(s)
        if score > best_score:
            best, best_score = vec, score
    return best


def finger_axis(eef_quat_xyzw) -> np.ndarray:
    """The fingers' closing line in world xy, (2,) unit: the end effector's x axis (Panda's gripper
    frame in robosuite opens its fingers along it)."""
    x = Rotation.from_xyzw(eef_quat_xyzw).matrix()[:2, 0]
    n = float(np.linalg.norm(x))
    if n < 1e-6:
        raise ValueError("the gripper points along world z sideways; its closing line has no xy direction")
    return x / n


def box_corners_xy(lo, hi) -> np.ndarray:
    """The four xy corners of an axis-aligned box, (4, 2) m."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return np.array([[lo[0], lo[1]], [hi[0], lo[1]], [lo[0], hi[1]], [hi[0], hi[1]]])


def release_height(z_p: float, basket_center_z: float, rim_z: float, ee_z: float, object_bottom_z: float,
                   clearance: float = RELEASE_ABOVE_RIM_M) -> float:
    """The place approach height, m above the basket center: ``z_p`` or, if higher, the height at
    which the carried object's bottom is ``clearance`` above the rim,

        max(z_p, rim_z + clearance + (ee_z - object_bottom_z) - basket_center_z).

    All heights world z in m; ``ee_z - object_bottom_z`` is how far the object hangs under the hand.
    """
    below = float(ee_z) - float(object_bottom_z)
    return max(float(z_p), float(rim_z) + float(clearance) + below - float(basket_center_z))


def release_height_estimated(z_p: float, basket_center_z: float, ee_z: float, object_center_z: float,
                             rest_z: float, support_z: float = 0.0,
                             clearance: float = RELEASE_ABOVE_RIM_M) -> float:
    """:func:`release_height` from estimated centers alone, no boxes: m above the basket center.

    Two assumptions stand in for the boxes: the target and the basket stood on the support plane at
    ``support_z`` before the grasp, and a center is the middle of its object's height (the
    localizers estimate the box center, as the simulator's centers are). Then the basket's rim is
    at ``2 basket_center_z - support_z`` and the carried object's bottom, lifted by
    ``object_center_z - rest_z`` since it rested, at ``support_z + object_center_z - rest_z``.

    Args:
        z_p: the fixed place height, m above the basket center (Eq. 7).
        basket_center_z: the basket center's estimated height, m (world z, as all heights here).
        ee_z: the hand's height now, the object in hand, m.
        object_center_z: the carried object's estimated center height now, m.
        rest_z: its estimated center height when it rested on the support, m.
        support_z: the support plane's height, m (LIBERO-Object's floor: 0).
        clearance: the object's bottom above the rim at the release, m.
    """
    rim_z = 2.0 * float(basket_center_z) - float(support_z)
    bottom_z = float(support_z) + float(object_center_z) - float(rest_z)
    return release_height(z_p, basket_center_z, rim_z, ee_z, bottom_z, clearance)
