"""Building a LIBERO-Challenge scene for one task: added objects, their poses, light and camera.

A :class:`ChallengeScene` is what :class:`glovla.sim.LiberoSim` needs to turn a clean
LIBERO-Object task into a perturbed one:

1. :meth:`ChallengeScene.bddl` - the task's own BDDL file with the added objects (clutter,
   look-alikes, obstacles) declared, so that LIBERO loads their assets the way it loads any object.
   The goal, and so LIBERO's success predicate, is untouched.
2. :meth:`ChallengeScene.bind` - once per build: where each added object's joint sits in the
   MuJoCo state, its resting height and orientation, its footprint; the original light, camera and
   material values.
3. :meth:`ChallengeScene.expand_state` - per episode: the official init state of the task's own
   objects (unchanged), plus collision-free poses for the added objects that depend only on the
   scene seed and that init state.
4. :meth:`ChallengeScene.apply_appearance` - light, camera and material values from the scene
   seed (the same for every task and init state: it is the scene's look).

Random streams, all from the scene seed: which assets (seed, task), the look (seed), the poses
(seed, task, CRC-32 of the init state's bytes).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from glovla.challenge import assets
from glovla.challenge.perturbations import SceneSpec
from glovla.sim.env import _BodyBox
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

class SceneBuildError(RuntimeError):
    """A scene that cannot be built for a task or an init state (e.g. no collision-free pose)."""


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


# ---------------------------------------------------------------------------------- BDDL
def scene_bddl(source: str, added: tuple[AddedObject, ...]) -> str:
    """``source`` (a LIBERO-Object BDDL text) with ``added`` declared, each parked far away.

    Adds one floor region per object (``glovla_park_i``), the object to ``:objects`` and an
    ``(On obj floor_glovla_park_i)`` to ``:init``. Nothing else changes: same goal, same
    objects of interest, so LIBERO's success predicate is the clean task's.
    """
    if not added:
        return source
    for marker in ("(:regions", "(:objects", "(:init"):
        if source.count(marker) != 1:
            raise SceneBuildError(f"unexpected BDDL layout: {marker!r} appears {source.count(marker)} times")
    x0 = PLACEMENT["park_x"]
    regions = "".join(
        f"\n      (glovla_park_{i}\n          (:target floor)\n          (:ranges (\n"
        f"              ({x0 + 0.3 * i:.3f} 1.000 {x0 + 0.3 * i + 0.01:.3f} 1.010)\n"
        f"            )\n          )\n      )"
        for i in range(len(added))
    )
    objects = "".join(f"\n    {o.name} - {o.category}" for o in added)
    inits = "".join(f"\n    (On {o.name} floor_glovla_park_{i})" for i, o in enumerate(added))
    out = _append_to_block(source, "(:regions", regions)
    out = _append_to_block(out, "(:objects", objects)  # last, so their joints come last
    return _append_to_block(out, "(:init", inits)


def _append_to_block(text: str, head: str, body: str) -> str:
    """Insert ``body`` just before the parenthesis that closes the block opened by ``head``."""
    start = text.index(head)
    depth = 0
    for i in range(start, len(text)):
        if text[i] == "(":
            depth += 1
        elif text[i] == ")":
            depth -= 1
            if depth == 0:
                return text[:i].rstrip() + body + "\n  " + text[i:]
    raise SceneBuildError(f"unbalanced parentheses after {head!r} in the BDDL")


# ---------------------------------------------------------------------------------- geometry
def _quat_z(yaw: float) -> np.ndarray:
    """Rotation about world z, quaternion (w, x, y, z) as MuJoCo stores it."""
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (w, x, y, z) quaternions."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def _quat_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.r_[math.cos(angle / 2), math.sin(angle / 2) * axis]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from point ``p`` to segment ``ab`` in the plane, m."""
    ab = b - a
    den = float(ab @ ab)
    s = 0.0 if den < 1e-12 else float(np.clip((p - a) @ ab / den, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * ab)))


def body_points_xy(raw, data, geoms) -> np.ndarray:
    """Floor-plane points (N, 2) of collision ``geoms`` (one body subtree's), world frame, m.

    Mesh geoms contribute their vertices, other geoms the corners of their bounding boxes, so a
    round object's footprint is its circle, not the circle around its bounding box. ``geoms`` is
    e.g. the ``geoms`` of the simulator's per-object bounding box (``glovla.sim.env._BodyBox``).
    """
    import mujoco

    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    pts = []
    for g in geoms:
        R = np.asarray(data.geom_xmat[g]).reshape(3, 3)
        if raw.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            m = int(raw.geom_dataid[g])
            a, n = int(raw.mesh_vertadr[m]), int(raw.mesh_vertnum[m])
            local = np.asarray(raw.mesh_vert[a:a + n], dtype=float)
        else:
            aabb = np.asarray(raw.geom_aabb[g])
            local = aabb[:3] + signs * aabb[3:]
        pts.append((local @ R.T + np.asarray(data.geom_xpos[g]))[:, :2])
    return np.concatenate(pts, axis=0)


def body_height(raw, data, body_id: int) -> float:
    """Height of a body subtree's collision geometry (box corners), m."""
    lo, hi = _BodyBox(raw, body_id).bounds(data)
    return float(hi[2] - lo[2])


def footprint_of(points_xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (2,) and radius (m) of the circle around ``points_xy`` centred on their xy box."""
    lo, hi = points_xy.min(axis=0), points_xy.max(axis=0)
    c = (lo + hi) / 2
    return c, float(np.linalg.norm(points_xy - c, axis=1).max())


_BINS = 72  # radial footprint resolution: 5 deg
_SMOOTH_BINS = 6  # an extent is the largest within +-30 deg of the direction asked


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Vertices (K, 2) of the convex hull of ``points_xy``, counter-clockwise (monotone chain)."""
    pts = np.unique(np.round(np.asarray(points_xy, dtype=float), 9), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def chain(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(chain(pts) + chain(pts[::-1]))


def _hull_boundary(hull: np.ndarray, step: float = 0.002) -> np.ndarray:
    """Points every ``step`` m along the closed polygon ``hull`` (K, 2), its vertices included."""
    out = []
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        out.append(a + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b - a))
    return np.concatenate(out, axis=0)


def _inside_convex(hull: np.ndarray, p: np.ndarray) -> bool:
    if len(hull) < 3:
        return False
    e = np.roll(hull, -1, axis=0) - hull
    d = p - hull
    return bool(np.all(e[:, 0] * d[:, 1] - e[:, 1] * d[:, 0] >= -1e-12))


def radial_profile(points_xy: np.ndarray, center: np.ndarray) -> np.ndarray:
    """Extent of a footprint from ``center`` per direction, (72,) m, smoothed over +-30 deg.

    A mug is a disc plus a handle on one side: its circle is the handle's, but in most directions
    it ends at the disc. Checking the extent toward each neighbour packs such objects much tighter
    than circles, still conservatively (the +-30 deg window covers parts that stick out obliquely).

    The extent is measured to the boundary of the points' convex hull, sampled every 2 mm, not to
    the points themselves: a box geom gives only its corners, and a thin book measured at its
    four corners has no extent at all across its faces (a bug found in hard-08, where look-alikes
    were placed into the book's faces and the book was thrown out of the scene). A ``center``
    outside the hull (a shape no radial profile describes) gets its circle in every direction.
    """
    center = np.asarray(center, dtype=float)
    hull = convex_hull(points_xy)
    if not _inside_convex(hull, center):
        radius = float(np.linalg.norm(np.asarray(points_xy) - center, axis=1).max())
        return np.full(_BINS, radius)
    d = _hull_boundary(hull) - center
    ang = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
    idx = np.minimum((ang / (2 * np.pi) * _BINS).astype(int), _BINS - 1)
    r = np.zeros(_BINS)
    np.maximum.at(r, idx, np.linalg.norm(d, axis=1))
    k = np.arange(-_SMOOTH_BINS, _SMOOTH_BINS + 1)
    return np.array([r[(i + k) % _BINS].max() for i in range(_BINS)])


def added_object_penetrations(raw, data, geoms_of: dict, depth: float = 0.002) -> list[tuple[str, str, float]]:
    """Contacts deeper than ``depth`` m between the added objects and anything but the floor.

    Args:
        raw, data: the MuJoCo model and data.
        geoms_of: ``{added object name: its collision geom ids}`` (the simulator's ``_BodyBox.geoms``).

    Returns ``[(added body, other body, distance m < 0)]``. A placement that passes the footprint
    rules but interpenetrates in the real geometry would be thrown apart by the solver at the
    first step; :meth:`glovla.sim.LiberoSim.reset` refuses such a scene instead.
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


@dataclass
class _Footprint:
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
        return float(self.radial[int(np.mod(a, 2 * math.pi) / (2 * math.pi) * _BINS) % _BINS])


def _gap_between(a: _Footprint, b: _Footprint) -> float:
    """Free distance between two footprints along the line of their centres, m (< 0: overlap)."""
    d = b.center - a.center
    return float(np.linalg.norm(d)) - a.extent(d) - b.extent(-d)


@dataclass
class _Bound:
    """What :meth:`ChallengeScene.bind` learns about one added object in the built model."""

    obj: AddedObject
    qpos_adr: int
    qvel_adr: int
    z0: float  # resting height of the body origin, m
    quat0: np.ndarray  # resting orientation (w, x, y, z)
    offset_xy: np.ndarray  # footprint centre minus body origin at rest (yaw 0), m
    radius: float  # footprint radius, m
    radial: np.ndarray  # (72,) footprint extents at yaw 0, m (see radial_profile)
    height: float  # of the collision geometry, m


class ChallengeScene:
    """One scene spec applied to one task (see the module docstring).

    Args:
        spec: the scene.
        task: the LIBERO-Object task.
    """

    def __init__(self, spec: SceneSpec, task: TaskSpec):
        self.spec = spec
        self.task = task
        self.added = plan_objects(spec, task)
        self._bound: list[_Bound] = []
        self._clean_nq = self._clean_nv = None
        self._orig: dict = {}
        self.look = self._sample_look()

    @property
    def bddl_name(self) -> str:
        return f"{self.spec.id}__{self.task.name}.bddl"

    def bddl(self, source: str) -> str:
        return scene_bddl(source, self.added)

    # ------------------------------------------------------------------ binding
    def bind(self, inner_env) -> None:
        """Learn the layout of the built model (added objects' joints, rest poses, footprints).

        Called once after the environment is built and reset (added objects at their parked poses).
        """
        import mujoco

        sim = inner_env.sim
        model, data = sim.model, sim.data
        raw = model._model if hasattr(model, "_model") else model
        self._bound = []
        for obj in self.added:
            jid = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_JOINT, f"{obj.name}_joint0")
            if jid < 0 or raw.jnt_type[jid] != mujoco.mjtJoint.mjJNT_FREE:
                raise SceneBuildError(f"added object {obj.name} has no free joint in the built model")
            qa, va = int(raw.jnt_qposadr[jid]), int(raw.jnt_dofadr[jid])
            body = inner_env.obj_body_id[obj.name]
            pts = body_points_xy(raw, data, _BodyBox(raw, body).geoms)
            center, radius = footprint_of(pts)
            pos = np.asarray(data.qpos[qa:qa + 3]).copy()
            quat = np.asarray(data.qpos[qa + 3:qa + 7]).copy()
            # The sampler may have turned the object about z; measure the footprint at yaw 0.
            yaw = math.atan2(2 * (quat[0] * quat[3] + quat[1] * quat[2]), 1 - 2 * (quat[2] ** 2 + quat[3] ** 2))
            rot = np.array([[math.cos(-yaw), -math.sin(-yaw)], [math.sin(-yaw), math.cos(-yaw)]])
            local = (pts - center) @ rot.T
            self._bound.append(_Bound(
                obj, qa, va, float(pos[2]), _quat_mul(_quat_z(-yaw), quat), rot @ (center - pos[:2]), radius,
                radial_profile(local, np.zeros(2)), body_height(raw, data, body),
            ))
        # The added objects' joints come last (LIBERO adds objects in :objects order, ours after
        # the task's own), so the official state is a prefix of ours. Checked, not assumed:
        k = len(self.added)
        self._clean_nq, self._clean_nv = raw.nq - 7 * k, raw.nv - 6 * k
        if k and (min(b.qpos_adr for b in self._bound) != self._clean_nq
                  or min(b.qvel_adr for b in self._bound) != self._clean_nv):
            raise SceneBuildError("added objects' joints are not the last in the model; cannot map init states")
        self._remember_appearance(raw)
        self.robot_base_xy = np.asarray(data.body_xpos[raw.body("robot0_base").id][:2]).copy()

    @property
    def clean_state_dim(self) -> int:
        """Length of a clean (official) flattened state: time + qpos + qvel."""
        return 1 + self._clean_nq + self._clean_nv

    # ------------------------------------------------------------------ poses
    def expand_state(self, state: np.ndarray) -> np.ndarray:
        """Official init state (clean layout) -> full state with the added objects parked at rest."""
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (self.clean_state_dim,):
            raise ValueError(
                f"scene {self.spec.id}: init state must have shape ({self.clean_state_dim},) "
                f"(the clean {self.task.short_name} layout), got {state.shape}"
            )
        nq0 = self._clean_nq
        k = len(self._bound)
        qpos = np.concatenate([state[1:1 + nq0], np.zeros(7 * k)])
        qvel = np.concatenate([state[1 + nq0:], np.zeros(6 * k)])
        for i, b in enumerate(self._bound):
            qpos[b.qpos_adr:b.qpos_adr + 7] = np.r_[PLACEMENT["park_x"] + 0.3 * i, 1.0, b.z0, b.quat0]
        return np.concatenate([state[:1], qpos, qvel])

    def pose_rng(self, state: np.ndarray) -> np.random.Generator:
        crc = zlib.crc32(np.ascontiguousarray(np.asarray(state, dtype=np.float64)).tobytes())
        return np.random.default_rng([self.spec.seed, self.task.index, 1, crc])

    def place(self, official_state: np.ndarray, scene_footprints: dict, eef_xy: np.ndarray,
              target_height: float = 1.0) -> dict[str, tuple]:
        """Collision-free poses for the added objects: ``{name: (x, y, yaw)}`` (m, m, rad).

        Args:
            official_state: the init state (clean layout); with the scene seed it fixes the poses.
            scene_footprints: ``{name: (center_xy, radius)}`` of the task's own objects at that
                state (see :func:`footprint_of`), m.
            eef_xy: the gripper's start position in the floor plane, m.
            target_height: height of the target's collision box, m (flat targets get more room).
        """
        P = PLACEMENT
        rng = self.pose_rng(official_state)
        fps = {n: _Footprint(np.asarray(c, float), float(r)) for n, (c, r) in scene_footprints.items()}
        target, basket = fps[self.task.object_name], fps[self.task.basket_name]
        others = [f for n, f in fps.items() if n not in (self.task.object_name, self.task.basket_name)]
        start = np.asarray(eef_xy, dtype=float)[:2]
        placed: list[_Footprint] = []
        poses: dict[str, tuple] = {}

        def clear_of(me: _Footprint, fps, gap):
            return all(_gap_between(me, f) >= gap for f in fps)

        def inside(c):
            return (P["workspace_x"][0] <= c[0] <= P["workspace_x"][1]
                    and P["workspace_y"][0] <= c[1] <= P["workspace_y"][1]
                    and np.linalg.norm(c - self.robot_base_xy) >= P["robot_base_clearance"])

        path = target.center - start
        normal = np.array([-path[1], path[0]]) / max(np.linalg.norm(path), 1e-9)
        for b in self._bound:
            r, role = b.radius, b.obj.role
            gap_target = P["gap_target"][role]
            if target_height < P["flat_height"] and b.height > P["tall_height"]:
                gap_target = max(gap_target, P["gap_target_flat"])
            near = (self.spec.get("distraction").params["near"] if role == "distractor" else None)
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
                me = _Footprint(c, r, b.radial, yaw)
                if not clear_of(me, [target], gap_target) or not clear_of(me, [basket], P["gap_basket"]):
                    continue
                gap = P["gap_obstacle"] if role == "obstacle" else P["gap_objects"]
                if not clear_of(me, others + placed, gap):
                    continue
                if role == "clutter" and min(
                    _segment_distance(c, start, target.center), _segment_distance(c, target.center, basket.center)
                ) < r + P["corridor_clearance"]:
                    continue
                if role == "distractor" and _segment_distance(c, target.center, basket.center) < r + P["gap_objects"]:
                    continue
                placed.append(me)
                poses[b.obj.name] = (float(c[0]), float(c[1]), yaw)
                break
            else:
                raise SceneBuildError(
                    f"scene {self.spec.id}, task {self.task.short_name}: no collision-free pose for "
                    f"{b.obj.role} {b.obj.name} after {P['tries']} tries"
                )
        return poses

    def write_poses(self, qpos: np.ndarray, poses: dict[str, tuple]) -> None:
        """Write ``poses`` from :meth:`place` into ``qpos`` (in place)."""
        for b in self._bound:
            x, y, yaw = poses[b.obj.name]
            rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
            origin = np.array([x, y]) - rot @ b.offset_xy  # footprint centre at (x, y)
            qpos[b.qpos_adr:b.qpos_adr + 7] = np.r_[origin, b.z0, _quat_mul(_quat_z(yaw), b.quat0)]

    # ------------------------------------------------------------------ appearance
    def _sample_look(self) -> dict:
        """Light, camera and material changes of the scene, from its seed (same for every task)."""
        rng = np.random.default_rng([self.spec.seed, 2])
        look: dict = {}
        p = self.spec.get("illumination")
        if p is not None:
            q = p.params
            mode = p.options.get("mode") or ("dark" if rng.random() < 0.5 else "bright")
            u = rng.uniform(-1, 1, 3)
            look["light"] = {
                "mode": mode,
                "scale": q["dark_scale"] if mode == "dark" else q["bright_scale"],
                "color": np.clip(1.0 + q["tint"] * u / max(np.abs(u).max(), 1e-9), 0.0, 2.0),
                "tilt_axis": np.r_[rng.normal(size=2), 0.0],
                "tilt_rad": math.radians(q["tilt_deg"]),
            }
        p = self.spec.get("visual_shift")
        if p is not None:
            q = p.params
            shift = rng.normal(size=3)
            look["camera"] = {
                "shift": q["cam_shift"] * shift / np.linalg.norm(shift),
                "rot_axis": rng.normal(size=3),
                "rot_rad": math.radians(q["cam_rot_deg"]),
                "fov_delta": q["fov_deg"] * (1 if rng.random() < 0.5 else -1),
            }
            look["materials"] = {
                "tint": {m: np.clip(1.0 + q["tint"] * rng.uniform(-1, 1, 3), 0.0, 1.5) for m in _MATERIALS},
                "retexture": bool(q["retexture"]),
                "pick": rng.random(len(_MATERIALS)),
            }
        return look

    def _remember_appearance(self, raw) -> None:
        import mujoco

        cam = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_CAMERA, "agentview")
        mats = {m: mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_MATERIAL, m) for m in _MATERIALS}
        tex2d = {mujoco.mj_id2name(raw, mujoco.mjtObj.mjOBJ_TEXTURE, t): t for t in range(raw.ntex)
                 if raw.tex_type[t] == mujoco.mjtTexture.mjTEXTURE_2D}
        self._orig = {
            "light_diffuse": raw.light_diffuse.copy(),
            "light_ambient": raw.light_ambient.copy(),
            "light_specular": raw.light_specular.copy(),
            "light_dir": raw.light_dir.copy(),
            "headlight": (raw.vis.headlight.ambient.copy(), raw.vis.headlight.diffuse.copy(),
                          raw.vis.headlight.specular.copy()),
            "cam": cam,
            "cam_pos": raw.cam_pos[cam].copy(),
            "cam_quat": raw.cam_quat[cam].copy(),
            "cam_fovy": float(raw.cam_fovy[cam]),
            "mats": mats,
            "mat_rgba": {m: raw.mat_rgba[i].copy() for m, i in mats.items() if i >= 0},
            "mat_texid": {m: raw.mat_texid[i].copy() for m, i in mats.items() if i >= 0},
            "arena_textures": [tex2d[n] for n in _ARENA_TEXTURES if n in tex2d],
        }

    def apply_appearance(self, model) -> None:
        """Set light, camera and material values (from the originals, so calling twice is a no-op)."""
        raw = model._model if hasattr(model, "_model") else model
        o = self._orig
        if not o:
            raise RuntimeError("bind() first")
        raw.light_diffuse[:] = o["light_diffuse"]
        raw.light_ambient[:] = o["light_ambient"]
        raw.light_specular[:] = o["light_specular"]
        raw.light_dir[:] = o["light_dir"]
        hl = raw.vis.headlight
        hl.ambient[:], hl.diffuse[:], hl.specular[:] = (a.copy() for a in o["headlight"])
        cam = o["cam"]
        raw.cam_pos[cam] = o["cam_pos"]
        raw.cam_quat[cam] = o["cam_quat"]
        raw.cam_fovy[cam] = o["cam_fovy"]
        for m, i in o["mats"].items():
            if i >= 0:
                raw.mat_rgba[i] = o["mat_rgba"][m]
                raw.mat_texid[i] = o["mat_texid"][m]
        light = self.look.get("light")
        if light is not None:
            s, col = light["scale"], light["color"]
            raw.light_diffuse[:] = o["light_diffuse"] * s * col
            raw.light_ambient[:] = o["light_ambient"] * s * col
            raw.light_specular[:] = o["light_specular"] * s
            hl.ambient[:] = o["headlight"][0] * s * col
            hl.diffuse[:] = o["headlight"][1] * s * col
            hl.specular[:] = o["headlight"][2] * s
            import mujoco

            q = _quat_axis_angle(light["tilt_axis"], light["tilt_rad"])
            for i in range(raw.nlight):
                d = np.zeros(3)
                mujoco.mju_rotVecQuat(d, o["light_dir"][i], q)
                raw.light_dir[i] = d / np.linalg.norm(d)
        camera = self.look.get("camera")
        if camera is not None:
            raw.cam_pos[cam] = o["cam_pos"] + camera["shift"]
            raw.cam_quat[cam] = _quat_mul(_quat_axis_angle(camera["rot_axis"], camera["rot_rad"]), o["cam_quat"])
            raw.cam_fovy[cam] = o["cam_fovy"] + camera["fov_delta"]
        mats = self.look.get("materials")
        if mats is not None:
            texs = o["arena_textures"]
            for j, (m, i) in enumerate(o["mats"].items()):
                if i < 0:
                    continue
                raw.mat_rgba[i, :3] = o["mat_rgba"][m][:3] * mats["tint"][m]
                cur = int(o["mat_texid"][m][1])
                choices = [t for t in texs if t != cur]
                if mats["retexture"] and choices:
                    raw.mat_texid[i, 1] = choices[int(mats["pick"][j] * len(choices)) % len(choices)]


#: Materials a visual shift recolours (and retextures): the floor and the walls.
_MATERIALS = ("floorplane", "walls_mat")
#: 2D textures of LIBERO's floor arena that the floor and walls may swap between.
_ARENA_TEXTURES = ("texplane", "tex-wall", "tex-living_room")
