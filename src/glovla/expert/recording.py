"""Demo datasets in LIBERO's HDF5 layout: writing, reading, summarizing and replaying.

Layout (as LIBERO / robomimic datasets, plus glovla's per-step centers)::

    data/                      attrs: env_args (JSON), problem_info (JSON), bddl_file_content,
                                      suite, task, instruction, image_convention, glovla_version
    data/demo_<i>/             attrs: num_samples, init_index, seed, success
        actions      (T, 7)    float64, LIBERO OSC_POSE actions
        states       (T, D)    float64, flattened MuJoCo state before action t
        rewards      (T,)      float32, 1 at steps where LIBERO's predicate holds
        dones        (T,)      uint8,   1 at the last step
        obs/agentview_rgb     (T, S, S, 3) uint8, gzip  (rotated 180 deg, openpi orientation)
        obs/eye_in_hand_rgb   (T, S, S, 3) uint8, gzip
        obs/ee_pos (T, 3) m;  obs/ee_ori (T, 3) axis-angle rad;  obs/ee_states (T, 6)
        obs/gripper_states (T, 2) m;  obs/joint_states (T, 7) rad
        obs/object_center (T, 3) m;  obs/basket_center (T, 3) m   (c_o, c_b per step)

Files are written to a temporary name and renamed, so a killed run leaves no corrupt file.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

import glovla
from glovla.io import atomic_path

IMAGE_CONVENTION = "rotated_180_openpi"
REQUIRED_DEMO_KEYS = ("actions", "states")


class DemoFileError(ValueError):
    """A demo file that cannot be used; the message names the file, demo and key."""


def _obs_arrays(arr: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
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
    if "image" in arr:
        out["agentview_rgb"] = arr["image"]
        out["eye_in_hand_rgb"] = arr["wrist_image"]
    return out


def file_attrs(task, image_size: int) -> dict[str, str]:
    """File-level attributes: env metadata and the BDDL problem (robomimic keeps env metadata here)."""
    from glovla.sim.libero_setup import libero_path

    bddl_path = Path(libero_path("bddl_files")) / task.bddl_file
    env_args = {
        "type": "libero",
        "env_name": task.name,
        "env_kwargs": {
            "bddl_file": task.bddl_file,
            "controller": "OSC_POSE",
            "control_freq": task.suite_spec.control_hz,
            "camera_heights": image_size,
            "camera_widths": image_size,
            "camera_names": ["agentview", "robot0_eye_in_hand"],
        },
    }
    return {
        "env_args": json.dumps(env_args),
        "problem_info": json.dumps({"problem_name": "libero_floor_manipulation",
                                    "language_instruction": task.instruction}),
        "bddl_file_content": bddl_path.read_text(),
        "suite": task.suite,
        "task": task.short_name,
        "instruction": task.instruction,
        "image_convention": IMAGE_CONVENTION,
        "glovla_version": glovla.__version__,
    }


def write_demos(path: str | Path, attrs: dict, demos: list[tuple[dict, dict[str, np.ndarray]]]) -> Path:
    """Write ``demos`` = [(meta, arrays)] to ``path`` atomically; returns the path.

    ``meta`` holds ``init_index``, ``seed``, ``success``; ``arrays`` is
    :meth:`~glovla.expert.rollout.Trajectory.arrays` output.
    """
    path = Path(path)
    with atomic_path(path, suffix=".hdf5.tmp") as tmp:
        with h5py.File(tmp, "w") as f:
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
                for k, v in _obs_arrays(arr).items():
                    v = np.asarray(v)
                    if v.dtype == np.uint8 and v.ndim == 4:
                        og.create_dataset(k, data=v, compression="gzip", compression_opts=4, chunks=(1,) + v.shape[1:])
                    else:
                        og.create_dataset(k, data=v)
            data.attrs["total"] = total
    return path


def _fail(path, demo, key, msg) -> DemoFileError:
    where = f"{path}" + (f": {demo}" if demo else "") + (f"/{key}" if key else "")
    return DemoFileError(f"{where}: {msg}")


def check_action_range(path, demo: str, actions: np.ndarray, tol: float = 1e-6) -> None:
    """Raise :class:`DemoFileError` naming file, demo, step and dimension for an action that is not
    a (T, 7) array in LIBERO's [-1, 1] (such a demo cannot be replayed, and a policy trained on it
    would learn commands the simulator refuses)."""
    a = np.asarray(actions)
    if a.ndim != 2 or a.shape[1] != 7:
        raise _fail(path, demo, "actions", f"shape {a.shape}; expected (T, 7)")
    bad = np.argwhere(np.abs(a) > 1.0 + tol)
    if len(bad):
        t, d = (int(x) for x in bad[0])
        raise _fail(path, demo, "actions", f"step {t}, dimension {d}: {float(a[t, d]):.4g} is outside [-1, 1] "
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
        raise _fail(path, None, "data", "missing group 'data' (not a LIBERO-layout demo file)")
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
        raise _fail(path, name, None, "no such demo")
    g = f["data"][name]
    full: dict[str, np.ndarray] = {}
    for k in REQUIRED_DEMO_KEYS + tuple(f"obs/{k}" for k in keys):
        if k not in g:
            raise _fail(path, name, k, "missing key")
        try:
            full[k] = np.asarray(g[k][()])
        except OSError as exc:
            raise _fail(path, name, k, f"unreadable (truncated file?): {exc}") from None
    T = len(full["actions"])
    for k, v in full.items():
        if len(v) != T:
            raise _fail(path, name, k, f"length {len(v)} differs from actions ({T})")
    for k, v in full.items():
        if v.dtype.kind == "f" and not np.all(np.isfinite(v)):
            raise _fail(path, name, k, "non-finite values")
    check_action_range(path, name, full["actions"])
    out = {k.split("/")[-1]: v for k, v in full.items()}
    if out["actions"].ndim != 2 or out["actions"].shape[1] != 7:
        raise _fail(path, name, "actions", f"shape {out['actions'].shape}, expected (T, 7)")
    return out


def info(path: str | Path) -> dict:
    """Summary of a demo file: task, demo count, lengths, success, image size, keys."""
    with open_demos(path) as f:
        data = f["data"]
        names = demo_names(f)
        for n in names:
            if "actions" not in data[n]:
                raise _fail(path, n, "actions", "missing key")
        lengths = [int(data[n]["actions"].shape[0]) for n in names]
        obs_keys = sorted(data[names[0]]["obs"].keys()) if names and "obs" in data[names[0]] else []
        img = data[names[0]]["obs"]["agentview_rgb"].shape[1:3] if "agentview_rgb" in obs_keys else None
        return {
            "file": str(path),
            "suite": str(data.attrs.get("suite", "")),
            "task": str(data.attrs.get("task", "")),
            "instruction": str(data.attrs.get("instruction", "")),
            "demos": len(names),
            "total_steps": int(sum(lengths)),
            "length_min": int(min(lengths)) if lengths else 0,
            "length_mean": float(np.mean(lengths)) if lengths else 0.0,
            "length_max": int(max(lengths)) if lengths else 0,
            "successes": int(sum(bool(data[n].attrs.get("success", False)) for n in names)),
            "image_size": list(map(int, img)) if img is not None else None,
            "obs_keys": obs_keys,
            "has_centers": "object_center" in obs_keys and "basket_center" in obs_keys,
            # the scripted expert's settings (None in files written before they were recorded)
            "expert_config": (json.loads(data.attrs["expert_config"]) if "expert_config" in data.attrs else None),
        }


def replay(path: str | Path, sim=None, tol: float = 1e-6) -> dict:
    """Replay every demo's actions and report the divergence from its recorded states.

    Each demo starts as it was recorded: from its official init state with the suite's warm-up
    (``init_index`` attribute), or, for files without one, from ``states[0]``. The divergence of
    a demo is ``max_t ||s_sim(t) - s_rec(t)||_inf`` over the recorded states (qpos and qvel).
    """
    from glovla.sim import LiberoSim, get_task

    with open_demos(path) as f:
        if not demo_names(f):
            raise DemoFileError(f"{path}: no demos under 'data' (nothing to replay)")
    sim = sim or LiberoSim()
    rows = []
    with open_demos(path) as f:
        task = get_task(str(f["data"].attrs.get("task", "")))
        for name in demo_names(f):
            d = read_demo(f, name)
            g = f["data"][name]
            if "init_index" in g.attrs:
                sim.reset(task, int(g.attrs["init_index"]))
            else:
                sim.init_states(task)
                sim.reset_to_state(d["states"][0], warmup=False)
            err = 0.0
            for t, a in enumerate(d["actions"]):
                err = max(err, float(np.max(np.abs(sim.get_state()[1:] - d["states"][t][1:]))))
                sim.step(a)
            rows.append({"demo": name, "steps": len(d["actions"]), "max_state_error": err,
                         "success": sim.success(), "ok": err <= tol})
    return {"file": str(path), "tolerance": tol, "demos": rows, "all_ok": all(r["ok"] for r in rows)}
