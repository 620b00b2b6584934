"""Where a LIBERO-Challenge scene's added objects go: which assets, then collision-free poses.

Which assets a scene adds depends on (scene seed, task); their poses on (scene seed, task,
CRC-32 of the init state's bytes), so a scene looks the same on every build and every run.
Footprints are circles (the task's own objects) or radial profiles turned with the object
(:func:`glovla.geometry.radial_profile`); every distance rule is in :data:`PLACEMENT`.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from glovla.challenge import assets
from glovla.challenge.perturbations import SceneBuildError, SceneSpec
from glovla.geometry import RADIAL_BINS, Rotation, quat_mul_wxyz, rotation_2d, segment_distance
from glovla.sim.tasks import TaskSpec

#: Placement rules, one table. Distances are gaps between footprints in the floor plane, m: the
#: task's own objects are circles around their collision meshes; added objects are radial
#: profiles (:func:`radial_profile`), turned with the object.
PLACEMENT = MappingProxyType({
    "workspace_x": (-0.40, 0.32),  #: where added objects may stand, world x range, m
    "workspace_y": (-0.42, 0.42),  #: world y range, m
    "robot_base_clearance": 0.30,  #: distance from the robot base's axis, m
    "gap_objects": 0.02,  #: between any two objects
    "gap_basket": 0.05,  #: to the basket (so nothing stands on it or over its opening)
    #: to the target, per role: an obstacle stands in the corridor, not where the open fingers
    #: descend (a tall one beside the target blocks the grasp); look-alikes stand close
    "gap_target": {"clutter": 0.06, "obstacle": 0.06, "distractor": 0.05},
    #: for a flat target (lower than ``flat_height``) the hand comes down to the floor, and its
    #: palm spans about +-0.1 m: any added object taller than ``tall_height`` keeps
    #: ``gap_target_flat`` from such a target (measured: closer ones stalled the expert's descent)
    "flat_height": 0.04,
    "tall_height": 0.05,
    "gap_target_flat": 0.09,
    "corridor_clearance": 0.04,  #: clutter to the start->target and target->basket paths
    "gap_obstacle": 0.005,  #: obstacles to the task's other objects (they stand in a crowded path)
    #: where obstacles stand: (from, to) as fractions of the start->target path and the largest
    #: offset across it (m); tried in order, each for an equal share of the tries
    #: (the last stage is for short, crowded paths - a flat target close to the start: the
    #: obstacle may then stand up to 0.25 m aside of the path or behind the gripper's start)
    "obstacle_stages": ((0.35, 0.70, 0.03), (0.25, 0.80, 0.06), (0.15, 0.90, 0.10), (0.10, 0.95, 0.14),
                        (-0.30, 0.95, 0.25)),
    "stage_tries": 200,  #: tries per obstacle stage
    "near_widening": 0.10,  #: how far look-alikes may move out past ``near`` when tries fail, m
    "widening_tries": 600,  #: tries over which that widening grows to its full value
    "tries": 1000,  #: rejection-sampling tries per object before the scene is declared infeasible
    "park_x": 1.5,  #: where LIBERO's own sampler first puts added objects (out of the scene), m
})


@dataclass(frozen=True)
class AddedObject:
    """One object a scene adds. ``name`` is its LIBERO/MuJoCo object name."""

    name: str
    category: str
    role: str  # "obstacle", "distractor" or "clutter"


def _choose(rng: np.random.Generator, pool, k: int) -> list[str]:
    """``k`` items from ``pool``, without replacement while the pool lasts."""
    pool = list(pool)
    out: list[str] = []
    while len(out) < k:
        take = min(k - len(out), len(pool))
        out += [pool[i] for i in rng.permutation(len(pool))[:take]]
    return out


def plan_objects(spec: SceneSpec, task: TaskSpec) -> tuple[AddedObject, ...]:
    """The objects ``spec`` adds to ``task``'s scene, in placement order (most constrained first)."""
    rng = np.random.default_rng([spec.seed, task.index, 0])
    cats: list[tuple[str, str]] = []
    p = spec.get("obstruction")
    if p is not None:
        lo, hi = p.params["min_height"], p.params["max_height"]
        pool = [c for c, h in assets.OBSTACLES.items() if lo < h <= hi + 1e-9]
        cats += [(c, "obstacle") for c in _choose(rng, pool, int(p.params["count"]))]
    p = spec.get("distraction")
    if p is not None:
        cats += [(c, "distractor") for c in _choose(rng, assets.LOOKALIKES[task.short_name], int(p.params["count"]))]
    p = spec.get("clutter")
    if p is not None:
        used = {c for c, _ in cats}
        pool = [c for c in assets.CLUTTER if c not in used]
        cats += [(c, "clutter") for c in _choose(rng, pool, int(p.params["count"]))]
    return tuple(AddedObject(f"{c}_{100 + i}", c, role) for i, (c, role) in enumerate(cats))


@dataclass
class Footprint:
    """A circle (``radial`` None) or a radial profile turned by ``yaw`` about ``center``."""

    center: np.ndarray  # (2,) m
    radius: float  # largest extent, m
    radial: np.ndarray | None = None  # (72,) extents at yaw 0, m
    yaw: float = 0.0  # rad

    def extent(self, direction: np.ndarray) -> float:
        """How far the footprint reaches from its centre toward ``direction`` (a 2-vector), m."""
        if self.radial is None:
            return self.radius
        a = math.atan2(direction[1], direction[0]) - self.yaw
        return float(self.radial[int(np.mod(a, 2 * math.pi) / (2 * math.pi) * RADIAL_BINS) % RADIAL_BINS])


def gap_between(a: Footprint, b: Footprint) -> float:
    """Free distance between two footprints along the line of their centres, m (< 0: overlap)."""
    d = b.center - a.center
    return float(np.linalg.norm(d)) - a.extent(d) - b.extent(-d)


@dataclass
class Bound:
    """What :meth:`glovla.challenge.scene.ChallengeScene.bind` learns about one added object in the built model."""

    obj: AddedObject
    qpos_adr: int
    qvel_adr: int
    z0: float  # resting height of the body origin, m
    quat0: np.ndarray  # resting orientation (w, x, y, z)
    offset_xy: np.ndarray  # footprint centre minus body origin at rest (yaw 0), m
    radius: float  # footprint radius, m
    radial: np.ndarray  # (72,) footprint extents at yaw 0, m (see radial_profile)
    height: float  # of the collision geometry, m


def pose_rng(spec: SceneSpec, task: TaskSpec, state: np.ndarray) -> np.random.Generator:
    """The random stream of the added objects' poses for one init state."""
    crc = zlib.crc32(np.ascontiguousarray(np.asarray(state, dtype=np.float64)).tobytes())
    return np.random.default_rng([spec.seed, task.index, 1, crc])


def place_objects(spec: SceneSpec, task: TaskSpec, bound: list[Bound], robot_base_xy: np.ndarray,
                  official_state: np.ndarray, scene_footprints: dict, eef_xy: np.ndarray,
                  target_height: float = 1.0) -> dict[str, tuple]:
    """Collision-free poses for the added objects: ``{name: (x, y, yaw)}`` (m, m, rad).

    Args:
        spec, task: the scene and the task.
        bound: the added objects as the built model has them (placement order).
        robot_base_xy: the robot base's position in the floor plane, m.
        official_state: the init state (clean layout); with the scene seed it fixes the poses.
        scene_footprints: ``{name: (center_xy, radius)}`` of the task's own objects at that
            state (see :func:`glovla.geometry.footprint_of`), m.
        eef_xy: the gripper's start position in the floor plane, m.
        target_height: height of the target's collision box, m (flat targets get more room).

    Raises :class:`SceneBuildError` when an object finds no pose in ``PLACEMENT["tries"]`` tries.
    """
    P = PLACEMENT
    rng = pose_rng(spec, task, official_state)
    fps = {n: Footprint(np.asarray(c, float), float(r)) for n, (c, r) in scene_footprints.items()}
    target, basket = fps[task.object_name], fps[task.basket_name]
    others = [f for n, f in fps.items() if n not in (task.object_name, task.basket_name)]
    start = np.asarray(eef_xy, dtype=float)[:2]
    placed: list[Footprint] = []
    poses: dict[str, tuple] = {}

    def clear_of(me: Footprint, fps, gap):
        return all(gap_between(me, f) >= gap for f in fps)

    def inside(c):
        return (P["workspace_x"][0] <= c[0] <= P["workspace_x"][1]
                and P["workspace_y"][0] <= c[1] <= P["workspace_y"][1]
                and np.linalg.norm(c - robot_base_xy) >= P["robot_base_clearance"])

    path = target.center - start
    normal = np.array([-path[1], path[0]]) / max(np.linalg.norm(path), 1e-9)
    for b in bound:
        r, role = b.radius, b.obj.role
        gap_target = P["gap_target"][role]
        if target_height < P["flat_height"] and b.height > P["tall_height"]:
            gap_target = max(gap_target, P["gap_target_flat"])
        near = (spec.get("distraction").params["near"] if role == "distractor" else None)
        for attempt in range(P["tries"]):
            if role == "obstacle":
                stages = P["obstacle_stages"]  # widened as tries fail
                lo_f, hi_f, lat = stages[min(attempt // P["stage_tries"], len(stages) - 1)]
                f = rng.uniform(lo_f, hi_f)
                c = start + f * path + rng.uniform(-lat, lat) * normal
            elif role == "distractor":
                # the annulus between touching and ``near``; widened as tries fail (crowded scenes)
                d_min = target.radius + r + gap_target
                d_max = max(near, d_min + 0.02) + P["near_widening"] * min(1.0, attempt / P["widening_tries"])
                d = rng.uniform(d_min, d_max)
                a = rng.uniform(0, 2 * math.pi)
                c = target.center + d * np.array([math.cos(a), math.sin(a)])
            else:
                c = np.array([rng.uniform(*P["workspace_x"]), rng.uniform(*P["workspace_y"])])
            yaw = float(rng.uniform(-math.pi, math.pi))
            if not inside(c):
                continue
            me = Footprint(c, r, b.radial, yaw)
            if not clear_of(me, [target], gap_target) or not clear_of(me, [basket], P["gap_basket"]):
                continue
            gap = P["gap_obstacle"] if role == "obstacle" else P["gap_objects"]
            if not clear_of(me, others + placed, gap):
                continue
            if role == "clutter" and min(
                segment_distance(c, start, target.center), segment_distance(c, target.center, basket.center)
            ) < r + P["corridor_clearance"]:
                continue
            if role == "distractor" and segment_distance(c, target.center, basket.center) < r + P["gap_objects"]:
                continue
            placed.append(me)
            poses[b.obj.name] = (float(c[0]), float(c[1]), yaw)
            break
        else:
            raise SceneBuildError(
                f"scene {spec.id}, task {task.short_name}: no collision-free pose for "
                f"{b.obj.role} {b.obj.name} after {P['tries']} tries"
            )
    return poses


def write_poses(bound: list[Bound], qpos: np.ndarray, poses: dict[str, tuple]) -> None:
    """Write ``poses`` from :func:`place_objects` into ``qpos`` (in place)."""
    for b in bound:
        x, y, yaw = poses[b.obj.name]
        origin = np.array([x, y]) - rotation_2d(yaw) @ b.offset_xy  # footprint centre at (x, y)
        quat = quat_mul_wxyz(Rotation.about_z(yaw).wxyz(), b.quat0)  # as stored: see quat_mul_wxyz
        qpos[b.qpos_adr:b.qpos_adr + 7] = np.r_[origin, b.z0, quat]
