"""Training frames for the learned localizer, rendered from clean LIBERO-Object scenes.

The simulator gives the labels for free: every object's center (its collision bounding box's
center, the c_j the controller uses), its projection into the agentview camera and whether any of
it is visible (the segmentation render). Each training episode starts from an official init
state whose movable objects are then moved by a random shift in the floor plane and a random
turn about the vertical (rejected where two objects' footprints would overlap; heights kept, so
they rest as before), and the scripted expert then picks and places the target, so the frames
show the arm approaching, hiding, grasping and carrying the objects as a policy's episode does.
Frames are taken at the episode's start and at random later steps. Half of the init states
(the odd ones) are rendered under the randomized look of :mod:`glovla.randomization`
(procedural floor and wall textures, lights, a camera jitter: by default that module's few cm and
degrees, wider with ``camera_shift_m`` / ``camera_turn_deg``).

Nothing here uses the LIBERO-Challenge scene generator, its level table, its asset lists or its
scene files: the challenge scenes stay evaluation-only. Init states ``>= train_states`` (40-49 by
default) are never rendered, so they stay held out for measuring the localizer's error.

A shard (one task, one look) is an ``.npz`` of plain arrays (loaded with ``allow_pickle=False``):

- ``image`` (N, S, S, 3) uint8 - agentview, OpenCV orientation (rows top-down, x right);
- ``arena`` (N, S, S) bool - the image's floor, wall and sky pixels (not the robot, an object or
  a fixture), same orientation, for the training recipe's background replacement (shards
  rendered before 2026-12-21 have none);
- ``K`` (N, 3, 3), ``cam_to_world`` (N, 4, 4) - the camera as it was (m);
- ``center`` (N, C, 3) m and ``visible`` (N, C) bool - per class, in the order of the shard's
  ``classes`` array (C names); a class absent from the scene, or present twice, is not visible;
- ``task`` (N,) int - the task index; ``t`` (N,) int - the control step of the frame.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from glovla.io import atomic_path
from glovla.localization.learned import category, opencv_frame  # noqa: F401 (re-exported)

#: pixels of a class's segmentation below which it counts as not visible
MIN_VISIBLE_PX = 3


@dataclass(frozen=True)
class FrameConfig:
    """What :func:`render_shard` renders.

    Attributes:
        size: frame side, px.
        camera: the camera (the agentview: it sees the whole workspace and does not move with the arm).
        train_states: official init states ``0 .. train_states - 1`` are rendered (even ones in the
            clean look, odd ones in the randomized look); the rest are held out.
        per_state: frames per expert episode: the first at t = 0, the others at random steps.
        max_steps: the expert's episode ends at success or after this many steps.
        shift_m: largest shift of an object per floor axis, m.
        turn_deg: largest turn of an object about the vertical, deg.
        camera_shift_m: in the randomized look, the agentview camera's position jitter per axis, m
            (default: glovla.randomization's).
        camera_turn_deg: in the randomized look, the largest turn of the agentview camera, deg.
        seed: seeds every perturbation.
    """

    size: int = 128
    camera: str = "agentview"
    train_states: int = 40
    per_state: int = 6
    max_steps: int = 160
    shift_m: float = 0.06
    turn_deg: float = 45.0
    camera_shift_m: float = 0.02
    camera_turn_deg: float = 2.0
    seed: int = 0

    def __post_init__(self):
        if self.size < 16 or self.train_states < 1 or self.per_state < 1:
            raise ValueError(f"FrameConfig: size >= 16, train_states >= 1, per_state >= 1; got {self}")
        if min(self.shift_m, self.turn_deg, self.camera_shift_m, self.camera_turn_deg) < 0:
            raise ValueError("FrameConfig: shift_m, turn_deg, camera_shift_m and camera_turn_deg must be >= 0")


def _yaw_quat(angle: float) -> np.ndarray:
    return np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])  # w, x, y, z


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _overlaps(lo: np.ndarray, hi: np.ndarray, others: list[tuple[np.ndarray, np.ndarray]], gap: float) -> bool:
    return any(lo[0] < b_hi[0] + gap and b_lo[0] < hi[0] + gap and lo[1] < b_hi[1] + gap and b_lo[1] < hi[1] + gap
               for b_lo, b_hi in others)


def perturb_layout(sim, rng: np.random.Generator, shift_m: float, turn_deg: float, gap: float = 0.005) -> int:
    """Move every movable object of the current scene by a random floor-plane shift and turn.

    A move whose footprint (xy bounding box) would come within ``gap`` m of another object's is
    undone. Returns how many objects moved. Heights are kept, so resting objects still rest.
    """
    env = sim.raw_env.env
    data = env.sim.data
    boxes = sim.body_boxes()
    names = [n for n in boxes if n in env.objects_dict and n not in env.fixtures_dict]
    moved = 0
    for name in rng.permutation(names):
        joint = env.objects_dict[name].joints[-1]
        q0 = np.array(data.get_joint_qpos(joint), dtype=np.float64)
        q = q0.copy()
        q[:2] += rng.uniform(-shift_m, shift_m, 2)
        q[3:7] = _quat_mul(_yaw_quat(np.radians(rng.uniform(-turn_deg, turn_deg))), q0[3:7])
        data.set_joint_qpos(joint, q)
        env.sim.forward()
        lo, hi = boxes[name].bounds(data)
        others = [boxes[o].bounds(data) for o in boxes if o != name]
        if _overlaps(lo, hi, others, gap):
            data.set_joint_qpos(joint, q0)
            env.sim.forward()
        else:
            moved += 1
    return moved


def project(points: np.ndarray, k: np.ndarray, cam_to_world: np.ndarray) -> np.ndarray:
    """Pixel coordinates (N, 2) (u right, v down; pixel (j, i) spans [j, j+1) x [i, i+1)) of world
    points (N, 3) m; the inverse of :func:`glovla.localization.learned.lift` at the point's height."""
    world_to_cam = np.linalg.inv(cam_to_world)
    cam = (world_to_cam[:3, :3] @ np.asarray(points, dtype=np.float64).T + world_to_cam[:3, 3:4])
    pix = k @ cam
    return (pix[:2] / pix[2:3]).T


def labels(sim, classes: list[str], camera: str, size: int) -> dict:
    """One frame's labels in the current state: ``center`` (C, 3), ``visible`` (C,), ``K``,
    ``cam_to_world``, and ``arena`` (S, S) bool, the pixels of floor, walls and sky in the frame's
    (OpenCV) orientation, for the training recipe's background replacement; all from one
    segmentation render."""
    env = sim.raw_env.env
    boxes = sim.body_boxes()
    seg = sim.render_bodies(camera, size)
    center = np.zeros((len(classes), 3))
    visible = np.zeros(len(classes), dtype=bool)
    count: dict[str, int] = {}
    for name in boxes:
        cat = category(name)
        count[cat] = count.get(cat, 0) + 1
    data = env.sim.data
    for name, box in boxes.items():
        cat = category(name)
        if cat not in classes or count[cat] != 1:
            continue
        c = classes.index(cat)
        center[c] = box.center(data)
        visible[c] = int((seg == sim.body_id(name)).sum()) >= MIN_VISIBLE_PX
    k, cam_to_world = sim.camera_calibration(camera, size)
    return {"center": center, "visible": visible, "K": k, "cam_to_world": cam_to_world, "arena": sim.arena_of(seg)}


def render_shard(sim, task, look: str, classes: list[str], config: FrameConfig) -> dict[str, np.ndarray]:
    """Frames of one task under one look (``clean``: even init states, ``randomized``: odd ones)."""
    from glovla.expert.rollout import episode_seed
    from glovla.expert.scripted import ScriptedExpert
    from glovla.sim import get_task

    task = get_task(task)
    scene = None
    if look == "randomized":
        from glovla.randomization import RandomizationConfig, RandomizedScene

        scene = RandomizedScene(RandomizationConfig(seed=config.seed, camera_shift_m=config.camera_shift_m,
                                                    camera_turn_deg=config.camera_turn_deg))
    elif look != "clean":
        raise ValueError(f"look must be 'clean' or 'randomized', got {look!r}")
    rng = np.random.default_rng([config.seed, task.index, 0 if look == "clean" else 1])
    out: dict[str, list] = {k: [] for k in ("image", "arena", "K", "cam_to_world", "center", "visible", "task", "t")}
    for i in range(0 if look == "clean" else 1, config.train_states, 2):
        obs = sim.reset(task, i, scene=scene)
        perturb_layout(sim, rng, config.shift_m, config.turn_deg)
        obs = sim.observe()
        expert = ScriptedExpert(sim, seed=episode_seed(config.seed + 7919, task.index, i))
        later = rng.choice(np.arange(1, config.max_steps), size=config.per_state - 1, replace=False)
        when = {0, *(int(t) for t in later)}
        for t in range(config.max_steps):
            if t in when:
                lab = labels(sim, classes, config.camera, config.size)
                out["image"].append(opencv_frame(sim, config.camera, config.size))
                for key in ("arena", "K", "cam_to_world", "center", "visible"):
                    out[key].append(lab[key])
                out["task"].append(task.index)
                out["t"].append(t)
            if sim.success() or t >= max(when):  # nothing left to capture in this episode
                break
            sim.step(expert.infer(obs)["actions"][0])
            obs = sim.observe()
    arrays = {k: np.asarray(v) for k, v in out.items()}
    arrays["classes"] = np.asarray(classes)
    return arrays


def suite_classes(tasks) -> list[str]:
    """Sorted object categories (basket included) declared in the clean BDDL files of ``tasks``."""
    from glovla.sim import get_task
    from glovla.sim.libero_setup import libero_path

    cats: set[str] = set()
    for t in tasks:
        text = Path(f"{libero_path('bddl_files')}/{get_task(t).bddl_file}").read_text()
        block = text[text.index("(:objects"):]
        block = block[:block.index(")")]
        cats |= set(re.findall(r"^\s*\S+\s+-\s+(\S+)\s*$", block, flags=re.M))
    return sorted(cats)


def shard_path(out_dir, task_short: str, look: str) -> Path:
    return Path(out_dir) / f"{task_short}_{look}.npz"


def write_shard(path, arrays: dict[str, np.ndarray]) -> None:
    """``arrays`` as an ``.npz`` written atomically (a crash leaves no half shard)."""
    with atomic_path(path, suffix=".npz.tmp") as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)


def read_shards(paths) -> dict[str, np.ndarray]:
    """Shards concatenated; they must share one class list."""
    parts = []
    classes = None
    for p in paths:
        with np.load(p, allow_pickle=False) as z:
            part = {k: z[k] for k in z.files}
        cl = [str(c) for c in part.pop("classes")]
        if classes is not None and cl != classes:
            raise ValueError(f"{p}: classes {cl} differ from the other shards' {classes}")
        classes = cl
        parts.append(part)
    if not parts:
        raise ValueError("no frame shards")
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    out["classes"] = np.asarray(classes)
    return out


def frames_job(job: dict) -> dict:
    """Worker entry point: render one shard into ``job["path"]`` (skipped when it exists)."""
    from glovla.scenes import worker_simulator

    path = Path(job["path"])
    if not path.is_file():
        sim = worker_simulator(int(job["size"]))
        arrays = render_shard(sim, job["task"], job["look"], list(job["classes"]), FrameConfig(**job["config"]))
        write_shard(path, arrays)
    with np.load(path, allow_pickle=False) as z:
        n = int(z["image"].shape[0])
    return {"path": str(path), "frames": n}


def config_json(config: FrameConfig) -> str:
    from dataclasses import asdict

    return json.dumps(asdict(config), sort_keys=True)
