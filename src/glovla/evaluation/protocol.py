"""The paper's evaluation protocol (Sec. IV-A) and a resumable episode store.

Per task, 50 episodes over the official init states, organized as 5 independent runs of 10
(run r holds init states 10 r .. 10 r + 9), reported as mean +- sample standard deviation of the
run-level success rates. Each episode's seed depends only on (seed, task, init state), so results do
not depend on the number of workers or the order episodes finish in.

Records go to ``DIR/records.jsonl``, one JSON line per episode, appended and fsync'ed; rerunning
the same command skips episodes already recorded without error and retries those with one.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from glovla.constants import CLEAN_SCENE, EPISODE_COST_BY_DIFFICULTY, GLOVLA
from glovla.evaluation.fingerprint import weights_fingerprint
from glovla.evaluation.records import EpisodeRecord, package_versions, read_record
from glovla.evaluation.reuse import same_under_budgets
from glovla.expert.rollout import episode_seed
from glovla.grounding import DEFAULT_IDENTIFIER, get_identifier
from glovla.io import JsonlStore
from glovla.localization import make_localizer
from glovla.localization.base import DEFAULT_LOCALIZER
from glovla.parallel import rss_mb, run_jobs, worker_state
from glovla.scenes import episode_suite, is_scene_file
from glovla.sim import get_task
from glovla.sim.render import DEFAULT_PROFILE, PIXEL_CLASS
from glovla.sim.render import profile as render_profile_of

EPISODES_PER_RUN = 10


@dataclass(frozen=True)
class RunConfig:
    """What every long job over tasks and init states shares (evaluation, the main job, the
    expert's evaluation, LIBERO-Challenge feasibility); each command sets its own defaults.

    Attributes:
        tasks: tasks, short names or indices (empty: LIBERO-Object's ten; ``pairs``: the ten
            two-object tasks of :mod:`glovla.sim.tasks`).
        episodes: init states per task (and per run, where there are runs), from index 0.
        workers: processes working on the jobs, this one included (each keeps one simulator).
        seed: base seed; an episode's seed depends only on (seed, task, init state).
        out: output directory (resumed where it already holds records).
    """

    tasks: tuple[str, ...] = ()
    episodes: int = EPISODES_PER_RUN
    workers: int = 1
    seed: int = 0
    out: str = ""

    def __post_init__(self):
        if self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        self.task_list()  # unknown names fail here

    def task_list(self) -> list:
        """The :class:`~glovla.sim.tasks.TaskSpec` objects, in the given order; all ten when empty
        (a comma-separated entry counts as several; ``pairs`` as the ten two-object tasks)."""
        from glovla.sim.tasks import TASK_GROUPS, TASKS

        names = [p.strip() for v in self.tasks for p in str(v).split(",") if p.strip()]
        return [t for n in names for t in (TASK_GROUPS[n] if n in TASK_GROUPS else (get_task(n),))] if names \
            else list(TASKS)


def episode_key(r: dict) -> tuple:
    return (r["suite"], r.get("scene"), r["task"], int(r["init_index"]), r["method"], r["policy_id"])


class RecordStore(JsonlStore):
    """The episode records of one evaluation directory, ``DIR/records.jsonl``.

    A :class:`glovla.io.JsonlStore` whose rows are read into the current record schema
    (:func:`glovla.evaluation.records.read_record`): lines that are not records are skipped and
    listed in :attr:`unreadable`; a torn last line (a crash mid-write) is ignored.
    """

    def __init__(self, out_dir, name: str = "records.jsonl"):
        self.dir = Path(out_dir)
        super().__init__(self.dir / name, reader=read_record)

    def latest(self) -> dict[tuple, dict]:
        """The last record per episode key."""
        out = {}
        for r in self.load():
            out[episode_key(r)] = r
        return out


def policy_id_of(policy_spec: str, transport: dict | None = None, corruption: str | None = None,
                 render_profile: str = DEFAULT_PROFILE, target: str = DEFAULT_IDENTIFIER,
                 localizer: str = DEFAULT_LOCALIZER, max_steps: int | None = None) -> str:
    """The ``policy_id`` of records: the spec (without remote client settings) and whatever
    changes what the policies do or see (transport overrides, a corruption, a rendering profile
    with other pixels, a target identifier or localizer other than the privileged one) or how
    long they may try (a step limit other than the suite's), so that such episodes never mix in
    a table."""
    from glovla.policies.factory import spec_identity

    policy_id = spec_identity(policy_spec) + "".join(f"|{k}={v}" for k, v in sorted((transport or {}).items()))
    if target != DEFAULT_IDENTIFIER:
        policy_id += f"|target={target}"
    if localizer != DEFAULT_LOCALIZER:
        policy_id += f"|localizer={localizer}"
    if corruption is not None:
        policy_id += f"|corruption={corruption}"
    if max_steps is not None:
        policy_id += f"|max_steps={max_steps}"
    render_profile_of(render_profile)  # ValueError naming the profiles
    if PIXEL_CLASS[render_profile] != PIXEL_CLASS[DEFAULT_PROFILE]:
        policy_id += f"|render={render_profile}"
    return policy_id


def plan(tasks, runs: int, episodes: int, method: str, policy_spec: str, seed: int, image_size: int,
         scenes=(None,), transport: dict | None = None, first_run: int = 0,
         corruption: str | None = None, render_profile: str = DEFAULT_PROFILE,
         target: str = DEFAULT_IDENTIFIER, localizer: str = DEFAULT_LOCALIZER,
         max_steps: int | None = None) -> list[dict]:
    """Episode jobs: per task and scene, runs ``first_run`` .. ``first_run + runs - 1`` of
    ``episodes`` init states each (run r, episode e: init state ``episodes * r + e``).

    ``corruption``: a :data:`~glovla.evaluation.corruptions.CORRUPTIONS` name the policies see
    their images through (a validation set for training recipes); it joins the policy id.
    ``render_profile``: :data:`~glovla.sim.render.PROFILES` name; one whose pixels differ from
    the reference renderer's (``fast``) joins the policy id, so its episodes never mix with
    others in a table.
    ``target``: GloVLA's target identifier (:mod:`glovla.grounding`) and ``localizer`` its
    localizer spec (:mod:`glovla.localization`); FullVLA has neither.
    ``max_steps``: the episodes' step limit after warm-up, control steps (``None``: the suite's,
    280 for LIBERO-Object); another one joins the policy id (quick looks, never the paper's
    protocol)."""
    if first_run < 0:
        raise ValueError(f"first_run must be >= 0, got {first_run}")
    if runs < 1 or episodes < 1:
        raise ValueError(f"--runs and --episodes must be >= 1, got {runs} and {episodes}")
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"--max-steps must be >= 1, got {max_steps}")
    if corruption is not None:
        from glovla.evaluation.corruptions import CORRUPTIONS

        if corruption not in CORRUPTIONS:
            raise ValueError(f"unknown corruption {corruption!r}; valid: {', '.join(CORRUPTIONS)}")
    jobs = []
    # the policy id names the spec and the overrides (for tables); the resolved transport config
    # (every field, defaults included) decides whether an old record counts as done, so records
    # made under other defaults are run again rather than mixed in
    get_identifier(target)  # an unknown name lists the valid ones
    localizer = make_localizer(localizer).spec  # a bad spec names the forms; one spelling per localizer
    if method != GLOVLA:
        target, localizer = DEFAULT_IDENTIFIER, DEFAULT_LOCALIZER  # FullVLA reads the instruction itself
    policy_id = policy_id_of(policy_spec, transport, corruption, render_profile, target, localizer, max_steps)
    resolved = resolved_transport(transport)
    # the policy id names checkpoints by path; the fingerprint tells two trainings in one path apart
    weights = weights_fingerprint(method, policy_spec, localizer if method == GLOVLA else None)
    for task in tasks:
        task = get_task(task)
        n_init = task.suite_spec.num_init_states
        if (first_run + runs) * episodes > n_init:
            raise ValueError(f"(first run + runs) x episodes = {(first_run + runs) * episodes} exceeds the "
                             f"{n_init} official init states")
        for scene in scenes:
            for r in range(first_run, first_run + runs):
                for e in range(episodes):
                    init = r * episodes + e
                    jobs.append({"task": task.short_name, "scene": scene, "init_index": init, "run": r,
                                 "method": method, "policy": policy_spec, "policy_id": policy_id,
                                 "seed": episode_seed(seed, task.index, init), "image_size": image_size,
                                 "transport": dict(transport or {}), "transport_config": resolved,
                                 "corruption": corruption, "render_profile": render_profile,
                                 "target": target, "localizer": localizer, "weights": weights,
                                 "max_steps": max_steps})
    return jobs


def resolved_transport(overrides: dict | None) -> dict:
    """Every field of the :class:`~glovla.control.transport.TransportConfig` an episode runs
    with, as JSON values (tuples become lists), so that it compares equal after a round trip."""
    from dataclasses import asdict

    from glovla.control.transport import TransportConfig

    return json.loads(json.dumps(asdict(TransportConfig(**(overrides or {})))))


def eval_job(job: dict) -> dict:
    """Worker entry point: one episode (the worker keeps its simulator and policies)."""
    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.policies.factory import make_policies
    from glovla.scenes import worker_simulator

    st = worker_state()
    sim = worker_simulator(job["image_size"], job["render_profile"], job.get("asset_cache_mb"))
    try:
        policies = make_policies(job["method"], job["policy"], sim, seed=job["seed"],
                                 cache=st.setdefault("eval_policies", {}))
    except Exception as exc:  # a policy that cannot be built is an error record, not a crash
        return EpisodeRecord(suite=episode_suite(job["task"], job["scene"]), scene=job["scene"], task=job["task"],
                             init_index=job["init_index"], seed=job["seed"], method=job["method"],
                             policy_id=job["policy_id"], error=f"{type(exc).__name__}: {exc}",
                             run=job["run"], image_size=job["image_size"]).to_dict()
    if job.get("corruption"):
        from glovla.evaluation.corruptions import CorruptedView

        policies = {role: CorruptedView(p, job["corruption"]) for role, p in policies.items()}
    from glovla.control.transport import TransportConfig

    video = job.get("video")  # path relative to the output directory, or None
    cfg = EpisodeConfig(method=job["method"], transport=TransportConfig(**job.get("transport", {})),
                        record_video=bool(video), target=job.get("target", DEFAULT_IDENTIFIER),
                        localizer=job.get("localizer", DEFAULT_LOCALIZER), max_steps=job.get("max_steps"))
    rec = run_episode(sim, job["task"], job["init_index"], policies, cfg,
                      seed=job["seed"], policy_id=job["policy_id"], scene=job["scene"])
    frames = rec.pop("video", None)
    if video and frames is not None and len(frames):
        from glovla.evaluation.video import write_video

        write_video(frames, Path(job["out_dir"]) / video, fps=20, every=2)
        rec["video"] = video
    rec["transport"] = job.get("transport", {})
    rec["transport_config"] = job["transport_config"]
    rec["weights"] = job.get("weights") or {}
    rec["run"] = job["run"]
    rec["image_size"] = job["image_size"]
    rec["render_profile"] = job["render_profile"]
    # the model's texture size (glovla.sim.textures); records from before it was capped have none
    rec["texture_cap_px"] = render_profile_of(job["render_profile"]).max_texture_px
    rec["worker_rss_mb"] = rss_mb()
    rec["worker_pid"] = os.getpid()
    rec["finished_unix_s"] = round(time.time(), 3)
    rec["versions"] = package_versions()
    if job.get("corruption"):
        rec["corruption"] = job["corruption"]
    if job.get("max_steps") is not None:
        rec["max_steps"] = job["max_steps"]
    return rec


def episode_cost(job: dict) -> float:
    """``job``'s expected wall time relative to an easy LIBERO-Challenge scene's
    (:data:`~glovla.constants.EPISODE_COST_BY_DIFFICULTY`): the plan's batches start longest
    first, so the hard scenes' do not come last and leave a worker idle. The clean scene and
    scenes of other suites count 1."""
    from glovla.challenge import get_scene

    scene = job.get("scene")
    if not isinstance(scene, str) or scene == CLEAN_SCENE or is_scene_file(scene):
        return 1.0
    try:
        return EPISODE_COST_BY_DIFFICULTY.get(get_scene(scene).difficulty, 1.0)
    except KeyError:  # not a LIBERO-Challenge id
        return 1.0


class Remaining:
    """The time a plan has left, from the cost of what is done (:func:`episode_cost` units) and
    the time it took: ``elapsed / done * (total - done)``. Episodes of hard scenes cost about twice
    an easy one's, and the plan runs them first, so a count of episodes alone overstates what is
    left for most of a LIBERO-Challenge run."""

    def __init__(self, total_cost: float, clock=time.monotonic):
        self.total, self.spent, self.clock = float(total_cost), 0.0, clock
        self.start = clock()

    def done(self, cost: float) -> None:
        self.spent += float(cost)

    def seconds(self) -> float | None:
        """Estimated seconds left; ``None`` before anything is done."""
        if self.spent <= 0:
            return None
        return (self.clock() - self.start) / self.spent * max(self.total - self.spent, 0.0)

    def text(self) -> str:
        s = self.seconds()
        if s is None:
            return "left: ?"
        if s < 60:
            return f"left ~{s:.0f}s by scene cost"
        h, m = divmod(int(round(s / 60)), 60)
        return f"left ~{h}h{m:02d}m by scene cost" if h else f"left ~{m}m by scene cost"


def video_path(job: dict, video_format: str = "gif") -> str:
    """Where an episode's video (``gif`` or ``mp4``) goes, relative to the output directory."""
    from glovla.evaluation.video import FORMATS

    if video_format not in FORMATS:
        raise ValueError(f"video format must be one of {FORMATS}, got {video_format!r}")
    scene = job["scene"] or CLEAN_SCENE
    if is_scene_file(scene):
        scene = Path(scene).stem  # a user's scene file: its id, not its path
    return f"videos/{job['method']}/{scene}/{job['task']}_{int(job['init_index']):02d}.{video_format}"


def evaluate(jobs: list[dict], out_dir, workers: int = 1, progress: bool = True, videos: int = 0,
             backend: str = "local", address: str | None = None,
             video_tasks: Sequence[str] | None = None, max_batch: int = 20, video_format: str = "gif",
             parent_works: bool = True, adopt_weights: bool = False) -> list[dict]:
    """Run the jobs not yet recorded without error; returns all latest records for ``jobs``.

    ``videos``: record an agentview video (``video_format``: ``gif``, or ``mp4`` with the extra
    ``video``) for the first ``videos`` init states of each (task, scene);
    the same init states for both methods, so a report can show them side by side.
    ``video_tasks``: only for these tasks (short names; ``None``: every task). A video costs a
    render per step.
    ``max_batch``: most episodes one worker runs back to back before their records are written
    (episodes of one task and scene go to one worker; a crash loses at most this many per worker).
    ``parent_works``: this process is one of the ``workers`` (:func:`glovla.parallel.run_jobs`).
    ``adopt_weights``: the caller vouches that records without a weights fingerprint (written
    before records kept one) were made with the checkpoints ``jobs`` load now. Such a record,
    done in every other respect, counts as done: a copy stamped with the jobs' fingerprint and
    ``weights_adopted`` = true is appended, so later runs need no flag. Records with another
    fingerprint are never adopted.
    """
    store = RecordStore(out_dir)
    with store.locked():  # two evaluations into one directory would run the same episodes twice
        return _evaluate(store, jobs, out_dir, workers, progress, videos, backend, address, video_tasks, max_batch,
                         video_format, parent_works, adopt_weights)


def _evaluate(store, jobs, out_dir, workers, progress, videos, backend, address, video_tasks, max_batch,
              video_format="gif", parent_works=True, adopt_weights=False):
    from tqdm import tqdm

    done = store.latest()
    jobs = [dict(j) for j in jobs]
    for j in jobs:
        if videos and int(j["init_index"]) < videos and (video_tasks is None or j["task"] in video_tasks):
            j["video"], j["out_dir"] = video_path(j, video_format), str(Path(out_dir))

    suites = {(j["task"], j["scene"]): episode_suite(j["task"], j["scene"])  # once per (task, scene)
              for j in jobs}

    def key(j):  # as episode_key reads a record
        return (suites[j["task"], j["scene"]], j["scene"], j["task"], j["init_index"], j["method"], j["policy_id"])

    def pixels(profile):  # records from before render profiles were made with robosuite's renderer
        return PIXEL_CLASS[profile or "reference"]

    here = package_versions()

    def same_versions(r):  # records from before versions were kept count as made by these
        return all(r["versions"].get(k, v) == v for k, v in here.items()) if r.get("versions") else True

    defaults = resolved_transport({})

    def same_transport(r, j):  # a field added after the record was written counts as its default
        have, want = r.get("transport_config"), j["transport_config"]
        if have is None or set(have) - set(want):
            return have == want
        have = {k: have.get(k, defaults.get(k)) for k in want}
        # other step budgets count as the same where no visit of the episode could meet them
        return have == want or same_under_budgets(r, have, want)

    def same_weights(r, j):  # records from before fingerprints (None) are run again: their weights are unknown
        return not j.get("weights") or r.get("weights") == j["weights"]

    def finished(j, weights=True):  # recorded without error, same seed, image size, pixels, resolved
        r = done.get(key(j))  # transport config, physics package versions, weights
        return (r is not None and not r.get("error") and same_versions(r)
                and same_transport(r, j) and (not weights or same_weights(r, j))
                and r.get("seed") == j["seed"] and r.get("image_size", j["image_size"]) == j["image_size"]
                and pixels(r.get("render_profile")) == pixels(j["render_profile"]))

    if adopt_weights:
        # done but for the weights, and no fingerprint at all (another one is never adopted)
        adopted = [j for j in jobs if j.get("weights") and finished(j, weights=False)
                   and done[key(j)].get("weights") is None]
        for j in adopted:
            rec = dict(done[key(j)], weights=j["weights"], weights_adopted=True)
            store.append(rec)
            done[key(j)] = rec
        print(f"glovla eval: adopted {len(adopted)} recorded episodes without a weights fingerprint as made with "
              f"the checkpoints given now (stamped and marked weights_adopted in {store.path})", file=sys.stderr)
    todo = [j for j in jobs if not finished(j)]
    other = sum(1 for j in todo if (r := done.get(key(j))) is not None and not r.get("error")
                and not same_weights(r, j))
    if other:
        print(f"glovla eval: {other} recorded episodes in {store.path} were made with other weights than the "
              f"checkpoints hold now, or before records kept a fingerprint of them; they are run again "
              f"(their old records stay in the file; evaluate a retrained policy into a new --out; if you know "
              f"that the unfingerprinted ones were made with these checkpoints, --adopt-weights keeps them)",
              file=sys.stderr)
    # one worker runs all episodes of a (task, scene): a scene build costs about as much as two
    # episodes, and with jobs dealt out one by one every worker built every scene
    results = run_jobs(eval_job, todo, workers=workers, backend=backend, address=address,
                       group=lambda j: [j["task"], j["scene"], j["image_size"], j["render_profile"]],
                       max_batch=max_batch, cost=episode_cost, parent_works=parent_works)
    left = Remaining(sum(episode_cost(j) for j in todo))
    # tqdm's own estimate assumes equal episodes; the plan runs its hardest scenes first
    with tqdm(total=len(todo), desc="eval", unit="ep", disable=not progress,
              bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}, {rate_fmt}{postfix}]") as bar:
        for rec in results:
            store.append(rec)
            left.done(episode_cost(rec))
            bar.set_postfix_str(left.text(), refresh=False)
            bar.update(1)
    latest = store.latest()
    return [latest[key(j)] for j in jobs if key(j) in latest]


def summarize(records: list[dict]) -> dict:
    """Per (method, task): success mean +- sample std over runs, aggregate success, cost per episode."""
    groups: dict[tuple, list[dict]] = {}
    for r in records:
        groups.setdefault((r["method"], r["policy_id"], r["task"], r.get("scene")), []).append(r)
    out = []
    for (method, pid, task, scene), rs in groups.items():
        ok = [r for r in rs if not r.get("error")]
        by_run: dict[int, list[bool]] = {}
        for r in ok:
            by_run.setdefault(int(r.get("run", 0)), []).append(bool(r["success"]))
        rates = [100.0 * float(np.mean(v)) for _, v in sorted(by_run.items())]
        out.append({
            "method": method, "policy_id": pid, "task": task, "scene": scene, "episodes": len(ok),
            "errors": len(rs) - len(ok), "runs": len(rates),
            "success": 100.0 * float(np.mean([r["success"] for r in ok])) if ok else None,
            "success_mean": float(np.mean(rates)) if rates else None,
            "success_std": float(np.std(rates, ddof=1)) if len(rates) > 1 else None,
            "queries_per_episode": float(np.mean([r["policy_queries"] for r in ok])) if ok else None,
            "policy_time_s": float(np.mean([r["policy_time_s"] for r in ok])) if ok else None,
            "wall_s": float(np.mean([r["wall_s"] for r in ok])) if ok else None,
            "steps": float(np.mean([r["steps"] for r in ok])) if ok else None,
        })
    return {"rows": out}
