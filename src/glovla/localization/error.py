"""A localizer's own error: ||c_hat - c|| of both centers at an episode's first observation.

No policy runs: each (task, scene, init state) is reset and localized once, as the episode loop
does at t = 0. Rows are JSON-ready; :func:`error_table` summarizes them per perturbation type
(median and 95th percentile, cm).
"""

from __future__ import annotations

import json
from collections import defaultdict

import numpy as np

from glovla import constants as K
from glovla.io import write_bytes_atomic


def error_job(job: dict) -> dict:
    """Worker entry point: one (task, scene) over its init states."""
    from glovla.localization import make_localizer
    from glovla.localization.base import apply_estimate
    from glovla.scenes import worker_simulator

    sim = worker_simulator()
    loc = make_localizer(job["localizer"])
    rows = []
    for i in job["inits"]:
        obs = sim.reset(job["task"], int(i), scene=job["scene"])
        loc.reset(sim, int(i))
        est = loc.localize(obs, sim)
        o = apply_estimate(obs, est)
        rows.append({
            "task": job["task"], "scene": job["scene"], "init_index": int(i), "localizer": job["localizer"],
            "object_error_cm": round(100 * float(np.linalg.norm(o[K.OBJECT_CENTER] - o[K.TRUE_OBJECT_CENTER])), 4),
            "basket_error_cm": round(100 * float(np.linalg.norm(o[K.BASKET_CENTER] - o[K.TRUE_BASKET_CENTER])), 4),
            "confidence": round(float(est.confidence), 4),
        })
    return {"rows": rows}


def measure(localizer: str, tasks, scenes, inits, workers: int = 2, out=None, progress: bool = True) -> list[dict]:
    """Rows for every (task, scene, init); ``out``: also written as JSON Lines (atomic)."""
    from glovla.parallel import run_jobs

    jobs = [{"localizer": localizer, "task": t.short_name, "scene": s, "inits": list(inits)}
            for t in tasks for s in scenes]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="localizer error", unit="scene")
    rows: list[dict] = []
    for res in run_jobs(error_job, jobs, workers=workers):
        rows += res["rows"]
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    rows.sort(key=lambda r: (r["task"], str(r["scene"]), r["init_index"]))
    if out:
        write_bytes_atomic(out, "".join(json.dumps(r) + "\n" for r in rows).encode())
    return rows


def perturbation_of(scene: str | None) -> str:
    """``clean``; an easy scene's perturbation type; a medium or hard scene's difficulty; else the id."""
    if scene is None:
        return "clean"
    from glovla.challenge import scene_ids, select

    if scene not in scene_ids():
        return str(scene)
    spec = select([scene])[0]
    return spec.types[0] if spec.difficulty == "easy" and len(spec.types) == 1 else spec.difficulty


def error_table(rows: list[dict]) -> dict:
    """Median and p95 errors (cm) per group (clean / perturbation type), both centers."""
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        groups[perturbation_of(r["scene"])].append(r)
    lines = ["| scenes | episodes | target median cm | target p95 cm | basket median cm | basket p95 cm |",
             "| --- | --- | --- | --- | --- | --- |"]
    table = {}
    for g in sorted(groups, key=lambda k: (k != "clean", k)):
        o = np.array([r["object_error_cm"] for r in groups[g]])
        b = np.array([r["basket_error_cm"] for r in groups[g]])
        table[g] = {"episodes": len(o), "object_median_cm": round(float(np.median(o)), 2),
                    "object_p95_cm": round(float(np.percentile(o, 95)), 2),
                    "basket_median_cm": round(float(np.median(b)), 2),
                    "basket_p95_cm": round(float(np.percentile(b, 95)), 2)}
        t = table[g]
        lines.append(f"| {g} | {t['episodes']} | {t['object_median_cm']} | {t['object_p95_cm']} | "
                     f"{t['basket_median_cm']} | {t['basket_p95_cm']} |")
    return {"groups": table, "markdown": "\n".join(lines)}
