"""Summarizing and replaying demo files (the schema and its readers: :mod:`glovla.datafile`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from glovla import constants as K
from glovla.datafile import DemoFileError, demo_names, fail, open_demos, read_demo


def info(path: str | Path) -> dict:
    """Summary of a demo file: task, demo count, lengths, success, image size, keys."""
    with open_demos(path) as f:
        data = f["data"]
        names = demo_names(f)
        for n in names:
            if "actions" not in data[n]:
                raise fail(path, n, "actions", "missing key")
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


MASK_CHECK_TOL = K.MASK_CHECK_TOL  # the masks' alignment check (glovla.constants)

#: Orientations a file's images may have relative to :meth:`LiberoSim.render`'s (ours: the
#: openpi 180-degree turn): name -> (flip rows, flip columns).
_ORIENTATIONS = {"as_rendered": (False, False), "rows_flipped": (True, False),
                 "columns_flipped": (False, True), "turned_180": (True, True)}


def _orient_frames(frames: np.ndarray, flips: tuple[bool, bool]) -> np.ndarray:
    """Every frame of a (T, S, S[, C]) stack with its rows and/or columns flipped."""
    if flips[0]:
        frames = frames[:, ::-1]
    if flips[1]:
        frames = frames[:, :, ::-1]
    return frames


def has_masks(g) -> bool:
    """Whether the demo group ``g`` (``data/demo_K`` of a demo file) carries background masks."""
    from glovla.datafile import MASK_KEYS

    return "obs" in g and all(k in g["obs"] for k in MASK_KEYS.values())


def add_background_masks(path: str | Path, tol: float = MASK_CHECK_TOL, progress: bool = False) -> dict:
    """Add per-step background masks (``obs/agentview_bg``, ``obs/eye_in_hand_bg``; see
    :mod:`glovla.datafile`) to every demo of ``path`` that lacks them, by loading each recorded
    state into the simulator the file was recorded in and rendering its segmentation
    (:meth:`~glovla.sim.env.LiberoSim.background_mask`).

    Before trusting the masks of a demo, its first and last recorded frames of both cameras are
    rendered again from their states and compared with the stored ones (in each of the four
    flip orientations; the best must differ by at most ``tol`` grey levels on average): a file
    recorded with another camera set-up stops here with a :class:`DemoFileError` instead of
    getting masks that do not cover its pixels.

    The file is rewritten atomically (a killed run leaves it as it was); demos that already have
    masks are kept as they are, so a rerun only does what is missing. Cost: one segmentation
    render per camera and step (~20-30 ms each at 64 px, one ad hoc measurement under load)
    plus four RGB frames per demo.

    Returns ``file``, ``demos``, ``masked`` (demos given masks now), ``kept`` (had them),
    ``orientation``, ``frame_diff_max`` (grey levels) and ``background_fraction`` (agentview,
    wrist: the mean share of arena pixels over the new masks).
    """
    from glovla.datafile import MASK_KEYS, env_args_of, sim_config_of, task_of_file
    from glovla.io import atomic_hdf5
    from glovla.sim import get_task

    path = Path(path)
    with open_demos(path) as f:
        names = demo_names(f)
        if not names:
            raise DemoFileError(f"{path}: no demos under 'data' (nothing to mask)")
        todo = [n for n in names if not has_masks(f["data"][n])]
        for n in todo:
            for k in MASK_KEYS:
                if k not in f["data"][n].get("obs", {}):
                    raise fail(path, n, f"obs/{k}", "missing key (masks label the recorded images; there are none)")
        randomization = f["data"].attrs.get("randomization")
        # a clip file of several tasks names each clip's task on the clip
        tasks = {n: get_task(str(f["data"][n].attrs["task"])) if "task" in f["data"][n].attrs else None
                 for n in todo}
        if any(t is None for t in tasks.values()):
            file_task = task_of_file(f)
            tasks = {n: t or file_task for n, t in tasks.items()}
    summary = {"file": str(path), "demos": len(names), "masked": 0, "kept": len(names) - len(todo),
               "orientation": None, "frame_diff_max": None, "background_fraction": None}
    if not todo:
        return summary
    from tqdm import tqdm

    from glovla.scenes import simulator

    args = env_args_of(path)
    sim_config, scene = sim_config_of(args), args["env_kwargs"].get("scene")
    if randomization is not None:  # the randomized-look variant: the same look from the same init state
        from glovla.randomization import RandomizedScene, config_from_overrides

        scene = RandomizedScene(config_from_overrides(json.loads(randomization)))
    cams = {"agentview_rgb": sim_config.agentview_camera, "eye_in_hand_rgb": sim_config.wrist_camera}
    masks: dict[str, dict[str, np.ndarray]] = {}
    worst, orientation, fractions = 0.0, None, []
    with simulator(sim_config) as sim, open_demos(path) as f:
        for name in tqdm(todo, desc=f"masks {path.name}", unit="demo", disable=not progress):
            g = f["data"][name]
            states = read_demo(f, name)["states"]
            if "init_index" in g.attrs:
                sim.reset(tasks[name], int(g.attrs["init_index"]), warmup=False, scene=scene)
            else:
                sim.init_states(tasks[name])
                sim.reset_to_state(states[0], warmup=False)
            msim = sim.raw_env.env.sim
            out = {k: np.zeros((len(states),) + g["obs"][k].shape[1:3], np.uint8) for k in cams}
            for t, s in enumerate(states):
                msim.set_state_from_flattened(s)
                msim.forward()
                for k, cam in cams.items():
                    out[k][t] = sim.background_mask(cam)
                if t in (0, len(states) - 1):  # the check: these states give the recorded pixels
                    for k, cam in cams.items():
                        rec = g["obs"][k][t].astype(np.float64)
                        now = sim.render(cam).astype(np.float64)
                        diffs = {o: float(np.abs(_orient_frames(now[None], fl)[0] - rec).mean())
                                 for o, fl in _ORIENTATIONS.items()}
                        best = min(diffs, key=diffs.get)
                        if diffs[best] > tol or (orientation is not None and best != orientation):
                            raise DemoFileError(
                                f"{path}: {name}/obs/{k}: step {t} rendered again from its state differs from the "
                                f"recorded frame by {diffs[best]:.1f} grey levels on average (best orientation "
                                f"{best}; tolerance {tol:g}): the file was not recorded with this simulator's "
                                f"cameras, so masks would not cover its pixels")
                        orientation = best
                        worst = max(worst, diffs[best])
            flips = _ORIENTATIONS[orientation]
            masks[name] = {MASK_KEYS[k]: np.ascontiguousarray(_orient_frames(v, flips)) for k, v in out.items()}
            fractions.append([float(masks[name][MASK_KEYS[k]].mean()) for k in cams])
    with open_demos(path) as src, atomic_hdf5(path) as dst:
        data = dst.create_group("data")
        for k, v in src["data"].attrs.items():
            data.attrs[k] = v
        for k in src["data"]:
            src.copy(src["data"][k], data, name=k)
        for k in src:
            if k != "data":
                src.copy(src[k], dst, name=k)
        for name, arrays in masks.items():
            for key, m in arrays.items():
                data[name]["obs"].create_dataset(key, data=m, compression="gzip", compression_opts=4,
                                                 chunks=(1,) + m.shape[1:])
    summary.update(masked=len(masks), orientation=orientation, frame_diff_max=round(worst, 3),
                   background_fraction=[round(float(x), 4) for x in np.mean(fractions, axis=0)])
    return summary


def masks_job(job: dict) -> dict:
    """Worker entry point of ``glovla demos masks``: :func:`add_background_masks` of ``job["path"]``."""
    return add_background_masks(job["path"], tol=job.get("tol", MASK_CHECK_TOL))
