"""The main job (``glovla demo``, the README's first command): FullVLA vs GloVLA end to end.

By default it evaluates the multi-task small policies shipped in
``glovla/assets/policies/libero_object`` (one per role, trained by ``glovla train`` with the robust
augmentation recipe on 50 scripted demos of each of the 10 tasks at 64 px; the README has the
commands) on three tasks, in the clean
scene and one LIBERO-Challenge scene of each perturbation type, with both methods on the same init
states, then writes the tables and the HTML report. ``--from-scratch`` first makes its own: expert
demos -> clip extraction -> training of the three policies, with a small budget, so the whole
pipeline runs in minutes (its policies are weaker than the shipped ones).

Shipped policy sets (``--policies``): ``libero_object`` (the ``robust_bg`` recipe: the robust
recipe plus background replacement; the default) and ``libero_object_plain`` (the same demo
episodes and training, random-shift augmentation only: the recipe ablation).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from glovla.constants import CLEAN_SCENE, FULLVLA, GLOVLA, POLICY_IMAGE_SIZE
from glovla.evaluation.protocol import RunConfig
from glovla.sim.scene import is_clean

#: Scenes of the default run: clean plus one scene of each perturbation type (severity 3).
DEFAULT_SCENES = (CLEAN_SCENE, "clutter-3", "distraction-3", "illumination-3", "visual-shift-3", "obstruction-3")

#: Tasks of the default run, one per object shape: a can, a flat box and a bottle.
DEFAULT_TASKS = ("alphabet_soup", "butter", "tomato_sauce")

#: Shipped policy sets: name -> the tasks they were trained on.
_ALL_TASKS = ("alphabet_soup", "cream_cheese", "salad_dressing", "bbq_sauce", "ketchup",
              "tomato_sauce", "butter", "milk", "chocolate_pudding", "orange_juice")
SHIPPED = {
    "libero_object": _ALL_TASKS,
    "libero_object_plain": _ALL_TASKS,
}


def shipped_policies(name: str = "libero_object") -> Path:
    """Directory holding the shipped ``full``, ``grasp`` and ``place`` checkpoints of set ``name``."""
    if name not in SHIPPED:
        raise ValueError(f"unknown shipped policy set {name!r}; valid: {', '.join(SHIPPED)}")
    return Path(str(resources.files("glovla") / "assets" / "policies" / name))


#: The main job's run: which tasks, init states, workers, seed and output directory.
DEFAULT_RUN = RunConfig(tasks=DEFAULT_TASKS, episodes=1, workers=2, out="runs/demo")


@dataclass(frozen=True)
class MainJobConfig:
    """Settings of the main job.

    Attributes:
        run: tasks (each evaluated on every scene), init states per scene (0 .. episodes - 1,
            the same for both methods), evaluation workers, base seed (of demos, training and
            episodes) and output directory (records are resumed if it already holds some).
        policies: the shipped policy set (libero_object: robust_bg recipe; libero_object_plain:
            random shift only); ignored with from_scratch.
        scenes: clean and/or challenge scene ids.
        videos: episodes per scene recorded as GIFs for the report (first task only: a frame
            per step costs a render).
        from_scratch: make demos, clips and policies first instead of using the shipped ones.
        demos: expert demos per task for from_scratch.
        train_steps: training steps per policy for from_scratch.
        image_size: camera image side for from_scratch demos and policies, pixels.
        localizer: GloVLA's localizer spec (``privileged``, ``noisy:SIGMA_CM``, ``depth``,
            ``segmenter://HOST:PORT``; see glovla.localization).
        max_steps: episode step limit after warm-up, control steps (unset: the suite's, 280;
            a shorter one is for a quick look and is named in the records' policy id).
    """

    run: RunConfig = DEFAULT_RUN
    policies: str = "libero_object"
    scenes: tuple[str, ...] = DEFAULT_SCENES
    videos: int = 1
    from_scratch: bool = False
    demos: int = 10
    train_steps: int = 400
    image_size: int = POLICY_IMAGE_SIZE
    localizer: str = "privileged"
    max_steps: int | None = None

    def __post_init__(self):
        if not 1 <= self.run.episodes <= 50:
            raise ValueError(f"episodes must be in [1, 50], got {self.run.episodes}")
        if self.from_scratch and self.demos < 2:
            raise ValueError(f"--demos must be >= 2 for --from-scratch, got {self.demos}")
        if not self.run.tasks:
            raise ValueError("at least one task is needed")
        if not self.from_scratch:
            shipped_policies(self.policies)  # raises for an unknown set
            from glovla.sim import get_task

            untrained = [t for t in self.run.tasks if get_task(t).short_name not in SHIPPED[self.policies]]
            if untrained:
                raise ValueError(f"the shipped '{self.policies}' policies were not trained on {', '.join(untrained)}; "
                                 f"they know: {', '.join(SHIPPED[self.policies])}")


def _say(msg: str) -> None:
    print(msg, flush=True)


def make_policies_from_scratch(cfg: MainJobConfig, out: Path) -> Path:
    """Demos -> extraction -> three trained policies under ``out/ckpt``; returns that directory."""
    from glovla.expert.recording import info
    from glovla.expert.rollout import generate_demos
    from glovla.extraction.dataset import extract
    from glovla.parallel import run_jobs

    demo_files = []
    for task in cfg.run.tasks:
        _say(f"[1/4] recording {cfg.demos} expert demos of '{task}' at {cfg.image_size} px ...")
        demo_file, results = generate_demos(task, cfg.demos, out / "demos", image_size=cfg.image_size,
                                            seed=cfg.run.seed, workers=cfg.run.workers)
        s = info(demo_file)
        _say(f"      {s['demos']} demos in {len(results)} attempts -> {demo_file}")
        demo_files.append(demo_file)
    _say("[2/4] extracting grasp and place clips (Sec. III-B) ...")
    m = extract(demo_files, out / "clips", progress=False)
    _say(f"      {m['summary']['retained']}/{m['summary']['demos']} demos retained -> {out / 'clips'}")
    ckpt = out / "ckpt"
    data = {"full": [str(f) for f in demo_files], "grasp": [str(out / "clips" / "grasp_clips.hdf5")],
            "place": [str(out / "clips" / "place_clips.hdf5")]}
    _say(f"[3/4] training FullVLA, grasp and place policies, {cfg.train_steps} steps each (same recipe) ...")
    jobs = [{"role": r, "data": d, "out": str(ckpt / r), "steps": cfg.train_steps, "seed": cfg.run.seed,
             "ckpt_every": cfg.train_steps}
            for r, d in data.items()]
    from glovla.policies.vla.train import train_job

    for r in run_jobs(train_job, jobs, workers=min(2, cfg.run.workers)):
        _say(f"      {r['role']:<5} final loss {r['final_loss']:.4f} ({r['s_per_step']:.2f} s/step) -> {r['out']}")
    return ckpt


def run(cfg: MainJobConfig) -> int:
    """Run the main job; prints progress, the results table and the report's path."""
    from glovla.challenge import get_scene
    from glovla.evaluation.protocol import evaluate, plan
    from glovla.evaluation.report import write_report
    from glovla.evaluation.tables import to_markdown
    from glovla.sim import get_task

    t0 = time.perf_counter()
    out = Path(cfg.run.out)
    tasks = [get_task(t) for t in cfg.run.tasks]  # names checked before the output directory exists
    scenes = [None if is_clean(s) else get_scene(s).id for s in cfg.scenes]
    out.mkdir(parents=True, exist_ok=True)
    if cfg.from_scratch:
        ckpt = make_policies_from_scratch(cfg, out)
    else:
        ckpt = shipped_policies(cfg.policies)
        if not (ckpt / "full" / "model.safetensors").is_file():
            raise FileNotFoundError(f"shipped policies missing under {ckpt}; reinstall glovla or use --from-scratch")
        _say(f"[1/2] using the shipped small policies '{cfg.policies}' in {ckpt}")
    from glovla.policies.vla.checkpoint import read_config

    size = int(read_config(ckpt / "full")["model"]["image_size"])
    step = "[4/4]" if cfg.from_scratch else "[2/2]"
    n = len(tasks) * len(scenes) * cfg.run.episodes * 2
    _say(f"{step} evaluating FullVLA and GloVLA: {len(tasks)} tasks x {len(scenes)} scenes x "
         f"{cfg.run.episodes} init states x 2 methods = {n} episodes, {cfg.run.workers} workers ...")
    specs = {FULLVLA: f"ckpt:{ckpt / 'full'}", GLOVLA: f"ckpt:{ckpt}"}
    jobs = []
    for method, spec in specs.items():
        jobs += plan(tasks, 1, cfg.run.episodes, method, spec, cfg.run.seed, size, scenes=scenes,
                     localizer=cfg.localizer, max_steps=cfg.max_steps)
    order = {s: i for i, s in enumerate(scenes)}
    t_order = {t.short_name: i for i, t in enumerate(tasks)}
    # one build per (task, scene) and worker, mostly
    jobs.sort(key=lambda j: (t_order[j["task"]], order[j["scene"]], j["init_index"], j["method"]))
    eval_dir = out / "eval"
    records = evaluate(jobs, eval_dir, workers=cfg.run.workers, progress=True, videos=cfg.videos,
                       video_tasks=[tasks[0].short_name])
    report = out / "report"
    tables = write_report([eval_dir], report)

    _say("")
    _say(f"{'task':<18} {'scene':<16} {'FullVLA':>9} {'GloVLA':>9} {'queries/ep F':>13} {'queries/ep G':>13}")
    for task in tasks:
        for s in scenes:
            row = []
            for method in (FULLVLA, GLOVLA):
                rs = [r for r in records if r["task"] == task.short_name and r["scene"] == s
                      and r["method"] == method and not r.get("error")]
                row.append((sum(r["success"] for r in rs), len(rs),
                            sum(r["policy_queries"] for r in rs) / max(1, len(rs))))
            (fs, fn, fq), (gs, gn, gq) = row
            _say(f"{task.short_name:<18} {s or 'clean':<16} {f'{fs}/{fn}':>9} {f'{gs}/{gn}':>9} "
                 f"{fq:>13.1f} {gq:>13.1f}")
    for label, keep in (("all clean", lambda r: r["scene"] is None),
                        ("all challenge", lambda r: r["scene"] is not None)):
        tot = []
        for method in (FULLVLA, GLOVLA):
            rs = [r for r in records if r["method"] == method and keep(r) and not r.get("error")]
            tot.append((sum(r["success"] for r in rs), len(rs), sum(r["policy_queries"] for r in rs) / max(1, len(rs))))
        (fs, fn, fq), (gs, gn, gq) = tot
        if fn or gn:
            _say(f"{label:<35} {f'{fs}/{fn}':>9} {f'{gs}/{gn}':>9} {fq:>13.1f} {gq:>13.1f}")
    errors = [r for r in records if r.get("error")]
    if errors:
        _say(f"{len(errors)} episodes ended in an error (rerun the command to retry them): {errors[0]['error']}")
    _say("")
    _say(to_markdown(tables["cost"]))
    _say(f"done in {time.perf_counter() - t0:.0f} s. records: {eval_dir / 'records.jsonl'}")
    _say(f"report: {report / 'report.html'}")
    return 0 if not errors else 1
