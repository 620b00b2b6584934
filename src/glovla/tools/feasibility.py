"""Feasibility of LIBERO-Challenge: the privileged scripted expert on every scene x task pair.

A scene is feasible for a task when the expert succeeds on >= 90 % of the init states tried
(the bar the benchmark is built to). One job is one (scene, task) pair over a list of init states, so a worker builds
each pair's environment once. Results are appended, one JSON line per episode with fsync, to
``OUT/feasibility.jsonl``; rerunning the same command skips what is recorded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glovla.expert.rollout import episode_seed, run_expert_episode
from glovla.io import JsonlStore
from glovla.parallel import run_jobs
from glovla.scenes import worker_simulator
from glovla.sim import get_task

#: The feasibility bar: expert success rate per scene x task pair.
FEASIBLE_RATE = 0.90


def pair_job(job: dict) -> dict:
    """Worker entry point: the expert over ``job["inits"]`` of one (scene, task) pair."""
    sim = worker_simulator()
    task = get_task(job["task"])
    out = []
    for init in job["inits"]:
        seed = episode_seed(job["seed"], task.index, init)
        try:
            res, _ = run_expert_episode(sim, task, init, seed, scene=job["scene"])
            res["error"] = None
        except Exception as exc:  # noqa: BLE001 - a scene that cannot be built (or run) is infeasible, with its reason
            res = {"task": task.short_name, "scene": job["scene"], "init_index": init, "seed": seed,
                   "success": False, "steps": 0, "error": f"{type(exc).__name__}: {exc}"}
        out.append(res)
    return {"results": out}


def _key(r: dict) -> tuple:
    return (r["scene"], r["task"], int(r["init_index"]))


def load(out_dir) -> dict[tuple, dict]:
    """The recorded episodes of ``OUT/feasibility.jsonl`` by (scene, task, init)."""
    return {_key(r): r for r in JsonlStore(Path(out_dir) / "feasibility.jsonl").load()}


def run(scenes: list[str], tasks: list, inits: list[int], out_dir, workers: int = 1, seed: int = 0,
        progress: bool = True) -> list[dict]:
    """Run the expert on every scene x task pair (skipping recorded episodes); returns all records asked for."""
    tasks = [get_task(t) for t in tasks]
    return run_pairs([(s, t) for s in scenes for t in tasks], inits, out_dir, workers, seed, progress)


def run_pairs(pairs: list[tuple], inits: list[int], out_dir, workers: int = 1, seed: int = 0,
              progress: bool = True) -> list[dict]:
    """Run the expert on the given ``(scene, task)`` pairs (a LIBERO-Plus variant has one task)."""
    out_dir = Path(out_dir)
    store = JsonlStore(out_dir / "feasibility.jsonl")
    with store.locked():
        return _run(store, [(s, get_task(t)) for s, t in pairs], inits, out_dir, workers, seed, progress)


def _run(store, pairs, inits, out_dir, workers, seed, progress) -> list[dict]:
    from tqdm import tqdm

    done = load(out_dir)
    jobs = []
    for scene, task in pairs:
        todo = [i for i in inits if (scene, task.short_name, i) not in done]
        if todo:
            jobs.append({"scene": scene, "task": task.short_name, "inits": todo, "seed": seed})
    total = sum(len(j["inits"]) for j in jobs)
    with tqdm(total=total, desc="feasibility", unit="ep", disable=not progress) as bar:
        for res in run_jobs(pair_job, jobs, workers=workers):
            for r in res["results"]:
                store.append(r)  # one fsync'ed JSON line per episode
                done[_key(r)] = r
            bar.update(len(res["results"]))
    return [done[(s, t.short_name, i)] for s, t in pairs for i in inits if (s, t.short_name, i) in done]


def table(records: list[dict]) -> dict:
    """``{"pairs": [{scene, task, episodes, successes, rate, feasible, errors}], "summary": {...}}``."""
    pairs: dict[tuple, dict] = {}
    for r in records:
        p = pairs.setdefault((r["scene"], r["task"]), {"scene": r["scene"], "task": r["task"], "episodes": 0,
                                                        "successes": 0, "errors": 0, "failed_inits": []})
        p["episodes"] += 1
        p["successes"] += int(bool(r["success"]))
        p["errors"] += int(bool(r.get("error")))
        if not r["success"]:
            p["failed_inits"].append(int(r["init_index"]))
    rows = []
    for p in pairs.values():
        p["rate"] = p["successes"] / p["episodes"]
        p["feasible"] = p["rate"] >= FEASIBLE_RATE
        rows.append(p)
    rates = [p["rate"] for p in rows]
    summary = {
        "pairs": len(rows),
        "episodes": int(sum(p["episodes"] for p in rows)),
        "feasible_pairs": int(sum(p["feasible"] for p in rows)),
        "min_rate": float(min(rates)) if rates else None,
        "mean_rate": float(np.mean(rates)) if rates else None,
        "bar": FEASIBLE_RATE,
    }
    return {"pairs": rows, "summary": summary}


def axis_table(records: list[dict]) -> dict:
    """LIBERO-Plus: expert success per axis (in Table IV's order) and every failed variant with its reason."""
    from glovla.liberoplus import AXES, parse_variant

    per: dict = {}
    failed = []
    for r in records:
        v = parse_variant(r["scene"])
        row = per.setdefault(v.axis, {"axis": v.axis, "episodes": 0, "successes": 0})
        row["episodes"] += 1
        row["successes"] += int(bool(r["success"]))
        if not r["success"]:
            why = r.get("error") or f"expert stopped in phase {r.get('final_phase', '?')} after {r['steps']} steps"
            failed.append({"variant": r["scene"], "axis": v.axis, "reason": why})
    rows = [dict(per[a], rate=per[a]["successes"] / per[a]["episodes"]) for a in AXES if a in per]
    n = sum(r["episodes"] for r in rows)
    return {"axes": rows, "failed": failed,
            "summary": {"episodes": n, "successes": sum(r["successes"] for r in rows),
                        "rate": (sum(r["successes"] for r in rows) / n) if n else None}}
