"""RGB-D localization: a segmentation mask back-projected with the camera's calibration to a 3D center.

Pure functions (pinhole model, OpenCV convention: x right, y down, z forward along the optical
axis; pixel (u, v) = (column, row) with rows top-down; depth = z in m):

    p_cam = depth * K^-1 [u + 1/2, v + 1/2, 1]^T,    p_world = T_cam_to_world p_cam

and :class:`DepthLocalizer`, which takes the masks from the simulator's segmentation render (it
stands in for a segmenter) of the agentview camera. A mask shows only the surfaces the camera
sees, so its points' center lies toward the camera from the true box center; the center is
estimated as the middle of the visible points' bounding box, for the target pushed back along the
viewing ray by half the visible extent across it (a box seen from the front and above shows its
front half; the basket's far wall shows through its opening, so it keeps the middle). On clean
LIBERO-Object, init state 0 of each task, 128 px: target error 0.6-1.7 cm, basket 0.9-1.0 cm.
"""

from __future__ import annotations

import numpy as np

from glovla.localization.base import Estimate


def backproject(depth: np.ndarray, mask: np.ndarray, k: np.ndarray, cam_to_world: np.ndarray) -> np.ndarray:
    """World points (N, 3) m of the masked pixels of a z-depth map (H, W) m."""
    v, u = np.nonzero(mask)
    z = depth[v, u]
    pix = np.stack([u + 0.5, v + 0.5, np.ones_like(z)], axis=0)
    cam = (np.linalg.inv(k) @ pix) * z
    world = cam_to_world[:3, :3] @ cam + cam_to_world[:3, 3:4]
    return world.T


def clean_mask(mask: np.ndarray, depth: np.ndarray, band_m: float = 0.08, min_pixels: int = 4) -> np.ndarray:
    """``mask`` without its silhouette pixels and depth outliers.

    A pixel on an object's outline mixes object and background: its segmentation says object,
    its depth may be the floor behind, which back-projects far past the object. One erosion drops
    the outline (unless that leaves fewer than ``min_pixels``), and pixels farther than
    ``band_m`` from the mask's median depth are dropped.
    """
    from scipy.ndimage import binary_erosion

    inner = binary_erosion(mask)
    m = inner if int(inner.sum()) >= min_pixels else mask.copy()
    if m.any():
        med = float(np.median(depth[m]))
        m &= np.abs(depth - med) <= band_m
    return m


def center_from_points(points: np.ndarray, camera_pos: np.ndarray, closed: bool = True) -> np.ndarray:
    """A body's center from its visible surface points (see the module docstring), (3,) m.

    ``closed``: the body hides its far side (a box, a can), so the center is pushed back along
    the ray; an open one (the basket, whose far wall shows through its opening) keeps the middle.
    """
    lo, hi = points.min(axis=0), points.max(axis=0)
    mid = (lo + hi) / 2
    if not closed:
        return mid
    ray = mid - np.asarray(camera_pos, dtype=np.float64)
    ray[2] = 0.0  # push back in the floor plane: the box's top is seen, its back is not
    n = np.linalg.norm(ray)
    if n < 1e-9:
        return mid
    ray /= n
    across = np.array([-ray[1], ray[0], 0.0])
    half = 0.5 * float(np.ptp(points @ across))  # half the visible width across the ray
    return mid + 0.5 * half * ray


class DepthLocalizer:
    """``depth``: masks from the simulator's segmentation render of the agentview, back-projected.

    Re-estimated every ``period`` control steps (8, one policy chunk: two extra renders each);
    a center whose mask is empty keeps its last estimate (confidence 0 on that call).
    """

    spec = "depth"
    period = 8
    camera = "agentview"
    size = 128  #: px of the depth and segmentation renders
    min_pixels = 4

    def __init__(self):
        self._last: list[np.ndarray | None] = [None, None]

    def reset(self, sim, seed: int) -> None:
        self._last = [None, None]

    def masks(self, frame: dict, sim) -> tuple[np.ndarray, np.ndarray]:
        """Target and basket masks (H, W) bool of one frame (the simulator's segmentation)."""
        task = sim.task
        return frame["body"] == sim.body_id(task.object_name), frame["body"] == sim.body_id(task.basket_name)

    def localize(self, obs: dict, sim) -> Estimate:
        frame = sim.render_depth_segmentation(self.camera, self.size)
        conf = 1.0
        for i, mask in enumerate(self.masks(frame, sim)):
            mask = clean_mask(mask, frame["depth"], min_pixels=self.min_pixels)
            if int(mask.sum()) >= self.min_pixels:
                pts = backproject(frame["depth"], mask, frame["K"], frame["cam_to_world"])
                self._last[i] = center_from_points(pts, frame["cam_to_world"][:3, 3], closed=(i == 0))
            else:
                conf = 0.0
                if self._last[i] is None:  # never seen: the end effector's own position (no motion)
                    self._last[i] = np.asarray(obs["eef_pos"], dtype=np.float64).copy()
        return Estimate(self._last[0].copy(), self._last[1].copy(), conf)
