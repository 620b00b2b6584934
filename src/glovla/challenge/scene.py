"""A LIBERO-Challenge scene built for one task: what :class:`glovla.sim.LiberoSim` calls.

:class:`ChallengeScene` implements the simulator's :class:`glovla.sim.scene.BuiltScene`
protocol by composing the suite's three concerns:

1. :mod:`glovla.challenge.bddl` - the task's own BDDL file with the added objects (clutter,
   look-alikes, obstacles) declared, so that LIBERO loads their assets the way it loads any object.
   The goal, and so LIBERO's success predicate, is untouched.
2. :mod:`glovla.challenge.placement` - which assets, and per episode collision-free poses for the
   added objects that depend only on the scene seed and the official init state (the task's own
   objects stay where that state puts them).
3. :mod:`glovla.challenge.appearance` - light, camera and material values from the scene seed
   (the same for every task and init state: it is the scene's look).

:meth:`ChallengeScene.bind` learns the built model's layout once per build;
:meth:`ChallengeScene.reset` writes an init state and the look on every episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from glovla.challenge.appearance import apply_look, remember_appearance, sample_look
from glovla.challenge.bddl import scene_bddl
from glovla.challenge.perturbations import SceneBuildError, SceneSpec
from glovla.challenge.placement import PLACEMENT, Bound, place_objects, plan_objects, pose_rng, write_poses
from glovla.geometry import Rotation, footprint_of, quat_mul_wxyz, radial_profile, rotation_2d
from glovla.sim.bodies import BodyBox, body_height, body_points_xy, penetrations
from glovla.sim.tasks import TaskSpec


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
        self._bound: list[Bound] = []
        self._clean_nq = self._clean_nv = None
        self._orig: dict = {}
        self.look = sample_look(spec)

    @property
    def id(self) -> str:
        return self.spec.id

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
            pts = body_points_xy(raw, data, BodyBox(raw, body).geoms)
            center, radius = footprint_of(pts)
            pos = np.asarray(data.qpos[qa:qa + 3]).copy()
            quat = np.asarray(data.qpos[qa + 3:qa + 7]).copy()
            # The sampler may have turned the object about z; measure the footprint at yaw 0.
            yaw = math.atan2(2 * (quat[0] * quat[3] + quat[1] * quat[2]), 1 - 2 * (quat[2] ** 2 + quat[3] ** 2))
            rot = rotation_2d(-yaw)
            local = (pts - center) @ rot.T
            self._bound.append(Bound(
                obj, qa, va, float(pos[2]), quat_mul_wxyz(Rotation.about_z(-yaw).wxyz(), quat),
                rot @ (center - pos[:2]), radius,
                radial_profile(local, np.zeros(2)), body_height(raw, data, body),
            ))
        # The added objects' joints come last (LIBERO adds objects in :objects order, ours after
        # the task's own), so the official state is a prefix of ours. Checked, not assumed:
        k = len(self.added)
        self._clean_nq, self._clean_nv = raw.nq - 7 * k, raw.nv - 6 * k
        if k and (min(b.qpos_adr for b in self._bound) != self._clean_nq
                  or min(b.qvel_adr for b in self._bound) != self._clean_nv):
            raise SceneBuildError("added objects' joints are not the last in the model; cannot map init states")
        self._orig = remember_appearance(raw)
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
        return pose_rng(self.spec, self.task, state)

    def place(self, official_state: np.ndarray, scene_footprints: dict, eef_xy: np.ndarray,
              target_height: float = 1.0) -> dict[str, tuple]:
        """Collision-free poses for the added objects (see :func:`glovla.challenge.placement.place_objects`)."""
        return place_objects(self.spec, self.task, self._bound, self.robot_base_xy, official_state,
                             scene_footprints, eef_xy, target_height)

    def write_poses(self, qpos: np.ndarray, poses: dict[str, tuple]) -> None:
        """Write ``poses`` from :meth:`place` into ``qpos`` (in place)."""
        write_poses(self._bound, qpos, poses)

    # ------------------------------------------------------------------ appearance
    def apply_appearance(self, model) -> None:
        """Set light, camera and material values (from the originals, so calling twice is a no-op)."""
        raw = model._model if hasattr(model, "_model") else model
        if not self._orig:
            raise RuntimeError("bind() first")
        apply_look(raw, self._orig, self.look)

    # ------------------------------------------------------------------ per episode
    def reset(self, sim, state) -> None:
        """Write ``state`` and the scene's look into ``sim`` (:class:`glovla.sim.LiberoSim`).

        ``state`` is either a full state of this scene's model or an official init state in the
        clean task's layout; the added objects are then placed by :meth:`place` (from the scene
        seed and that state) and the result is checked for interpenetration.
        """
        env = sim.raw_env
        state = np.asarray(state, dtype=np.float64)
        self.apply_appearance(env.env.sim.model)
        if state.shape != (self.clean_state_dim,):
            env.set_init_state(state)
            return
        full = self.expand_state(state)
        env.set_init_state(full)  # task objects as official, added objects parked
        inner = env.env
        data = inner.sim.data
        raw = inner.sim.model._model
        added = {o.name for o in self.added}
        all_boxes = sim.body_boxes()
        boxes = {n: b for n, b in all_boxes.items() if n not in added}
        fps = {n: footprint_of(body_points_xy(raw, data, b.geoms)) for n, b in boxes.items()}
        eef = np.asarray(data.site_xpos[inner.robots[0].eef_site_id])
        lo, hi = sim.object_bounds()
        poses = self.place(state, fps, eef[:2], target_height=float(hi[2] - lo[2]))
        nq = inner.sim.model.nq
        self.write_poses(full[1:1 + nq], poses)  # a view: writes into ``full``
        env.set_init_state(full)
        bad = penetrations(raw, data, {n: all_boxes[n].geoms for n in sorted(added)})
        if bad:
            a, b, dist = min(bad, key=lambda x: x[2])
            raise SceneBuildError(f"scene {self.spec.id}, task {self.task.short_name}: placed {a} "
                                  f"interpenetrates {b} by {-dist * 1000:.1f} mm")


@dataclass(frozen=True)
class ChallengeSceneBuilder:
    """A LIBERO-Challenge scene spec as the simulator's :class:`glovla.sim.scene.SceneBuilder`."""

    spec: SceneSpec

    @property
    def id(self) -> str:
        return self.spec.id

    def build(self, task: TaskSpec) -> ChallengeScene:
        return ChallengeScene(self.spec, task)

