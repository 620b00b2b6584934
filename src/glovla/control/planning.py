"""Collision-aware transport (beyond the paper): waypoints that lift the end effector over obstacles.

The paper's transport controller drives straight toward the handoff point (Eqs. 7-8). Its future
work names collision-aware transport; on LIBERO-Challenge's obstruction scenes an obstacle of up
to 0.13 m stands on that straight path. This planner keeps the controller's law and its handoff
points and only changes what the law aims at: a short list of waypoints, the last of which is the
handoff point p_h.

Geometry (world frame, m). The moving body is the gripper, a vertical column of horizontal
radius ``radius`` reaching ``below`` m under the end effector (the fingers; during transport the
carried object's extent below the end effector). Each obstacle is an axis-aligned box (its
collision geometry's bounding box); it is inflated by ``radius + margin`` horizontally, by
``below + margin`` at its top and by ``margin`` at its bottom, so the end effector *point* must
stay out of the inflated boxes (a configuration-space obstacle). A leg is free when the segment
misses every inflated box (slab test).

Plan: the straight segment start -> goal if it is free (then nothing changes). Otherwise lift:
up to the clearance height z_c = the highest top among the inflated boxes the segment crosses,
plus ``margin`` (capped at ``z_max``), over to above the goal, then down to it:

    start -> (start_xy, z_c) -> (goal_xy, z_c) -> goal.

Boxes that contain the goal or the start (the target's own neighbourhood, a basket under its
handoff point) are left out: the path must reach the goal, and the local policy, not the
transport, owns the last centimetres. If the lifted path still crosses a box (z_c capped), it is
used anyway: it crosses fewer than the straight one.

A hand-written slab test is enough here: obstacles are few (< 15) boxes and the question is one
segment at a time. An exact mesh distance (python-fcl / coal) would cut the boxes' corners, and
a sampling planner (OMPL) would find ways around as well as over, at the price of a heavy
dependency and non-determinism; lifting is what the scripted expert does and what the local
policies' clips start from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PlannerConfig:
    """The clearance planner's sizes (m).

    Attributes:
        radius: horizontal radius of the gripper column around the end effector.
        below: the column's reach under the end effector with nothing carried (the fingertips).
        margin: clearance kept from every obstacle.
        z_max: highest clearance height (the arm's comfortable reach above the floor).
        waypoint_tol: distance at which an intermediate waypoint counts as reached.
    """

    radius: float = 0.05
    below: float = 0.05
    margin: float = 0.02
    z_max: float = 0.45
    waypoint_tol: float = 0.02

    def __post_init__(self):
        for name in ("radius", "below", "margin", "z_max", "waypoint_tol"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"PlannerConfig.{name} must be finite and >= 0, got {getattr(self, name)!r}")


def inflate(lo, hi, radius: float, below: float, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """An obstacle box (lo, hi) (3,) m grown into the end effector point's forbidden box."""
    r = radius + margin
    return (np.asarray(lo, float) - np.array([r, r, margin]),
            np.asarray(hi, float) + np.array([r, r, below + margin]))


def segment_hits_box(p0, p1, lo, hi) -> bool:
    """True iff the segment p0 -> p1 (3,) m meets the closed box [lo, hi] (slab test)."""
    p0, p1, lo, hi = (np.asarray(v, float) for v in (p0, p1, lo, hi))
    d = p1 - p0
    t0, t1 = 0.0, 1.0
    for k in range(3):
        if abs(d[k]) < 1e-12:
            if p0[k] < lo[k] or p0[k] > hi[k]:
                return False
            continue
        a, b = (lo[k] - p0[k]) / d[k], (hi[k] - p0[k]) / d[k]
        if a > b:
            a, b = b, a
        t0, t1 = max(t0, a), min(t1, b)
        if t0 > t1:
            return False
    return True


def _inside(p, lo, hi) -> bool:
    return bool(np.all(p >= lo) and np.all(p <= hi))


def _kept_boxes(start, goal, obstacles, config: PlannerConfig, below: float | None, radius: float | None):
    """The inflated obstacle boxes a path from ``start`` to ``goal`` must miss (those around either end left out)."""
    below = config.below if below is None else float(below)
    radius = config.radius if radius is None else float(radius)
    boxes = [inflate(lo, hi, radius, below, config.margin) for lo, hi in obstacles]
    return [(lo, hi) for lo, hi in boxes if not _inside(goal, lo, hi) and not _inside(start, lo, hi)]


def clearance_path(start, goal, obstacles, config: PlannerConfig = PlannerConfig(),
                   below: float | None = None, radius: float | None = None) -> list[np.ndarray]:
    """Waypoints from ``start`` to ``goal`` (both (3,) m), ``goal`` last (see the module docstring).

    ``obstacles``: boxes ``(lo, hi)`` of (3,) m; ``below``/``radius`` override the config's
    column (e.g. with a carried object).
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    boxes = _kept_boxes(start, goal, obstacles, config, below, radius)
    hit = [(lo, hi) for lo, hi in boxes if segment_hits_box(start, goal, lo, hi)]
    if not hit:
        return [goal]
    z_c = min(max(float(hi[2]) for _, hi in hit) + config.margin, config.z_max)
    z_c = max(z_c, float(start[2]), float(goal[2]))
    path = [np.array([start[0], start[1], z_c]), np.array([goal[0], goal[1], z_c]), goal]
    # drop waypoints that coincide with their predecessor (start or goal already at z_c)
    out, prev = [], start
    for p in path:
        if np.linalg.norm(p - prev) > 1e-9:
            out.append(p)
            prev = p
    return out or [goal]


def path_is_free(start, path, obstacles, config: PlannerConfig = PlannerConfig(), below: float | None = None,
                 radius: float | None = None) -> bool:
    """True iff every leg of ``start`` -> ``path`` misses every inflated obstacle that
    :func:`clearance_path` keeps."""
    start = np.asarray(start, float)
    boxes = _kept_boxes(start, np.asarray(path[-1], float), obstacles, config, below, radius)
    prev = start
    for p in path:
        if any(segment_hits_box(prev, p, lo, hi) for lo, hi in boxes):
            return False
        prev = np.asarray(p, float)
    return True
