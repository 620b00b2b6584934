"""What the simulator knows about an object's geometry: collision boxes, floor-plane points, contacts.

Helpers on a MuJoCo model and data (no robosuite, no scene suite); the simulator uses them for
c_o and c_b, scene suites for placement and their collision checks.
"""

from __future__ import annotations

import numpy as np

_CORNER_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


class BodyBox:
    """Axis-aligned world bounding box of a body subtree's collision geoms; its center is c_j.

    The geoms' local boxes are fixed, so their 8 corners are computed once; each call only
    transforms them by the current geom poses.

    Args:
        model: the MuJoCo model (robosuite's wrapper or the raw ``mujoco.MjModel``).
        body_id: the subtree's root body.
    """

    def __init__(self, model, body_id: int):
        parent = np.asarray(model.body_parentid)
        in_tree = np.zeros(model.nbody, dtype=bool)
        for b in range(model.nbody):
            x = b
            while True:
                if x == body_id:
                    in_tree[b] = True
                    break
                if x == 0:
                    break
                x = int(parent[x])
        geoms = [g for g in range(model.ngeom) if in_tree[model.geom_bodyid[g]]]
        solid = [g for g in geoms if model.geom_contype[g] or model.geom_conaffinity[g]]
        self.geoms = np.array(solid or geoms, dtype=int)
        if self.geoms.size == 0:
            raise ValueError(f"body {body_id} has no geoms")
        aabb = np.asarray(model.geom_aabb)[self.geoms]  # (G, 6): local center, half sizes
        self.corners = aabb[:, None, :3] + _CORNER_SIGNS[None] * aabb[:, None, 3:]  # (G, 8, 3)

    def world_corners(self, data) -> np.ndarray:
        """Corners of every geom's box in the world frame, (8 G, 3) m."""
        xmat = np.asarray(data.geom_xmat)[self.geoms].reshape(-1, 3, 3)
        xpos = np.asarray(data.geom_xpos)[self.geoms]
        world = np.einsum("gij,gkj->gki", xmat, self.corners) + xpos[:, None, :]
        return world.reshape(-1, 3)

    def bounds(self, data) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper world corners, (3,), (3,) m."""
        pts = self.world_corners(data)
        return pts.min(axis=0), pts.max(axis=0)

    def center(self, data) -> np.ndarray:
        """Center of :meth:`bounds`, (3,) m."""
        lo, hi = self.bounds(data)
        return (lo + hi) / 2.0


def body_points_xy(raw, data, geoms) -> np.ndarray:
    """Floor-plane points (N, 2) of collision ``geoms`` (one body subtree's), world frame, m.

    Mesh geoms contribute their vertices, other geoms the corners of their bounding boxes, so a
    round object's footprint is its circle, not the circle around its bounding box. ``geoms`` is
    e.g. :attr:`BodyBox.geoms`.
    """
    import mujoco

    pts = []
    for g in geoms:
        R = np.asarray(data.geom_xmat[g]).reshape(3, 3)
        if raw.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            m = int(raw.geom_dataid[g])
            a, n = int(raw.mesh_vertadr[m]), int(raw.mesh_vertnum[m])
            local = np.asarray(raw.mesh_vert[a:a + n], dtype=float)
        else:
            aabb = np.asarray(raw.geom_aabb[g])
            local = aabb[:3] + _CORNER_SIGNS * aabb[3:]
        pts.append((local @ R.T + np.asarray(data.geom_xpos[g]))[:, :2])
    return np.concatenate(pts, axis=0)


def body_height(raw, data, body_id: int) -> float:
    """Height of a body subtree's collision geometry (box corners), m."""
    lo, hi = BodyBox(raw, body_id).bounds(data)
    return float(hi[2] - lo[2])


def penetrations(raw, data, geoms_of: dict, depth: float = 0.002) -> list[tuple[str, str, float]]:
    """Contacts deeper than ``depth`` m between the named geoms and anything but the floor.

    Args:
        raw, data: the MuJoCo model and data.
        geoms_of: ``{body name: its collision geom ids}`` (e.g. :attr:`BodyBox.geoms`).

    Returns ``[(named body, other body, distance m < 0)]``. A placement that passes footprint
    rules but interpenetrates in the real geometry would be thrown apart by the solver at the
    first step.
    """
    mine = {int(g): name for name, geoms in geoms_of.items() for g in geoms}
    out = []
    for i in range(int(data.ncon)):
        c = data.contact[i]
        if c.dist >= -depth:
            continue
        for a, b in ((int(c.geom1), int(c.geom2)), (int(c.geom2), int(c.geom1))):
            other = raw.body(int(raw.geom_bodyid[b])).name or ""
            if a in mine and raw.geom_bodyid[b] != 0 and "floor" not in other and "table" not in other:
                out.append((mine[a], other, float(c.dist)))
                break
    return out
