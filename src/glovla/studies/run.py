"""Running a study's plan: each step resumes or is skipped when done, then one evaluation of all
cells, then the report. Rerunning the same command after a crash or ``kill -9`` continues.

Layout of the study's directory ``OUT``::

    study.json           the plan (config, steps, cells), written before any work
    demos/ clips/ ckpt/  the steps' outputs
    eval/records.jsonl   every cell's episodes (one record store, resumed like ``glovla eval``)
    report/              the evaluation's tables plus the study's own (``glovla report OUT/eval``)
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from glovla.io import write_json_atomic
from glovla.studies.plan import Cell, Plan, Step, resolve  # noqa: F401 (resolve: re-exported)


def _done(step: Step, out: Path) -> bool:
    d = out / step.dir
    if step.kind == "demos":
        from glovla.expert.recording import info

        f = d / f"{step.args['task']}_demo.hdf5"
        return f.is_file() and info(f)["demos"] >= step.args["num"]
    if step.kind == "masks":
        f = Path(resolve(step.args["demos"], out))
        return f.is_file() and _all_masked(f)
    if step.kind == "subset":
        return any(d.glob("*_demo.hdf5"))  # written atomically: there means complete
    if step.kind == "extract":
        import json
        from dataclasses import asdict

        from glovla.extraction.rules import ExtractionConfig

        m = d / "manifest.json"  # written last, atomically; its config is the ExtractionConfig used
        return m.is_file() and json.loads(m.read_text())["config"] == asdict(
            ExtractionConfig(r_o=step.args["r_o"], r_b=step.args["r_b"]))
    if step.kind == "train":
        import json

        st = d / "train_state.json"
        return st.is_file() and (d / "model.safetensors").is_file() and json.loads(st.read_text())["step"] >= \
            step.args["steps"]
    raise ValueError(f"unknown step kind {step.kind!r}")


def _all_masked(path: Path) -> bool:
    """Whether every demo of the file at ``path`` carries background masks."""
    from glovla.datafile import demo_names, open_demos
    from glovla.expert.recording import has_masks

    with open_demos(path) as h:
        return all(has_masks(h["data"][n]) for n in demo_names(h))


def _say(msg: str, progress: bool) -> None:
    if progress:
        print(msg, file=sys.stderr, flush=True)


def _run_step(step: Step, out: Path, workers: int, progress: bool) -> None:
    d = out / step.dir
    a = step.args
    if step.kind == "demos":
        from glovla.expert.rollout import generate_demos

        generate_demos(a["task"], a["num"], d, image_size=a["image_size"], seed=a["seed"], workers=workers,
                       progress=progress)
    elif step.kind == "masks":
        from glovla.expert.recording import add_background_masks

        add_background_masks(resolve(a["demos"], out), progress=progress)
    elif step.kind == "subset":
        from glovla.datafile import open_demos, subset_demos, task_of_file

        src = resolve(a["demos"], out)
        with open_demos(src) as f:
            task = task_of_file(f)
        d.mkdir(parents=True, exist_ok=True)
        subset_demos(src, d / f"{task.short_name}_demo.hdf5", a["num"])
    elif step.kind == "extract":
        from glovla.extraction.dataset import extract
        from glovla.extraction.rules import ExtractionConfig

        extract([resolve(a["demos"], out)], d, ExtractionConfig(r_o=a["r_o"], r_b=a["r_b"]), progress=progress)
    else:
        raise ValueError(f"unknown step kind {step.kind!r}")


def _train_all(todo: list[Step], out: Path, workers: int, progress: bool) -> None:
    """The train steps ``todo``, two at a time on 2+ workers (1 torch thread each)."""
    from glovla.parallel import run_jobs
    from glovla.policies.vla.train import train_job

    jobs = [{"role": s.dir, "data": [resolve(s.args["data"], out)], "out": str(out / s.dir),
             "steps": s.args["steps"], "seed": s.args["seed"], "augment": s.args.get("augment", "robust")}
            for s in todo]
    for r in run_jobs(train_job, jobs, workers=min(2, workers)):
        _say(f"  trained {r['role']}: final loss {r['final_loss']:.4f} ({r['s_per_step']:.2f} s/step)", progress)


def eval_jobs(plan: Plan, out: Path) -> list[dict]:
    """The episode jobs of every cell under every condition (protocol runs x episodes)."""
    from glovla.evaluation.protocol import plan as protocol_plan
    from glovla.policies.factory import image_size_for
    from glovla.sim.scene import is_clean

    c = plan.config
    scenes = [None if is_clean(s) else s for s in c.conditions]
    jobs = []
    for cell in plan.cells:
        spec = resolve(cell.policy, out)
        size = image_size_for(cell.method, spec, None)
        jobs += protocol_plan(c.tasks(), c.runs, c.episodes, cell.method, spec, c.seed, size, scenes=scenes,
                              transport=dict(cell.transport), localizer=cell.localizer)
    return jobs


def cells_by_id(plan: Plan, out: Path) -> dict[tuple[str, str], Cell]:
    """``{(method, policy id): cell}``: how a record finds its cell."""
    from glovla.evaluation.protocol import policy_id_of
    from glovla.localization import make_localizer

    return {(cell.method, policy_id_of(resolve(cell.policy, out), dict(cell.transport),
                                       localizer=make_localizer(cell.localizer).spec)): cell for cell in plan.cells}


def run(plan: Plan, out, workers: int = 1, backend: str = "local", address: str | None = None,
        progress: bool = True) -> list[dict]:
    """Run (or resume) ``plan`` into ``out``; returns the evaluation records of its cells."""
    from glovla.errors import InvalidValueError
    from glovla.evaluation.protocol import evaluate
    from glovla.policies.vla.config import get_preset

    c = plan.config
    if c.demos and get_preset(c.augment).needs_masks and any(s.kind == "train" for s in plan.steps) \
            and not _all_masked(Path(c.demos)):
        raise InvalidValueError(f"--augment {c.augment} replaces backgrounds, and {c.demos} has demos without "
                                f"background masks: run 'glovla demos masks {c.demos}' first")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "study.json", plan.to_dict())
    t0 = time.perf_counter()
    total = plan.cost_s(workers)
    spent = 0.0
    for step in (s for s in plan.steps if s.kind != "train"):
        if not _done(step, out):
            _say(f"[{plan.config.study}] step {step.kind} {step.dir} (plan remaining ~{(total - spent) / 60:.0f} min)",
                 progress)
            _run_step(step, out, workers, progress)
        spent += step.cost_s
    train = [s for s in plan.steps if s.kind == "train"]
    todo = [s for s in train if not _done(s, out)]
    if todo:
        left = sum(s.cost_s for s in todo) / min(2, max(1, workers))
        _say(f"[{plan.config.study}] training {len(todo)} of {len(train)} policies "
             f"(~{left / 60:.0f} min; plan remaining ~{(total - spent) / 60:.0f} min)", progress)
        _train_all(todo, out, workers, progress)
    jobs = eval_jobs(plan, out)
    _say(f"[{plan.config.study}] evaluating {len(plan.cells)} cells: {len(jobs)} episodes "
         f"(~{plan.eval_cost_s(workers) / 60:.0f} min if none is recorded yet; {time.perf_counter() - t0:.0f} s "
         f"so far)", progress)
    return evaluate(jobs, out / "eval", workers=workers, progress=progress, backend=backend, address=address)
