"""Cutting grasp and place clip datasets out of full demo files (the ``glovla extract`` tool).

Reads LIBERO-layout HDF5 demo files — ours, which store the per-step centers in
``obs/object_center`` and ``obs/basket_center``, and official LIBERO ones, which store only the
simulator ``states`` (then c_o, c_b, the end-effector position and the finger positions are
recovered by loading each state into the simulator). Applies the rules of
:mod:`glovla.extraction.rules` and writes, into ``OUT``:

- ``grasp_clips.hdf5`` and ``place_clips.hdf5``: the clips ``tau_i[t_g0:t_g1)`` and
  ``tau_i[t_p0:t_p1)`` in the same layout, every per-step dataset sliced alike; each clip group has
  attributes ``instruction`` (ell_g = "pick up the <object>" or ell_p = "place it in the basket"),
  ``phase``, ``task``, ``source_file``, ``source_demo``, ``t0``, ``t1``;
- ``manifest.json``: every source demo's indices, clip lengths, retention and reason, and a summary
  (retained fraction, clip-length statistics per task).

A demo of a multi-object task (``obs/target_index``) is cut into one segment per target
(:func:`demo_segments`) and each segment is treated as a demo of its own: a manifest row is then
one segment (with ``target`` and ``segment`` = [start, stop) in demo steps), ``retained`` and
``retained_fraction`` count segments, and a grasp clip's instruction names its target.

All three are written atomically.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np

from glovla.control.budgets import budgets_from_durations, grasp_duration, place_duration
from glovla.control.transport import TransportConfig
from glovla.datafile import DemoFileError, check_action_range, demo_names, open_demos, task_of_file
from glovla.extraction.rules import ExtractionConfig, extract_clip_indices
from glovla.io import atomic_hdf5, output_dir, write_json_atomic
from glovla.sim.tasks import TaskSpec, get_task

PHASES = ("grasp", "place")
LIFT_MARGIN = TransportConfig().lift_margin  #: m, the lift guard the grasp duration is measured to


def _finite(path, demo, key, arr):
    if not np.all(np.isfinite(arr)):
        raise DemoFileError(f"{path}: {demo}/{key}: non-finite values")
    return arr


def _full_signals(f: h5py.File, name: str, task: TaskSpec, sim=None) -> dict[str, np.ndarray]:
    """Per-step arrays of one demo: eef_pos (T,3), gripper_action (T,), finger_qpos (T,2),
    object_center (T,3), basket_center (T,3), m, and target_index (T,) int or None."""
    path = f.filename
    if name not in f["data"]:
        raise DemoFileError(f"{path}: {name}: no such demo")
    g = f["data"][name]
    for key in ("actions",):
        if key not in g:
            raise DemoFileError(f"{path}: {name}/{key}: missing key")
    actions = _finite(path, name, "actions", np.asarray(g["actions"][()], dtype=np.float64))
    check_action_range(path, name, actions)
    T = len(actions)
    obs = g["obs"] if "obs" in g else {}

    def get(key):
        if key in obs:
            arr = np.asarray(obs[key][()], dtype=np.float64)
            if len(arr) != T:
                raise DemoFileError(f"{path}: {name}/obs/{key}: length {len(arr)} differs from actions ({T})")
            return _finite(path, name, f"obs/{key}", arr)
        return None

    eef = get("ee_pos")
    if eef is None and "ee_states" in obs:
        eef = get("ee_states")[:, :3]
    fingers = get("gripper_states")
    obj, bas = get("object_center"), get("basket_center")
    target_index = None
    if task.multi:
        if "target_index" not in obs or obj is None:
            raise DemoFileError(f"{path}: {name}/obs/target_index: missing key (a demo of the multi-object task "
                                f"{task.short_name} needs obs/target_index and obs/object_center to be cut per target)")
        target_index = get("target_index").astype(np.int64)
        if target_index.min() < 0 or target_index.max() >= len(task.targets) or np.any(np.diff(target_index) < 0):
            raise DemoFileError(f"{path}: {name}/obs/target_index: values must run 0 .. {len(task.targets) - 1} "
                                f"in order, got {np.unique(target_index).tolist()}")
    if obj is None or bas is None or eef is None or fingers is None:
        if "states" not in g:
            raise DemoFileError(f"{path}: {name}/states: missing key (needed to recover the object and basket "
                                f"centers, which obs/object_center and obs/basket_center do not give)")
        states = _finite(path, name, "states", np.asarray(g["states"][()], dtype=np.float64))
        if len(states) != T:
            raise DemoFileError(f"{path}: {name}/states: length {len(states)} differs from actions ({T})")
        if sim is None:
            from glovla.sim import LiberoSim

            sim = LiberoSim()
        rec = sim.signals_from_states(task, states)
        eef = rec["eef_pos"] if eef is None else eef
        fingers = rec["gripper_qpos"] if fingers is None else fingers
        obj = rec["object_center"] if obj is None else obj
        bas = rec["basket_center"] if bas is None else bas
    if fingers.ndim != 2 or fingers.shape[1] != 2:
        raise DemoFileError(f"{path}: {name}/obs/gripper_states: shape {fingers.shape}, expected (T, 2)")
    return {"eef_pos": eef, "gripper_action": actions[:, 6], "finger_qpos": fingers,
            "object_center": obj, "basket_center": bas, "target_index": target_index}


def _rule_inputs(full: dict, sl: slice) -> dict[str, np.ndarray]:
    # c_o is the object's resting center, taken at the first step: with the per-step center the
    # end effector, holding the object, would never leave R_o and Eq. 5's exit would never come.
    # The basket does not move, so its per-step center is kept.
    obj = full["object_center"][sl]
    return {"eef_pos": full["eef_pos"][sl], "gripper_action": full["gripper_action"][sl],
            "finger_qpos": full["finger_qpos"][sl], "object_center": obj[0],
            "basket_center": full["basket_center"][sl], "object_z": obj[:, 2]}


def demo_segments(f: h5py.File, name: str, task: TaskSpec, sim=None) -> list[tuple[int, slice, dict]]:
    """``[(k, steps, signals), ...]``: one pick-and-place per target of the task, in order.

    ``signals`` are the arrays the clip rules read: eef_pos (T,3), gripper_action (T,),
    finger_qpos (T,2), object_center (3,) - the resting center at the segment's first step - and
    basket_center (T,3); and object_z (T,), m, the object's height per step (for the grasp
    duration of :mod:`glovla.control.budgets`). Missing centers (official LIBERO files) are
    recovered by replaying ``states`` in ``sim``.

    A single-object demo is one segment, the whole demo (``k = 0``). A multi-object demo is cut
    where ``obs/target_index`` changes: segment ``k`` runs from the step its target became the
    current one to the step before the next did, and its signals (c_o is target ``k``'s center
    at the segment's first step) feed the rules of Sec. III-B as if the
    segment were a demo of its own; so its clips show what a single-object demo never does, e.g.
    a hand coming from the basket, or a release beside an object already in it.
    """
    full = _full_signals(f, name, task, sim)
    T = len(full["eef_pos"])
    ti = full["target_index"]
    if ti is None:
        return [(0, slice(0, T), _rule_inputs(full, slice(0, T)))]
    starts = [0, *(np.flatnonzero(np.diff(ti)) + 1).tolist()]
    stops = [*starts[1:], T]
    return [(int(ti[a]), slice(a, b), _rule_inputs(full, slice(a, b))) for a, b in zip(starts, stops)]


def _copy_slice(src: h5py.Group, dst: h5py.Group, sl: slice) -> int:
    """Copy every per-step dataset of ``src`` (recursively) sliced to ``sl``; returns the length."""
    T = int(src["actions"].shape[0])
    n = 0

    def visit(s: h5py.Group, d: h5py.Group):
        nonlocal n
        for key, item in s.items():
            if isinstance(item, h5py.Group):
                visit(item, d.create_group(key))
            elif item.shape and item.shape[0] == T:
                arr = item[sl]
                kw = {}
                if item.compression:
                    kw = {"compression": item.compression, "compression_opts": item.compression_opts,
                          "chunks": (1,) + arr.shape[1:] if arr.ndim > 1 and len(arr) else None}
                d.create_dataset(key, data=arr, **kw)
                n = len(arr)
            else:
                d.create_dataset(key, data=item[()])

    visit(src, dst)
    if "dones" in dst and len(dst["dones"]):
        dones = np.zeros(len(dst["dones"]), dtype=dst["dones"].dtype)
        dones[-1] = 1
        dst["dones"][...] = dones
    return n


def _stats(lengths: list[int]) -> dict:
    if not lengths:
        return {"count": 0, "min": None, "mean": None, "max": None}
    return {"count": len(lengths), "min": int(min(lengths)), "mean": round(float(np.mean(lengths)), 2),
            "max": int(max(lengths))}


def _cut(f, path, name: str, task: TaskSpec, k: int, seg: slice, sig: dict, config: ExtractionConfig,
         dst: dict, counts: dict, totals: dict) -> dict:
    """Apply the rules to one segment (a whole single-object demo, or one target's part of a
    multi-object demo), write its clips and return its manifest row (indices in demo steps)."""
    object_z = sig.pop("object_z")
    idx = extract_clip_indices(**sig, config=config)
    row = {"file": str(path), "demo": name, "task": task.short_name,
           **{key: (v + seg.start if key.startswith("t_") and v is not None else v)
              for key, v in idx.to_dict().items()},
           "grasp_len": None, "place_len": None, "grasp_clip": None, "place_clip": None,
           "grasp_steps": None, "place_steps": None}
    if task.multi:
        row.update(target=task.targets[k], segment=[int(seg.start), int(seg.stop)])
    if not idx.retained:
        return row
    # the expert's time in each local mode (glovla.control.budgets)
    row["grasp_steps"] = grasp_duration(object_z, idx.t_g0, LIFT_MARGIN)
    row["place_steps"] = place_duration(idx.T, idx.t_p0)
    grasp_instruction = task.grasp_instruction_for(task.targets[k]) if task.multi else task.grasp_instruction
    for ph, sl in (("grasp", idx.grasp_slice), ("place", idx.place_slice)):
        sl = slice(seg.start + sl.start, seg.start + sl.stop)
        clip = f"demo_{counts[ph]}"
        g = dst[ph].create_group(clip)
        n = _copy_slice(f["data"][name], g, sl)
        instr = grasp_instruction if ph == "grasp" else task.place_instruction
        g.attrs.update({"num_samples": n, "phase": ph, "instruction": instr,
                        "task": task.short_name, "source_file": str(path),
                        "source_demo": name, "t0": int(sl.start), "t1": int(sl.stop)})
        if task.multi:
            g.attrs["target"] = task.targets[k]
        if "init_index" in f["data"][name].attrs:  # lets training hold init states out
            g.attrs["init_index"] = int(f["data"][name].attrs["init_index"])
        counts[ph] += 1
        totals[ph] += n
        row[f"{ph}_len"] = n
        row[f"{ph}_clip"] = clip
    return row


def extract(demo_files, out_dir, config: ExtractionConfig | None = None, sim=None, progress: bool = True) -> dict:
    """Extract grasp and place clips from ``demo_files`` into ``out_dir``; returns the manifest."""
    config = config or ExtractionConfig()
    demo_files = list(demo_files)
    n_demos = 0
    for path in demo_files:  # before anything is written: a file without demos makes no clip files
        with open_demos(path) as f:
            n_demos += len(demo_names(f))
    if n_demos == 0:
        raise DemoFileError(f"no demos in {[str(p) for p in demo_files]} (nothing to extract)")
    with output_dir(out_dir) as out:  # a failed extraction leaves no empty directory behind
        return _extract_into(demo_files, out, config, sim, progress)


def _extract_into(demo_files, out_dir: Path, config: ExtractionConfig, sim, progress: bool) -> dict:
    from tqdm import tqdm

    rows: list[dict] = []
    outputs = {ph: out_dir / f"{ph}_clips.hdf5" for ph in PHASES}
    with atomic_hdf5(outputs["grasp"]) as fg, atomic_hdf5(outputs["place"]) as fp:
        dst = {"grasp": fg.create_group("data"), "place": fp.create_group("data")}
        counts = {"grasp": 0, "place": 0}
        totals = {"grasp": 0, "place": 0}
        first_attrs = None
        for path in demo_files:
            with open_demos(path) as f:
                task = task_of_file(f)
                if first_attrs is None:
                    first_attrs = {k: f["data"].attrs[k] for k in ("env_args", "bddl_file_content")
                                   if k in f["data"].attrs}
                names = demo_names(f)
                for name in tqdm(names, desc=f"extract {Path(path).name}", unit="demo", disable=not progress):
                    for k, seg, sig in demo_segments(f, name, task, sim=sim):
                        rows.append(_cut(f, path, name, task, k, seg, sig, config, dst, counts, totals))
        for ph, fh in (("grasp", fg), ("place", fp)):
            d = fh["data"]
            d.attrs["total"] = totals[ph]
            d.attrs["phase"] = ph
            d.attrs["r_o"] = config.r_o
            d.attrs["r_b"] = config.r_b
            tasks = sorted({r["task"] for r in rows if r["retained"]})
            d.attrs["tasks"] = json.dumps(tasks)
            if len(tasks) == 1:
                d.attrs["task"] = tasks[0]
            for k, v in (first_attrs or {}).items():
                d.attrs[k] = v
    per_task = {}
    for t in sorted({r["task"] for r in rows}, key=lambda s: get_task(s).index):
        tr = [r for r in rows if r["task"] == t]
        kept = [r for r in tr if r["retained"]]
        per_task[t] = {
            "demos": len({(r["file"], r["demo"]) for r in tr}),
            **({"segments": len(tr)} if "target" in tr[0] else {}),
            "retained": len(kept),
            "retained_fraction": len(kept) / len(tr),
            "grasp_len": _stats([r["grasp_len"] for r in kept]),
            "place_len": _stats([r["place_len"] for r in kept]),
            "grasp_steps": _stats([r["grasp_steps"] for r in kept if r["grasp_steps"] is not None]),
            "place_steps": _stats([r["place_steps"] for r in kept if r["place_steps"] is not None]),
            "reasons": sorted({r["reason"] for r in tr if r["reason"]}),
        }
    kept = [r for r in rows if r["retained"]]
    manifest = {
        "config": {"r_o": config.r_o, "r_b": config.r_b, "place_tail": config.place_tail},
        "outputs": {ph: str(p) for ph, p in outputs.items()},
        "summary": {
            "demos": len({(r["file"], r["demo"]) for r in rows}),
            "segments": len(rows),
            "retained": len(kept),
            "retained_fraction": (len(kept) / len(rows)) if rows else math.nan,
            "grasp_len": _stats([r["grasp_len"] for r in kept]),
            "place_len": _stats([r["place_len"] for r in kept]),
            "grasp_steps": _stats([r["grasp_steps"] for r in kept if r["grasp_steps"] is not None]),
            "place_steps": _stats([r["place_steps"] for r in kept if r["place_steps"] is not None]),
            # the step budgets N_grasp, N_place these demos support (glovla.control.budgets)
            "budgets": budgets_from_durations([r["grasp_steps"] for r in kept], [r["place_steps"] for r in kept]),
            "per_task": per_task,
        },
        "demos": rows,
    }
    write_json_atomic(out_dir / "manifest.json", manifest)
    return manifest
