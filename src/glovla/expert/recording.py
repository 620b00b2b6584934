"""Summarizing and replaying demo files (the schema and its readers: :mod:`glovla.datafile`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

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
