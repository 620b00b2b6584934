"""A LIBERO-Plus variant built for its task: what :class:`glovla.sim.LiberoSim` calls.

:class:`PlusScene` implements the simulator's :class:`glovla.sim.scene.BuiltScene` protocol
(with its optional members) for the exactly reproduced axes:

- **camera**: the agentview's pose from :func:`glovla.liberoplus.camera.camera_pose`, written
  into the built model (the wrist camera never moves);
- **robot_init**: after the init state is loaded, the seven arm joints are set to LIBERO-Plus's
  pose N (velocities zero). LIBERO-Plus puts the pose into the robot model's ``init_qpos``, which
  ``env.reset()`` applies, but its evaluation then loads the base task's init state
  (``set_init_state``), and that state holds the arm joints too, so upstream the pose is
  overwritten before the first step (what survives is the OSC controller's nullspace target,
  which robosuite takes from ``init_qpos``). We apply the pose after the state, as the axis
  intends, and set the nullspace target to it as upstream does; the objects stay where the init
  state puts them;
- **language**: the variant's BDDL (the base task's with a rewritten ``:language``) is loaded,
  and its instruction is the episode's (FullVLA gets it as its prompt);
- **noise**: the agentview frame is rendered at LIBERO-Plus's 256 x 256, corrupted
  (:mod:`glovla.liberoplus.noise`) and area-resized to the policy's size; the wrist camera is
  untouched. The corruption's randomness is seeded by the variant and the frame's index in the
  episode, so an episode is reproducible;
- **layout (level files)**: the variant's BDDL (regions moved) and its own start state.

Light, background and layout-add variants need LIBERO-Plus's asset archive (scene XMLs,
textures, new objects), which cannot be downloaded here; they are approximated with LIBERO's own
assets (:mod:`glovla.liberoplus.approx`) and labelled so (``Variant.exact`` is false).

LIBERO-Plus evaluates each variant once, from init state 0 of its base task (a layout variant:
from its own single state); here any of the base task's init states may be chosen.
"""

from __future__ import annotations

import re
import zlib
from dataclasses import dataclass

import numpy as np

from glovla.challenge.perturbations import SceneBuildError
from glovla.liberoplus import approx as A
from glovla.liberoplus.camera import FLOOR_AGENTVIEW_POS, FLOOR_AGENTVIEW_QUAT, camera_pose
from glovla.liberoplus.variants import Variant, parse_variant
from glovla.sim.tasks import TaskSpec, get_task

#: LIBERO-Plus's suite name for LIBERO-Object.
SUITE = "libero_object"
#: The agentview camera's name in LIBERO's scenes.
AGENTVIEW = "agentview"

_LANGUAGE = re.compile(r"\(:language\s+([^)]*)\)")


def bddl_instruction(text: str) -> str:
    """The ``(:language ...)`` of a BDDL text, whitespace collapsed (LIBERO's parser keeps the words)."""
    m = _LANGUAGE.search(text)
    if m is None:
        raise SceneBuildError("BDDL has no (:language ...) entry")
    return " ".join(m.group(1).split())


def task_of(variant: Variant) -> TaskSpec:
    """The LIBERO-Object task a variant is built on."""
    try:
        return get_task(variant.base)
    except KeyError:
        raise SceneBuildError(f"variant {variant.name}: base task {variant.base!r} is not a LIBERO-Object task") \
            from None


class PlusScene:
    """One LIBERO-Plus variant built for its task (see the module docstring).

    Args:
        variant: the parsed variant.
        task: its base task (checked).
        data: a :class:`~glovla.liberoplus.data.LiberoPlusData` (default: the process's reader).
    """

    def __init__(self, variant: Variant, task: TaskSpec, data=None):
        if task_of(variant) != task:
            raise SceneBuildError(f"variant {variant.name} belongs to task {variant.base}, not {task.name}")
        if data is None:
            from glovla.liberoplus.data import default_data

            data = default_data()
        self.variant = variant
        self.task = task
        self._bddl = data.bddl(SUITE, variant.bddl_stem) if variant.has_own_bddl else None
        self._state = data.layout_state(SUITE, variant.name) if variant.has_own_state else None
        self._light = A.sample_light(variant.name) if variant.axis == "light" else None
        self._background = (A.pick_background(variant.name, variant.background_kind)
                            if variant.axis == "background" else {})
        self.added: dict[str, str] = {}  # layout-add: {LIBERO-Plus object name: our substitute's}
        if variant.added:
            base = data.bddl(SUITE, variant.base)
            subs = A.substitutes(self._bddl, [o.rsplit("_", 1)[0] for o in _object_names(base)])
            taken = {}
            for o in _object_names(base):
                cat, _, n = o.rpartition("_")
                taken[cat] = max(taken.get(cat, 0), int(n))
            self._bddl, self.added = A.substitute_bddl(self._bddl, subs, taken)
        self._added_pose: dict[str, tuple] = {}
        self._light_orig: dict | None = None
        self._arm = data.arm_pose(variant.robot_init) if variant.robot_init else None
        self.instruction = bddl_instruction(self._bddl) if variant.axis == "language" else None
        self._cam_pose = camera_pose(variant.camera)
        self._cam = -1
        self._arm_qpos = self._arm_qvel = None
        self._frames = 0

    @property
    def id(self) -> str:
        return self.variant.name

    @property
    def bddl_name(self) -> str:
        return f"liberoplus__{self.variant.name}.bddl"

    def bddl(self, source: str) -> str:
        return self._bddl if self._bddl is not None else source

    # ------------------------------------------------------------------ binding
    def bind(self, inner_env) -> None:
        """Find the agentview camera and the arm joints; check the camera is LIBERO's floor agentview."""
        import mujoco

        raw = inner_env.sim.model._model
        self._cam = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_CAMERA, AGENTVIEW)
        if self._cam < 0:
            raise SceneBuildError(f"variant {self.variant.name}: the built model has no {AGENTVIEW} camera")
        q0 = np.asarray(FLOOR_AGENTVIEW_QUAT) / np.linalg.norm(FLOOR_AGENTVIEW_QUAT)
        if not (np.allclose(raw.cam_pos[self._cam], FLOOR_AGENTVIEW_POS, atol=1e-9)
                and np.allclose(raw.cam_quat[self._cam], q0, atol=1e-9)):
            raise SceneBuildError(
                f"variant {self.variant.name}: the agentview is not LIBERO's floor-scene camera "
                f"(pos {raw.cam_pos[self._cam].tolist()}), which LIBERO-Plus's camera axis moves")
        robot = inner_env.robots[0]
        self._arm_qpos = np.asarray(robot._ref_joint_pos_indexes)
        self._arm_qvel = np.asarray(robot._ref_joint_vel_indexes)
        if self._state is not None:
            dim = 1 + raw.nq + raw.nv
            if self._state.shape != (dim,):
                raise SceneBuildError(f"variant {self.variant.name}: its state has {self._state.size} values, "
                                      f"the built model needs {dim}")
        self._apply_camera(raw)
        self._light_orig = A.remember_light(raw)
        if self._light is not None:
            A.apply_light(raw, self._light_orig, self._light)
        if self._background:
            from glovla.sim.libero_setup import libero_path

            root = f"{libero_path('assets')}/textures"
            imgs = {}
            for tex, file in self._background.items():
                tid = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_TEXTURE, tex)
                if tid < 0:
                    raise SceneBuildError(f"variant {self.variant.name}: the built model has no texture {tex}")
                imgs[tex] = A.texture_pixels(f"{root}/{file}", int(raw.tex_width[tid]), int(raw.tex_height[tid]))
            A.replace_textures(raw, inner_env.sim._render_context_offscreen, imgs)
        data = inner_env.sim.data
        self._added_pose = {}
        for new in self.added.values():  # where LIBERO's sampler put each substitute: its rest height
            jid = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_JOINT, f"{new}_joint0")
            if jid < 0:
                raise SceneBuildError(f"variant {self.variant.name}: substitute {new} has no free joint")
            qa = int(raw.jnt_qposadr[jid])
            self._added_pose[new] = (qa, float(data.qpos[qa + 2]), np.asarray(data.qpos[qa + 3:qa + 7]).copy())

    def _apply_camera(self, raw) -> None:
        pos, quat = self._cam_pose
        raw.cam_pos[self._cam] = pos
        raw.cam_quat[self._cam] = quat / np.linalg.norm(quat)  # as MuJoCo's compiler stores it

    # ------------------------------------------------------------------ optional members
    def init_states(self, official: np.ndarray) -> np.ndarray:
        """A layout variant's own single state (1, D); otherwise the base task's official states."""
        return official if self._state is None else self._state.reshape(1, -1)

    def render_size(self, camera: str, size: int) -> int:
        from glovla.liberoplus.noise import UPSTREAM_SIZE

        return UPSTREAM_SIZE if self.variant.noise and camera == AGENTVIEW else size

    def postprocess(self, camera: str, image: np.ndarray) -> np.ndarray:
        """Sensor noise on the agentview frame (see the module docstring); other frames unchanged."""
        if not self.variant.noise or camera != AGENTVIEW:
            return image
        from glovla.liberoplus.noise import corrupt

        rng = np.random.default_rng([zlib.crc32(self.variant.name.encode()), self._frames])
        self._frames += 1
        return corrupt(image, self.variant.noise, rng)

    # ------------------------------------------------------------------ per episode
    def reset(self, sim, state) -> None:
        """Load ``state``, then the variant's camera and arm pose (see the module docstring)."""
        env = sim.raw_env
        inner = env.env
        self._apply_camera(inner.sim.model._model)
        self._frames = 0
        if self._light is not None:
            A.apply_light(inner.sim.model._model, self._light_orig, self._light)
        state = np.asarray(state, dtype=np.float64)
        if self._added_pose:
            state = self._place_substitutes(state)
        env.set_init_state(state)
        if self._added_pose:
            from glovla.sim.bodies import penetrations

            boxes = sim.body_boxes()
            raw, data = inner.sim.model._model, inner.sim.data
            bad = penetrations(raw, data, {n: boxes[n].geoms for n in self._added_pose}, depth=PENETRATION_M)
            if bad:
                a, b, dist = min(bad, key=lambda x: x[2])
                raise SceneBuildError(f"variant {self.variant.name}: substitute {a} interpenetrates {b} by "
                                      f"{-dist * 1000:.1f} mm where LIBERO-Plus's state puts its new object")
        if self._arm is not None:
            data = inner.sim.data
            data.qpos[self._arm_qpos] = self._arm
            data.qvel[self._arm_qvel] = 0.0
            inner.sim.forward()
            # the OSC controller's nullspace target: robosuite sets it to the model's init_qpos
            # on env.reset(), which upstream is pose N
            inner.robots[0].controller.update_initial_joints(self._arm)


    def _place_substitutes(self, state: np.ndarray) -> np.ndarray:
        """The shipped state with each substitute at its new object's x, y and yaw, upright at its own rest height."""
        from glovla.geometry import Rotation

        state = state.copy()
        for qa, z0, quat0 in self._added_pose.values():
            q = state[1 + qa:1 + qa + 7]  # a view into ``state``
            turn = A.yaw_of(q[3:7]) - A.yaw_of(quat0)
            q[2] = z0
            q[3:7] = (Rotation.about_z(turn) * Rotation.from_wxyz(quat0)).wxyz()
        return state


#: Deepest interpenetration of a layout-add substitute that a reset accepts, m.
PENETRATION_M = 0.002


def _object_names(bddl_text: str) -> list[str]:
    """Object names declared in a BDDL's ``:objects`` block."""
    return [n for names, _cat in A.object_lines(bddl_text) for n in names]


@dataclass(frozen=True)
class PlusSceneBuilder:
    """A LIBERO-Plus variant name as the simulator's :class:`glovla.sim.scene.SceneBuilder`."""

    variant: Variant

    @classmethod
    def of(cls, name: str) -> "PlusSceneBuilder":
        return cls(parse_variant(name))

    @property
    def id(self) -> str:
        return self.variant.name

    @property
    def task(self) -> TaskSpec:
        return task_of(self.variant)

    def build(self, task: TaskSpec) -> PlusScene:
        return PlusScene(self.variant, task)
