"""Running the scripted expert: one episode, recorded or not, and the per-task success table."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import numpy as np

from glovla import constants as K
from glovla.errors import JobFailedError
from glovla.expert.scripted import ScriptedExpert
from glovla.parallel import worker_state
from glovla.scenes import worker_simulator
from glovla.sim import LiberoSim, get_task


def episode_seed(base_seed: int, task_index: int, init_index: int) -> int:
    """Deterministic per-episode seed, independent of worker count and job order."""
    return int(np.random.SeedSequence([int(base_seed), int(task_index), int(init_index)]).generate_state(1)[0])


@dataclass
class Trajectory:
    """Per-step arrays of one expert episode (T steps; index t is the state before action t)."""

    actions: list = field(default_factory=list)
    states: list = field(default_factory=list)
    eef_pos: list = field(default_factory=list)
    eef_quat: list = field(default_factory=list)
    state8: list = field(default_factory=list)
    gripper_qpos: list = field(default_factory=list)
    joint_pos: list = field(default_factory=list)
    object_center: list = field(default_factory=list)
    basket_center: list = field(default_factory=list)
    image: list = field(default_factory=list)
    wrist_image: list = field(default_factory=list)
    #: multi-object tasks: index of the target being taken at step t (into ``task.targets``)
    target_index: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.__dict__.items() if len(v)}


def run_expert_episode(
    sim: LiberoSim,
    task,
    init_index: int,
    seed: int,
    record: bool = False,
    pixels: bool = False,
    max_steps: int | None = None,
    settle_steps: int = 5,
    scene=None,
    config=None,
) -> tuple[dict, Trajectory | None]:
    """Run the expert from official init state ``init_index``; stop at success (+ settle steps).

    ``scene`` is a LIBERO-Challenge scene id (``None`` = clean LIBERO-Object); ``config`` an
    :class:`~glovla.expert.scripted.ExpertConfig` (default: its defaults).

    A multi-object task is a sequence of pick-and-places, one per target in the task's order:
    once LIBERO's predicate for the current target has held for ``settle_steps`` steps, the next
    target becomes the simulator's (:meth:`~glovla.sim.LiberoSim.set_target`) and a new expert
    takes it from where the hand is (its seed drawn from ``seed`` and the target's index).

    Returns ``(result, trajectory)``; ``trajectory`` is ``None`` unless ``record``. The result holds
    ``success``, ``steps`` and the expert's sampled parameters.
    """
    task = get_task(task)
    max_steps = max_steps or task.suite_spec.max_steps
    t0 = time.perf_counter()
    obs = sim.reset(task, init_index, scene=scene)
    expert = ScriptedExpert(sim, seed=seed, config=config)
    experts = [expert]
    traj = Trajectory() if record else None
    success, after = False, 0
    k, placed_for = 0, 0  # the current target's index; steps its predicate has held
    steps = 0
    for steps in range(1, max_steps + 1):  # noqa: B007 - the count is read after the loop
        if record and pixels:
            obs = sim.observe(pixels=True)
        action = expert.infer(obs)["actions"][0]
        if record and task.multi:
            traj.target_index.append(k)
        if record:
            traj.actions.append(action)
            traj.states.append(sim.get_state())
            traj.eef_pos.append(obs[K.EEF_POS])
            traj.eef_quat.append(obs[K.EEF_QUAT])
            traj.state8.append(obs[K.STATE])
            traj.gripper_qpos.append(obs[K.GRIPPER_QPOS])
            traj.joint_pos.append(sim.joint_pos())
            traj.object_center.append(obs[K.OBJECT_CENTER])
            traj.basket_center.append(obs[K.BASKET_CENTER])
            if pixels:
                traj.image.append(obs[K.IMAGE])
                traj.wrist_image.append(obs[K.WRIST_IMAGE])
        sim.step(action)
        obs = sim.observe()
        if success or sim.success():
            success = True
            after += 1
            if after > settle_steps:
                break
        elif task.multi and k + 1 < len(task.targets):
            placed_for = placed_for + 1 if obs[K.PLACED][k] else 0
            if placed_for > settle_steps:  # the next target, from where the hand is
                k, placed_for = k + 1, 0
                sim.set_target(task.targets[k])
                sub_seed = int(np.random.SeedSequence([int(seed), k]).generate_state(1)[0])
                expert = ScriptedExpert(sim, seed=sub_seed, config=config)  # places at target k's slot
                experts.append(expert)
                obs = sim.observe()
    result = {
        "task": task.short_name,
        "scene": getattr(scene, "id", scene),  # a builder by its id
        "init_index": int(init_index),
        "seed": int(seed),
        "success": bool(success),
        "steps": int(steps),
        "wall_s": round(time.perf_counter() - t0, 3),
        "params": {k: round(v, 5) for k, v in expert.params.items()},
        "yaw_change": round(float(expert.yaw_change), 4),
        "final_phase": str(expert.phase),  # where a failed episode stopped
    }
    if task.multi:  # per target taken: its expert's parameters, and how far the sequence got
        result["targets_started"] = k + 1
        result["target_params"] = [{n: round(v, 5) for n, v in e.params.items()} for e in experts]
    return result, traj


def expert_eval_job(job: dict) -> dict:
    """Worker entry point for ``glovla expert eval`` (JSON in, JSON out)."""
    sim = worker_simulator()
    result, _ = run_expert_episode(sim, job["task"], job["init_index"], job["seed"])
    return result


def summarize(results: list[dict]) -> dict[str, dict]:
    """Per-task success table: ``{task: {"episodes", "successes", "success_rate", "mean_steps"}}``."""
    table: dict[str, dict] = {}
    for r in results:
        row = table.setdefault(r["task"], {"episodes": 0, "successes": 0, "steps": []})
        row["episodes"] += 1
        row["successes"] += int(r["success"])
        row["steps"].append(r["steps"])
    for row in table.values():
        row["success_rate"] = row["successes"] / row["episodes"]
        row["mean_steps"] = float(np.mean(row.pop("steps")))
    return table


def demo_job(job: dict) -> dict:
    """Worker entry point for ``glovla demos generate``: record one episode into a shard file."""
    from glovla.datafile import file_attrs, write_demos
    from glovla.expert.scripted import ExpertConfig

    sim = worker_simulator(job["image_size"])
    config = ExpertConfig(**job.get("expert", {}))
    scene = None
    if job.get("randomize") is not None:  # the labelled variant: a randomized look, the same physics
        from glovla.randomization import RandomizedScene, config_from_overrides

        key = ("randomized", json.dumps(job["randomize"], sort_keys=True))
        scene = worker_state().get(key)
        if scene is None:  # one builder per worker and config, so the simulator builds the task once
            scene = worker_state()[key] = RandomizedScene(config_from_overrides(job["randomize"]))
    result, traj = run_expert_episode(sim, job["task"], job["init_index"], job["seed"], record=True, pixels=True,
                                      config=config, scene=scene)
    result["k"] = job["k"]
    if result["success"]:
        task = get_task(job["task"])
        write_demos(job["shard"], file_attrs(task, job["image_size"]), [(result, traj.arrays())])
    return result


def generate_demos(
    task,
    num: int,
    out_dir,
    image_size: int = K.SIM_IMAGE_SIZE,
    seed: int = 0,
    workers: int = 1,
    progress: bool = True,
    max_attempts_factor: float = 2.0,
    expert: dict | None = None,
    randomize: dict | None = None,
) -> tuple[str, list[dict]]:
    """Record ``num`` successful expert demos of ``task`` into ``out_dir/<task>_demo.hdf5``.

    Episode ``k`` starts from official init state ``k mod 50`` with seed ``episode_seed(seed, task, k)``;
    failed episodes are replaced by further ones (up to ``max_attempts_factor * num`` in all), and the
    file keeps the first ``num`` successful episodes in ``k`` order.
    ``expert`` holds :class:`~glovla.expert.scripted.ExpertConfig` overrides (JSON-able values);
    the file's ``expert_config`` attribute records the full config used. ``randomize`` (``None``:
    the standard scene) holds :class:`~glovla.randomization.RandomizationConfig` overrides (``{}``:
    its defaults): the labelled variant with a randomized look per episode and the same physics;
    the file's ``randomization`` attribute records the full config.

    Nothing is lost on a crash: each episode leaves a shard (``k<k>.hdf5``, written atomically by
    its worker) and its result (``k<k>.json``) in ``out_dir/.shards-<task>-<key>``, where ``key``
    hashes everything that determines an episode (task, image size, seed, expert config). A rerun
    with the same arguments reuses the finished episodes and runs only the missing ones, so it
    writes the same file an uninterrupted run would; the shards are removed once the file is
    written. Returns the output path and the per-episode results.
    """
    import dataclasses
    import json
    import shutil
    from pathlib import Path

    import h5py
    from tqdm import tqdm

    from glovla.datafile import file_attrs
    from glovla.expert.scripted import ExpertConfig
    from glovla.io import atomic_hdf5, write_json_atomic
    from glovla.parallel import run_jobs

    task = get_task(task)
    if num < 1:
        raise ValueError(f"num must be >= 1, got {num}")
    expert = dict(expert or {})
    expert_json = json.dumps(dataclasses.asdict(ExpertConfig(**expert)), sort_keys=True)  # validates now
    randomization_json = None
    if randomize is not None:
        from glovla.randomization import config_from_overrides

        randomize = dict(randomize)
        randomization_json = config_from_overrides(randomize).to_json()  # validates now
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    out_path = out_dir / f"{task.short_name}_demo.hdf5"
    n_init = task.suite_spec.num_init_states
    shard_dir = shard_dir_for(out_dir, task, image_size, seed, expert_json, randomization_json)
    shard_dir.mkdir(exist_ok=True)
    done = _finished_shards(shard_dir)  # {k: result}, starting with those of an interrupted earlier run
    max_k = int(np.ceil(max_attempts_factor * num))
    n_ok = sum(bool(r["success"]) for r in done.values())
    bar = tqdm(total=num, initial=min(n_ok, num), desc=f"demos {task.short_name}", unit="demo",
               disable=not progress)
    while batch := _next_batch(done, num, max_k):
        jobs = [
            {"task": task.short_name, "k": k, "init_index": k % n_init, "seed": episode_seed(seed, task.index, k),
             "image_size": image_size, "shard": str(shard_dir / f"k{k:05d}.hdf5"), "expert": expert,
             "randomize": randomize}
            for k in batch
        ]
        for r in run_jobs(demo_job, jobs, workers=workers):
            write_json_atomic(shard_dir / f"k{r['k']:05d}.json", r)  # after its shard: marks it finished
            done[r["k"]] = r
            if r["success"]:
                bar.update(1)
    bar.close()
    ok = sorted(k for k, r in done.items() if r["success"])
    if len(ok) < num:
        raise JobFailedError(f"only {len(ok)} of {num} demos succeeded in {len(done)} attempts for {task.short_name}")
    keep = ok[:num]
    with atomic_hdf5(out_path) as dst:
        data = dst.create_group("data")
        for name, val in file_attrs(task, image_size).items():
            data.attrs[name] = val
        data.attrs["expert_config"] = expert_json
        if randomization_json is not None:
            data.attrs["randomization"] = randomization_json
        total = 0
        for i, k in enumerate(keep):
            with h5py.File(shard_dir / f"k{k:05d}.hdf5", "r") as src:
                src.copy(src["data/demo_0"], data, name=f"demo_{i}")
                total += int(src["data/demo_0"].attrs["num_samples"])
        data.attrs["total"] = total
    shutil.rmtree(shard_dir, ignore_errors=True)
    return str(out_path), [done[k] for k in sorted(done)]


def _next_batch(done: dict[int, dict], num: int, max_k: int) -> list[int]:
    """The episodes to run next: those not run yet, in ``k`` order, that could be among the first
    ``num`` successes (all of them, if each succeeded). Empty when the first ``num`` successes are
    known or every ``k < max_k`` has run. Depends only on which episodes finished, not on the order
    they finished in, so an interrupted and resumed run keeps the same episodes as one that was not."""
    batch: list[int] = []
    have = 0
    for k in range(max_k):
        if have + len(batch) >= num:
            break
        if k in done:
            have += int(bool(done[k]["success"]))
        else:
            batch.append(k)
    return batch


SHARD_FORMAT = 1  #: bump when a shard's layout or an episode's determinants change


def shard_dir_for(out_dir, task, image_size: int, seed: int, expert_json: str, randomization_json: str | None = None):
    """Where :func:`generate_demos` keeps the finished episodes of one setting: a name that hashes
    everything that determines an episode (the task, image size, seed, full expert config and, for
    the randomized variant, its config)."""
    import hashlib
    import json
    from pathlib import Path

    task = get_task(task)
    parts = [SHARD_FORMAT, task.name, int(image_size), int(seed), expert_json]
    if randomization_json is not None:  # (standard-scene shards keep the names they had)
        parts.append(randomization_json)
    key = hashlib.sha1(json.dumps(parts).encode())
    return Path(out_dir) / f".shards-{task.short_name}-{key.hexdigest()[:12]}"


def _finished_shards(shard_dir) -> dict[int, dict]:
    """Results of the episodes an earlier run finished in ``shard_dir``: ``{k: result}``.

    An episode counts as finished when its result file parses and, for a success, its shard is
    there too (a worker writes the shard before the parent writes the result, both atomically).
    """
    import json

    done: dict[int, dict] = {}
    for p in sorted(shard_dir.glob("k*.json")):
        try:
            r = json.loads(p.read_text())
            k = int(r["k"])
        except (ValueError, KeyError, TypeError):
            continue  # unreadable: run that episode again
        if r.get("success") and not (shard_dir / f"k{k:05d}.hdf5").is_file():
            continue
        done[k] = r
    return done
