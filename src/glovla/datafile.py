"""The demo and clip files: their HDF5 schema in one place, reading, writing, and the simulator
they were recorded in.

Layout (LIBERO's / robomimic's, plus glovla's per-step centers)::

    data/                      attrs: env_args (JSON), problem_info (JSON), bddl_file_content,
                                      suite, task, instruction, image_convention, glovla_version
                                      [, expert_config (JSON)]
    data/demo_<i>/             attrs: num_samples, init_index, seed, success
        actions      (T, 7)    float64, LIBERO OSC_POSE actions in [-1, 1]
        states       (T, D)    float64, flattened MuJoCo state before action t
        rewards      (T,)      float32, 1 at the last step of a successful demo
        dones        (T,)      uint8,   1 at the last step
        obs/agentview_rgb     (T, S, S, 3) uint8, gzip  (rotated 180 deg, openpi orientation)
        obs/eye_in_hand_rgb   (T, S, S, 3) uint8, gzip
        obs/ee_pos (T, 3) m;  obs/ee_ori (T, 3) axis-angle rad;  obs/ee_states (T, 6)
        obs/gripper_states (T, 2) m;  obs/joint_states (T, 7) rad
        obs/object_center (T, 3) m;  obs/basket_center (T, 3) m   (c_o, c_b per step)
        obs/target_index (T,) int  (multi-object tasks: which target c_o is, in the task's order)
        obs/agentview_bg, obs/eye_in_hand_bg  (T, S, S) uint8, gzip, optional: 1 where the image
                                   shows the arena (floor, walls, sky), 0 on the robot and objects
                                   (``glovla demos masks``; the recipe's background replacement)

A clip file (``glovla extract``) has the same layout with clips for demos; ``data`` adds
``phase`` (grasp | place), ``r_o`` and ``r_b`` (m, the radii it was cut with, Sec. III-B),
``tasks`` (JSON list) and ``total``, and each clip group ``instruction``, ``phase``, ``task``,
``source_file``, ``source_demo``, ``t0``, ``t1``, ``init_index``.

``env_args`` follows robomimic (``type``, ``env_name``, ``env_kwargs``), with the simulator's
settings under ``env_kwargs.glovla_sim_config`` and the scene under ``env_kwargs.scene`` so that
:func:`simulator_of` rebuilds the simulator a file was recorded in; files written before those
keys rebuild from ``camera_heights`` (the scene then is the clean one).

Files are written to a temporary name and renamed, so a killed run leaves no corrupt file.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import h5py
import numpy as np

import glovla
from glovla.errors import UserError
from glovla.io import atomic_hdf5
from glovla.sim.tasks import TASKS, TaskSpec, get_task

IMAGE_CONVENTION = "rotated_180_openpi"
REQUIRED_DEMO_KEYS = ("actions", "states")
#: ``obs/`` keys the small VLA trains on (both images and the 8D state's parts)
POLICY_OBS_KEYS = ("agentview_rgb", "eye_in_hand_rgb", "ee_pos", "ee_ori", "gripper_states")
#: image key -> its background-mask key (``glovla demos masks``; optional in a file)
MASK_KEYS = {"agentview_rgb": "agentview_bg", "eye_in_hand_rgb": "eye_in_hand_bg"}
#: ``data`` attributes that make a file a clip file
CLIP_ATTRS = ("phase", "r_o", "r_b")


class DemoFileError(UserError, ValueError):
    """A demo file that cannot be used; the message names the file, demo and key."""


# ----------------------------------------------------------------------------- the simulator of a file
def env_args(task: TaskSpec, sim_config=None, scene: str | None = None) -> dict:
    """robomimic-style ``env_args`` of a file recorded in ``task`` with ``sim_config``
    (:class:`~glovla.sim.env.SimConfig`) in ``scene`` (None: the clean scene)."""
    from glovla.sim import SimConfig

    cfg = sim_config or SimConfig()
    return {
        "type": "libero",
        "env_name": task.name,
        "env_kwargs": {
            "bddl_file": task.bddl_file,
            "controller": "OSC_POSE",
            "control_freq": task.suite_spec.control_hz,
            "camera_heights": cfg.image_size,
            "camera_widths": cfg.image_size,
            "camera_names": [cfg.agentview_camera, cfg.wrist_camera],
            "scene": scene,
            "glovla_sim_config": asdict(cfg),
        },
    }


def file_attrs(task: TaskSpec, image_size: int, sim_config=None, scene: str | None = None) -> dict[str, str]:
    """File-level attributes: env metadata and the BDDL problem (robomimic keeps env metadata here)."""
    from glovla.sim import SimConfig
    from glovla.sim.libero_setup import libero_path

    cfg = sim_config or SimConfig(image_size=image_size)
    if cfg.image_size != image_size:
        raise ValueError(f"image_size {image_size} differs from the simulator's {cfg.image_size}")
    bddl_path = Path(libero_path("bddl_files")) / task.bddl_file
    return {
        "env_args": json.dumps(env_args(task, cfg, scene)),
        "problem_info": json.dumps({"problem_name": "libero_floor_manipulation",
                                    "language_instruction": task.instruction}),
        "bddl_file_content": task.bddl(bddl_path.read_text()),
        "suite": task.suite,
        "task": task.short_name,
        "instruction": task.instruction,
        "image_convention": IMAGE_CONVENTION,
        "glovla_version": glovla.__version__,
    }


def env_args_of(path: str | Path) -> dict:
    """The ``env_args`` of a demo or clip file (DemoFileError when it has none or they are not JSON)."""
    with open_demos(path) as f:
        raw = f["data"].attrs.get("env_args")
    if raw is None:
        raise DemoFileError(f"{path}: data: no env_args attribute (cannot tell the simulator it was recorded in)")
    try:
        out = json.loads(raw)
    except (TypeError, ValueError):
        raise DemoFileError(f"{path}: data: env_args is not JSON") from None
    if not isinstance(out, dict) or not isinstance(out.get("env_kwargs"), dict):
        raise DemoFileError(f"{path}: data: env_args has no env_kwargs mapping")
    return out


def sim_config_of(args: dict):
    """The :class:`~glovla.sim.env.SimConfig` an ``env_args`` mapping describes."""
    from glovla.sim import SimConfig

    kw = args["env_kwargs"]
    if "glovla_sim_config" in kw:
        return SimConfig(**kw["glovla_sim_config"])
    h, w = int(kw.get("camera_heights", 0) or 0), int(kw.get("camera_widths", 0) or 0)
    if h != w or h <= 0:
        raise ValueError(f"env_args camera_heights {h} / camera_widths {w}: glovla renders square images")
    return SimConfig(image_size=h)


def simulator_of(path: str | Path):
    """``(simulator, task, scene)``: a new simulator as the one ``path`` was recorded in, the
    task and the scene id (None: clean). Close the simulator when done (it is a context manager)."""
    from glovla.scenes import simulator

    args = env_args_of(path)
    with open_demos(path) as f:
        task = task_of_file(f)
    return simulator(sim_config_of(args)), task, args["env_kwargs"].get("scene")


# ----------------------------------------------------------------------------- writing
def obs_arrays(arr: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A trajectory's arrays (:meth:`~glovla.expert.rollout.Trajectory.arrays`) -> the ``obs/`` datasets."""
    from glovla.geometry import axis_angle_from_xyzw

    ori = np.array([axis_angle_from_xyzw(q) for q in arr["eef_quat"]])
    out = {
        "ee_pos": arr["eef_pos"],
        "ee_ori": ori,
        "ee_states": np.concatenate([arr["eef_pos"], ori], axis=1),
        "gripper_states": arr["gripper_qpos"],
        "joint_states": arr["joint_pos"],
        "object_center": arr["object_center"],
        "basket_center": arr["basket_center"],
    }
    if "target_index" in arr:  # multi-object tasks
        out["target_index"] = arr["target_index"]
    if "image" in arr:
        out["agentview_rgb"] = arr["image"]
        out["eye_in_hand_rgb"] = arr["wrist_image"]
    return out


def write_demos(path: str | Path, attrs: dict, demos: list[tuple[dict, dict[str, np.ndarray]]]) -> Path:
    """Write ``demos`` = [(meta, arrays)] to ``path`` atomically; returns the path.

    ``meta`` holds ``init_index``, ``seed``, ``success``; ``arrays`` is
    :meth:`~glovla.expert.rollout.Trajectory.arrays` output.
    """
    path = Path(path)
    with atomic_hdf5(path) as f:
        data = f.create_group("data")
        for k, v in attrs.items():
            data.attrs[k] = v
        total = 0
        for i, (meta, arr) in enumerate(demos):
            g = data.create_group(f"demo_{i}")
            T = len(arr["actions"])
            total += T
            g.attrs["num_samples"] = T
            for k in ("init_index", "seed"):
                g.attrs[k] = int(meta[k])
            g.attrs["success"] = bool(meta["success"])
            g.create_dataset("actions", data=np.asarray(arr["actions"], np.float64))
            g.create_dataset("states", data=np.asarray(arr["states"], np.float64))
            rewards = np.zeros(T, np.float32)
            rewards[-1] = float(meta["success"])
            dones = np.zeros(T, np.uint8)
            dones[-1] = 1
            g.create_dataset("rewards", data=rewards)
            g.create_dataset("dones", data=dones)
            og = g.create_group("obs")
            for k, v in obs_arrays(arr).items():
                v = np.asarray(v)
                if v.dtype == np.uint8 and v.ndim == 4:
                    og.create_dataset(k, data=v, compression="gzip", compression_opts=4, chunks=(1,) + v.shape[1:])
                else:
                    og.create_dataset(k, data=v)
        data.attrs["total"] = total
    return path


# ----------------------------------------------------------------------------- reading
def fail(path, demo, key, msg) -> DemoFileError:
    where = f"{path}" + (f": {demo}" if demo else "") + (f"/{key}" if key else "")
    return DemoFileError(f"{where}: {msg}")


def check_action_range(path, demo: str, actions: np.ndarray, tol: float = 1e-6) -> None:
    """Raise :class:`DemoFileError` naming file, demo, step and dimension for an action that is not
    a (T, 7) array in LIBERO's [-1, 1] (such a demo cannot be replayed, and a policy trained on it
    would learn commands the simulator refuses)."""
    a = np.asarray(actions)
    if a.ndim != 2 or a.shape[1] != 7:
        raise fail(path, demo, "actions", f"shape {a.shape}; expected (T, 7)")
    bad = np.argwhere(np.abs(a) > 1.0 + tol)
    if len(bad):
        t, d = (int(x) for x in bad[0])
        raise fail(path, demo, "actions", f"step {t}, dimension {d}: {float(a[t, d]):.4g} is outside [-1, 1] "
                                          f"({len(bad)} values out of range)")


def open_demos(path: str | Path) -> h5py.File:
    """Open a demo file read-only, with a clear error for a missing, truncated or foreign file."""
    path = Path(path)
    if not path.is_file():
        raise DemoFileError(f"{path}: no such file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise DemoFileError(f"{path}: not a readable HDF5 file (truncated or corrupt?): {exc}") from None
    if "data" not in f:
        f.close()
        raise fail(path, None, "data", "missing group 'data' (not a LIBERO-layout demo file)")
    return f


def demo_names(f: h5py.File) -> list[str]:
    """Demo group names in numeric order (demo_0, demo_1, ..., demo_10)."""
    names = [k for k in f["data"].keys() if k.startswith("demo_")]
    return sorted(names, key=lambda k: int(k.split("_", 1)[1]) if k.split("_", 1)[1].isdigit() else 1 << 30)


def read_demo(f: h5py.File, name: str, keys: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read ``actions``, ``states`` and the requested ``obs/`` keys, validated.

    Raises :class:`DemoFileError` naming file, demo and key for missing keys, inconsistent
    lengths or non-finite values.
    """
    path = f.filename
    if name not in f["data"]:
        raise fail(path, name, None, "no such demo")
    g = f["data"][name]
    full: dict[str, np.ndarray] = {}
    for k in REQUIRED_DEMO_KEYS + tuple(f"obs/{k}" for k in keys):
        if k not in g:
            raise fail(path, name, k, "missing key")
        try:
            full[k] = np.asarray(g[k][()])
        except OSError as exc:
            raise fail(path, name, k, f"unreadable (truncated file?): {exc}") from None
    T = len(full["actions"])
    for k, v in full.items():
        if len(v) != T:
            raise fail(path, name, k, f"length {len(v)} differs from actions ({T})")
    for k, v in full.items():
        if v.dtype.kind == "f" and not np.all(np.isfinite(v)):
            raise fail(path, name, k, "non-finite values")
    check_action_range(path, name, full["actions"])
    out = {k.split("/")[-1]: v for k, v in full.items()}
    if out["actions"].ndim != 2 or out["actions"].shape[1] != 7:
        raise fail(path, name, "actions", f"shape {out['actions'].shape}, expected (T, 7)")
    return out


def task_of_file(f: h5py.File) -> TaskSpec:
    """The LIBERO-Object task a demo file belongs to: our ``task`` attribute, else LIBERO's
    ``problem_info`` instruction or ``bddl_file_name``, else the file name."""
    attrs = f["data"].attrs
    if "task" in attrs:
        return get_task(str(attrs["task"]))
    candidates = []
    if "problem_info" in attrs:
        try:
            candidates.append(str(json.loads(attrs["problem_info"]).get("language_instruction", "")))
        except (ValueError, TypeError):
            pass
    for key in ("bddl_file_name", "env_name"):
        if key in attrs:
            candidates.append(Path(str(attrs[key])).stem)
    candidates.append(Path(f.filename).stem.removesuffix("_demo"))
    for c in candidates:
        c = c.strip().lower()
        for t in TASKS:
            if c in (t.instruction, t.name) or t.name in c.replace(" ", "_"):
                return t
    raise DemoFileError(f"{f.filename}: cannot tell which LIBERO-Object task it holds (no 'task' attribute, "
                        f"no matching instruction in problem_info, no task name in the file name)")


def extraction_of(paths) -> dict | None:
    """What the clip files in ``paths`` were cut with: ``{"phase", "r_o", "r_b"}`` (radii in m).

    ``None`` when any file is not a clip file (full demos) or the files' phases differ; with
    several files of one phase, the smallest radii (the region every file covers).
    """
    phases, r_o, r_b = set(), [], []
    for path in paths:
        with open_demos(path) as f:
            attrs = f["data"].attrs
            if any(k not in attrs for k in CLIP_ATTRS):
                return None
            phases.add(str(attrs["phase"]))
            r_o.append(float(attrs["r_o"]))
            r_b.append(float(attrs["r_b"]))
    if len(phases) != 1:
        return None
    return {"phase": phases.pop(), "r_o": min(r_o), "r_b": min(r_b)}


def subset_demos(src: str | Path, dst: str | Path, num: int) -> Path:
    """Write the first ``num`` demos of ``src`` (in demo order, file attributes kept) to ``dst``
    atomically, as ``demo_0 .. demo_{num-1}``; returns ``dst``."""
    dst = Path(dst)
    with open_demos(src) as f:
        names = demo_names(f)
        if num < 1 or num > len(names):
            raise DemoFileError(f"{src}: {len(names)} demos; cannot take the first {num}")
        with atomic_hdf5(dst) as out:
            data = out.create_group("data")
            for k, v in f["data"].attrs.items():
                data.attrs[k] = v
            total = 0
            for i, name in enumerate(names[:num]):
                f.copy(f["data"][name], data, name=f"demo_{i}")
                total += int(f["data"][name]["actions"].shape[0])
            data.attrs["total"] = total
    return dst
