"""``glovla``: the command line. Each subcommand is a thin layer over the library.

Examples::

    glovla demo                                   # main job on embedded defaults
    glovla tasks                                  # the LIBERO-Object task table
    glovla expert eval --episodes 50 --workers 2 --json
    glovla demos generate --task alphabet_soup --num 50 --out data/demos --workers 2
    glovla demos info data/demos/alphabet_soup_demo.hdf5
    glovla demos replay data/demos/alphabet_soup_demo.hdf5
    glovla train --data data/clips/grasp_clips.hdf5 --out ckpt/grasp --steps 3000
    glovla serve --policy ckpt:ckpt/full --port 8000
    glovla extract --demos data/demos/*_demo.hdf5 --out data/clips --r-o 0.2 --r-b 0.2
    glovla eval --method glovla --policy ckpt:ckpt --tasks alphabet_soup --out runs/eval
    glovla eval --method fullvla --policy ckpt:ckpt/full --tasks alphabet_soup --out runs/eval
    glovla report runs/eval --out runs/report
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from glovla import constants as K
from glovla.constants import GLOVLA, METHODS
from glovla.io import missing_dirs
from glovla.policies.factory import spec_help
from glovla.sim.render import DEFAULT_PROFILE, PROFILES
from glovla.sim.scene import is_clean


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2))


def _tasks_arg(values):
    from glovla.sim import TASKS, get_task

    if not values:
        return list(TASKS)
    out = []
    for v in values:
        for part in str(v).split(","):
            if part.strip():
                out.append(get_task(part.strip()))
    return out


# ----------------------------------------------------------------------------- subcommands
def cmd_tasks(args) -> int:
    from glovla.sim import TASKS

    rows = [
        {"index": t.index, "short_name": t.short_name, "instruction": t.instruction, "object": t.object_name,
         "basket": t.basket_name, "init_states": t.init_states_file}
        for t in TASKS
    ]
    if args.json:
        _print_json(rows)
    else:
        for r in rows:
            print(f"{r['index']:>2}  {r['short_name']:<18} {r['instruction']}")
    return 0


def cmd_expert_eval(args) -> int:
    from tqdm import tqdm

    from glovla.expert.rollout import episode_seed, expert_eval_job, summarize
    from glovla.parallel import run_jobs

    tasks = _tasks_arg(args.tasks)
    n_init = tasks[0].suite_spec.num_init_states
    if not (1 <= args.episodes <= n_init):
        raise ValueError(f"--episodes must be in [1, {n_init}] (official init states per task), got {args.episodes}")
    jobs = [
        {"task": t.short_name, "init_index": i, "seed": episode_seed(args.seed, t.index, i)}
        for t in tasks
        for i in range(args.episodes)
    ]
    t0 = time.perf_counter()
    results = []
    for r in tqdm(run_jobs(expert_eval_job, jobs, workers=args.workers), total=len(jobs), desc="expert eval",
                  unit="ep", disable=args.json or not sys.stderr.isatty()):
        results.append(r)
    table = summarize(results)
    order = [t.short_name for t in tasks]
    table = {k: table[k] for k in order}
    failures = sorted((r["task"], r["init_index"]) for r in results if not r["success"])
    if args.json:
        _print_json({"episodes_per_task": args.episodes, "seed": args.seed, "tasks": table,
                     "mean_success_rate": sum(v["success_rate"] for v in table.values()) / len(table),
                     "failures": failures, "wall_s": round(time.perf_counter() - t0, 1)})
    else:
        print(f"{'task':<18} {'success':>9} {'rate':>7} {'steps':>6}")
        for k, v in table.items():
            print(f"{k:<18} {v['successes']:>4}/{v['episodes']:<4} {100 * v['success_rate']:>6.1f}% "
                  f"{v['mean_steps']:>6.0f}")
        mean = sum(v["success_rate"] for v in table.values()) / len(table)
        print(f"{'mean':<18} {'':>9} {100 * mean:>6.1f}%   ({time.perf_counter() - t0:.0f} s)")
        if failures:
            print("failures (task, init):", failures)
    return 0


def cmd_demos_generate(args) -> int:
    from glovla.expert.recording import info
    from glovla.expert.rollout import generate_demos

    (task,) = _tasks_arg([args.task])
    try:
        expert = _expert_overrides(args.expert)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    path, results = generate_demos(task, args.num, args.out, image_size=args.image_size, seed=args.seed,
                                   workers=args.workers, progress=not args.json, expert=expert)
    summary = info(path)
    summary["attempts"] = len(results)
    if args.json:
        _print_json(summary)
    else:
        print(f"wrote {summary['demos']} demos ({summary['total_steps']} steps, {len(results)} attempts) to {path}")
    return 0


def cmd_demos_info(args) -> int:
    from glovla.expert.recording import info

    s = info(args.file)
    if args.json:
        _print_json(s)
    else:
        for k, v in s.items():
            print(f"{k:<14} {v}")
    return 0


def cmd_demos_replay(args) -> int:
    from glovla.expert.recording import replay

    rep = replay(args.file, tol=args.tol)
    if args.json:
        _print_json(rep)
    else:
        for r in rep["demos"]:
            flag = "ok" if r["ok"] else "DIVERGED"
            print(f"{r['demo']:<10} steps={r['steps']:>4} max_state_error={r['max_state_error']:.3g} "
                  f"success={r['success']} {flag}")
        print("all demos reproduce" if rep["all_ok"] else f"some demos diverge beyond {args.tol:g}")
    return 0 if rep["all_ok"] else 1


def cmd_extract(args) -> int:
    from glovla.extraction.dataset import extract
    from glovla.extraction.rules import ExtractionConfig

    cfg = ExtractionConfig(r_o=args.r_o, r_b=args.r_b)
    m = extract(args.demos, args.out, config=cfg, progress=not args.json)
    if args.json:
        _print_json({k: v for k, v in m.items() if k != "demos"})
        return 0
    s = m["summary"]
    print(f"r_o={cfg.r_o} m, r_b={cfg.r_b} m: retained {s['retained']}/{s['demos']} demos "
          f"({100 * s['retained_fraction']:.0f}%)")
    print(f"{'task':<18} {'kept':>7} {'grasp len min/mean/max':>24} {'place len min/mean/max':>24}")
    for t, row in s["per_task"].items():
        g, p = row["grasp_len"], row["place_len"]
        fmt = lambda x: "-" if x["count"] == 0 else f"{x['min']}/{x['mean']:.0f}/{x['max']}"  # noqa: E731
        print(f"{t:<18} {row['retained']:>3}/{row['demos']:<3} {fmt(g):>24} {fmt(p):>24}")
        for reason in row["reasons"]:
            print(f"    not retained: {reason}")
    for ph, path in m["outputs"].items():
        print(f"{ph} clips -> {path}")
    print(f"manifest  -> {Path(args.out) / 'manifest.json'}")
    return 0


def index_set(spec: str) -> list[int]:
    """``"40-49"``, ``"3,7"``, ``"0-4,9"`` or ``""`` -> sorted distinct indices (>= 0)."""
    out: set[int] = set()
    for part in filter(None, (p.strip() for p in spec.split(","))):
        lo, sep, hi = part.partition("-")
        try:
            a, b = int(lo), int(hi if sep else lo)
        except ValueError:
            raise ValueError(f"bad index list {spec!r}: use e.g. 40-49 or 3,7") from None
        if a < 0 or b < a:
            raise ValueError(f"bad index range {part!r} in {spec!r}")
        out.update(range(a, b + 1))
    return sorted(out)


def cmd_train(args) -> int:
    from glovla.policies.vla.augment import get_preset
    from glovla.policies.vla.train import TrainConfig, train

    recipe = get_preset(args.augment).with_overrides(args.augment_set)
    cfg = TrainConfig(steps=args.steps, seed=args.seed, batch_size=args.batch_size, lr=args.lr,
                      ckpt_every=args.ckpt_every, threads=args.threads, state_features=args.state_features,
                      augment=recipe, image_norm=args.image_norm, cameras=tuple(args.cameras))
    summary = train(args.data, args.out, cfg, progress=not args.json,
                    hold_out_inits=index_set(args.hold_out_inits))
    if args.json:
        _print_json(summary)
    else:
        print(f"trained {summary['params'] / 1e6:.2f} M params on {summary['samples']} samples "
              f"({len(summary['instructions'])} instructions) for {summary['steps']} steps "
              f"(resumed from {summary['resumed_from']}): {summary['s_per_step']:.3f} s/step, "
              f"final loss {summary['final_loss']:.4f}")
        print(f"checkpoint -> {summary['out']}   loss curve -> {summary['loss_png']}")
    return 0


def cmd_augment_preview(args) -> int:
    import numpy as np

    from glovla.expert.recording import demo_names, open_demos
    from glovla.policies.vla.augment import get_preset, preview

    recipe = get_preset(args.augment).with_overrides(args.augment_set)
    with open_demos(args.data) as f:
        g = f["data"][demo_names(f)[args.demo]]
        t = g["obs/agentview_rgb"].shape[0]
        steps = np.linspace(0, t - 1, args.frames).round().astype(int)
        image, wrist = g["obs/agentview_rgb"][()][steps], g["obs/eye_in_hand_rgb"][()][steps]
    print(preview(image, wrist, recipe, args.out, samples=args.samples, seed=args.seed))
    return 0


def _image_size_for(method: str, spec: str, given: int | None) -> int:
    """--image-size; else the image size our small-VLA checkpoints were trained at; else the one an
    openpi server announces in its metadata (asked once, briefly; unreachable: not asked); else
    the simulator's default."""
    if given:
        return given
    from glovla.policies.factory import parse_spec, scheme_of

    specs = list(parse_spec(method, spec).values())
    for s in specs:
        if scheme_of(s) == "ckpt":
            from glovla.policies.vla.checkpoint import read_config

            return int(read_config(s.split(":", 1)[1])["model"]["image_size"])
    for s in specs:
        if scheme_of(s) == "openpi":
            size = _announced_image_size(s)
            if size:
                return size
    return K.SIM_IMAGE_SIZE


def _announced_image_size(spec: str) -> int | None:
    """The ``image_size`` in an openpi server's metadata, or None (none announced, or unreachable:
    the evaluation then reports the connection errors per episode)."""
    from glovla.policies.clients import PolicyConnectionError
    from glovla.policies.clients.openpi import OpenPIClientPolicy
    from glovla.policies.factory import _host_port

    host, port = _host_port(spec.split("?", 1)[0], 8000)
    try:
        with OpenPIClientPolicy(host, port, connect_timeout_s=3.0, retries=0) as probe:
            size = probe.metadata.get("image_size")
    except (PolicyConnectionError, ValueError):
        return None
    return size if isinstance(size, int) and not isinstance(size, bool) and 16 <= size <= 1024 else None


def _overrides(cls, flag: str, items) -> dict:
    """``["z_p=0.2", "rho_o=0.01,0"]`` -> keyword overrides of the frozen dataclass ``cls`` (validated)."""
    import dataclasses

    fields = {f.name: f for f in dataclasses.fields(cls)}
    out = {}
    for item in items or []:
        key, sep, val = item.partition("=")
        if not sep or key not in fields:
            raise ValueError(f"{flag} {item!r}: expected NAME=VALUE with NAME one of {sorted(fields)}")
        default = getattr(cls(), key)
        try:
            if isinstance(default, tuple):
                out[key] = tuple(float(v) for v in val.split(","))
            elif isinstance(default, int):
                out[key] = int(val)
            else:
                out[key] = float(val)
        except ValueError:
            raise ValueError(f"{flag} {item!r}: {val!r} is not a valid value for {key} "
                             f"(default {default!r})") from None
    cls(**out)  # validate now, not in the workers
    return out


def _transport_overrides(items) -> dict:
    """``--transport`` overrides of :class:`~glovla.control.transport.TransportConfig`."""
    from glovla.control.transport import TransportConfig

    return _overrides(TransportConfig, "--transport", items)


def _expert_overrides(items) -> dict:
    """``--expert`` overrides of :class:`~glovla.expert.scripted.ExpertConfig`."""
    from glovla.expert.scripted import ExpertConfig

    return _overrides(ExpertConfig, "--expert", items)


def _scenes_arg(suite: str, values) -> list:
    """Scenes to evaluate: ``[None]`` (clean) for libero_object; ids for libero_challenge."""
    suites = ("libero_object", "libero_challenge")
    if suite not in suites:
        raise ValueError(f"unknown --suite {suite!r}; valid: {list(suites)}")
    if suite == "libero_object":
        if values:
            raise ValueError("--scenes needs --suite libero_challenge")
        return [None]
    return _challenge_scenes(values)


#: exit status of a long job (eval) that ran but recorded errors for some episodes (usage errors: 2)
EXIT_EPISODE_ERRORS = 3


def _coverage_ok(args, policies: dict, transport_overrides: dict) -> bool:
    """Eq. 12 for GloVLA's local policies: warn on stderr; False (refuse) only with --strict."""
    from glovla.control.transport import TransportConfig
    from glovla.evaluation import coverage

    found = coverage.check(policies, TransportConfig(**transport_overrides), eta=args.eta)
    bad = [c for c in found if c.covered is False]
    for c in bad:
        print(f"glovla: warning: {c.message()}", file=sys.stderr)
    if args.strict:
        for c in found:
            if c.covered is None:
                print(f"glovla: note: {c.message()}", file=sys.stderr)
        if bad:
            print("glovla: error: Eq. 12 coverage fails under --strict (train on clips with larger radii, "
                  "or lower epsilon / the handoff offsets)", file=sys.stderr)
            return False
    return True


def cmd_eval(args) -> int:
    from glovla.evaluation.protocol import evaluate, plan, summarize
    from glovla.policies.factory import parse_spec

    if len(args.method) != len(args.policy) or len(set(args.method)) != len(args.method):
        raise ValueError(f"--method and --policy pair up: got methods {args.method} and {len(args.policy)} "
                         f"policies (e.g. --method glovla fullvla --policy ckpt:DIR ckpt:DIR/full)")
    for method, spec in zip(args.method, args.policy):
        parse_spec(method, spec)  # fail fast on a bad spec
    scenes = _scenes_arg(args.suite, args.scenes)
    tasks = _tasks_arg(args.tasks)
    transport = _transport_overrides(args.transport)
    if GLOVLA in args.method:
        local = parse_spec(GLOVLA, args.policy[args.method.index(GLOVLA)])
        if not _coverage_ok(args, local, transport):
            return 2
    jobs = []  # several methods in one call share each (task, scene) build of a worker
    for method, spec in zip(args.method, args.policy):
        size = _image_size_for(method, spec, args.image_size)
        jobs += plan(tasks, args.runs, args.episodes, method, spec, args.seed, size,
                     scenes=scenes, transport=transport, first_run=args.first_run, corruption=args.corruption,
                     render_profile=args.render_profile)
    records = evaluate(jobs, args.out, workers=args.workers, progress=not args.json, videos=args.videos,
                       backend=args.backend, address=args.address)
    summary = summarize(records)
    from glovla.io import write_json_atomic

    write_json_atomic(Path(args.out) / "summary.json", summary)
    errs = [r for r in records if r.get("error")]
    if args.json:
        _print_json(summary)
        return EXIT_EPISODE_ERRORS if errs else 0
    print(f"{'method':<8} {'scene':<15} {'task':<18} {'success (mean±std over runs)':>30} "
          f"{'episodes':>9} {'errors':>7} "
          f"{'queries/ep':>11} {'policy s/ep':>12} {'wall s/ep':>10}")
    for r in summary["rows"]:
        sd = f" ± {r['success_std']:.1f}" if r["success_std"] is not None else ""
        ms = f"{r['success_mean']:.1f}{sd}" if r["success_mean"] is not None else "-"
        q = f"{r['queries_per_episode']:.1f}" if r["queries_per_episode"] is not None else "-"
        pt = f"{r['policy_time_s']:.2f}" if r["policy_time_s"] is not None else "-"
        w = f"{r['wall_s']:.1f}" if r["wall_s"] is not None else "-"
        print(f"{r['method']:<8} {r['scene'] or 'clean':<15} {r['task']:<18} {ms:>30} {r['episodes']:>9} "
              f"{r['errors']:>7} {q:>11} {pt:>12} {w:>10}")
    if errs:
        print(f"{len(errs)} episodes ended in an error (retried on the next run of this command); "
              f"first: {errs[0]['error']}")
    print(f"records -> {Path(args.out) / 'records.jsonl'}")
    if errs:
        print(f"glovla: {len(errs)} of {len(jobs)} episodes ended in an error (exit {EXIT_EPISODE_ERRORS})",
              file=sys.stderr)
        return EXIT_EPISODE_ERRORS
    return 0


def cmd_report(args) -> int:
    from glovla.evaluation.report import write_report
    from glovla.evaluation.tables import to_markdown

    tables = write_report(args.dirs, args.out)
    if args.json:
        _print_json(tables)
    else:
        for t in tables.values():
            print(to_markdown(t))
        print(f"tables (.md, .csv, .tex) and plots -> {args.out}")
        print(f"report -> {Path(args.out) / 'report.html'}")
    return 0


def _cmd_serve(args) -> int:
    from glovla.policies.server import run_from_args

    return run_from_args(args)


def cmd_demo(args) -> int:
    """The main job: FullVLA vs GloVLA with the shipped (or freshly trained) small policies."""
    from glovla.mainjob import DEFAULT_SCENES, DEFAULT_TASKS, MainJobConfig, run

    try:
        cfg = MainJobConfig(tasks=tuple(args.tasks or DEFAULT_TASKS), policies=args.policies,
                            scenes=tuple(args.scenes or DEFAULT_SCENES), episodes=args.episodes,
                            workers=args.workers, videos=args.videos, out=args.out, from_scratch=args.from_scratch,
                            demos=args.demos, train_steps=args.train_steps, image_size=args.image_size,
                            seed=args.seed)
    except (ValueError, KeyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return run(cfg)


def cmd_rollout(args) -> int:
    """One episode with any policy spec; prints its record, optionally saves the agentview video."""
    from glovla.control.transport import TransportConfig
    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.expert.rollout import episode_seed
    from glovla.policies.factory import make_policies, parse_spec
    from glovla.scenes import simulator
    from glovla.sim import SimConfig, get_task

    parse_spec(args.method, args.policy)
    task = get_task(args.task)
    scene = None if is_clean(args.scene) else args.scene
    if scene is not None:
        from glovla.scenes import spec_of

        spec_of(scene)  # an unknown id or a bad scene file fails here, before the simulator starts
    size = _image_size_for(args.method, args.policy, args.image_size)
    seed = episode_seed(args.seed, task.index, args.init)
    cfg = EpisodeConfig(method=args.method, transport=TransportConfig(**_transport_overrides(args.transport)),
                        record_video=bool(args.video))
    with simulator(SimConfig(image_size=size)) as sim:
        policies = make_policies(args.method, args.policy, sim, seed=seed)
        rec = run_episode(sim, task, args.init, policies, cfg, seed=seed, policy_id=args.policy, scene=scene)
    frames = rec.pop("video", None)
    if args.video and frames is not None and len(frames):
        from glovla.evaluation.video import write_gif

        rec["video"] = str(write_gif(frames, args.video, fps=args.fps))
    if args.json:
        _print_json(rec)
    else:
        outcome = "success" if rec["success"] else ("ERROR" if rec["error"] else "failure")
        print(f"{args.method} {task.short_name} init {args.init} scene {scene or 'clean'}: {outcome} "
              f"in {rec['steps']} steps, {rec['policy_queries']} policy queries, "
              f"{rec['policy_time_s']:.2f} s in the policy, {rec['wall_s']:.1f} s wall")
        if rec["steps_per_mode"]:
            print("steps per mode:", rec["steps_per_mode"])
        if rec["error"]:
            print(rec["error"])
        if rec.get("video"):
            print(f"video -> {rec['video']}")
    return 0 if not rec["error"] else 1


# ----------------------------------------------------------------------------- challenge
def _challenge_scenes(values) -> list:
    """``--scenes`` for challenge commands: ids, difficulties, types, or 'clean' (None)."""
    from glovla.challenge import CLEAN, select
    from glovla.scenes import is_scene_file, spec_of

    files = [v for v in (values or []) if is_scene_file(v)]
    for f in files:
        spec_of(f)  # validated now, before any work
    keys = [v for v in (values or []) if v != CLEAN and v not in files]
    out = [None] if values and CLEAN in values else []
    if keys or not values:  # nothing but 'clean' and files given: no shipped scenes
        out += [s.id for s in select(keys)]
    return out + files


def cmd_challenge_list(args) -> int:
    from glovla.challenge import LEVELS, select

    scenes = select(args.scenes)
    if args.json:
        _print_json({"scenes": [s.to_dict() for s in scenes],
                     "levels": {k: {str(lv): dict(v) for lv, v in t.items()} for k, t in LEVELS.items()}})
        return 0
    print(f"{'id':<16} {'difficulty':<10} {'seed':>5}  perturbations")
    for s in scenes:
        print(f"{s.id:<16} {s.difficulty:<10} {s.seed:>5}  {s.description}")
    counts = {d: sum(1 for s in scenes if s.difficulty == d) for d in ("easy", "medium", "hard")}
    print(f"{len(scenes)} scenes: " + ", ".join(f"{n} {d}" for d, n in counts.items()))
    return 0


def cmd_challenge_feasibility(args) -> int:
    from glovla.tools import feasibility as F

    scenes = _challenge_scenes(args.scenes)
    tasks = _tasks_arg(args.tasks)
    n_init = tasks[0].suite_spec.num_init_states
    if not (1 <= args.episodes <= n_init):
        raise ValueError(f"--episodes must be in [1, {n_init}], got {args.episodes}")
    t0 = time.perf_counter()
    records = F.run(scenes, tasks, list(range(args.episodes)), args.out, workers=args.workers, seed=args.seed,
                    progress=not args.json)
    tab = F.table(records)
    tab["summary"]["wall_s"] = round(time.perf_counter() - t0, 1)
    from glovla.io import write_json_atomic

    write_json_atomic(Path(args.out) / "feasibility.json", tab)
    if args.json:
        _print_json(tab)
        return 0
    names = [t.short_name for t in tasks]
    short = {n: n[:6] for n in names}
    print(f"{'scene':<16}" + "".join(f"{short[n]:>7}" for n in names))
    by = {(p["scene"], p["task"]): p for p in tab["pairs"]}
    for sc in scenes:
        cells = []
        for n in names:
            p = by.get((sc, n))
            cells.append(f"{100 * p['rate']:>6.0f}{'' if p['feasible'] else '!'}" if p else f"{'-':>7}")
        print(f"{sc or 'clean':<16}" + "".join(f"{c:>7}" for c in cells))
    sm = tab["summary"]
    print(f"{sm['feasible_pairs']}/{sm['pairs']} pairs at >= {100 * sm['bar']:.0f} % "
          f"({sm['episodes']} episodes; lowest {100 * (sm['min_rate'] or 0):.0f} %; '!' marks a pair below the bar)")
    print(f"records -> {Path(args.out) / 'feasibility.jsonl'}")
    return 0 if sm["feasible_pairs"] == sm["pairs"] else 1


def cmd_challenge_render(args) -> int:
    from glovla.tools import preview

    if args.image_size is None:
        args.image_size = K.PREVIEW_IMAGE_SIZE if args.scene else K.SHEET_IMAGE_SIZE

    if args.scene:
        scene = None if is_clean(args.scene) else args.scene
        if scene is not None:
            from glovla.scenes import spec_of

            spec_of(scene)
        out = preview.render_scene(args.task, scene, args.out, init_index=args.init, image_size=args.image_size)
    else:
        scenes = _challenge_scenes(args.scenes)
        if not args.scenes:
            scenes = [None] + scenes  # the clean scene first, for comparison
        out = preview.contact_sheet(args.task, scenes, args.out, init_index=args.init, image_size=args.image_size,
                                    workers=args.workers, progress=sys.stderr.isatty())
    print(f"wrote {out}")
    return 0


# ----------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="glovla", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("demo", help="main job: FullVLA vs GloVLA, clean + challenge scenes, tables and report")
    d.add_argument("--tasks", nargs="*", help="LIBERO-Object tasks (default: alphabet_soup butter tomato_sauce)")
    d.add_argument("--policies", default="libero_object",
                   help="shipped policy set: libero_object (robust recipe) | libero_object_plain (shift only)")
    d.add_argument("--scenes", nargs="*", help="'clean' and/or challenge scene ids (default: clean + one per type)")
    d.add_argument("--episodes", type=int, default=1, help="init states per task and scene, for both methods")
    d.add_argument("--workers", type=int, default=2)
    d.add_argument("--videos", type=int, default=1, help="GIFs per scene and method for the report (first task)")
    d.add_argument("--out", default="runs/demo")
    d.add_argument("--from-scratch", action="store_true", help="demos -> extraction -> training -> evaluation")
    d.add_argument("--demos", type=int, default=10, help="expert demos per task (--from-scratch)")
    d.add_argument("--train-steps", type=int, default=400, help="training steps per policy (--from-scratch)")
    d.add_argument("--image-size", type=int, default=K.POLICY_IMAGE_SIZE, help="camera images, pixels (--from-scratch)")
    d.add_argument("--seed", type=int, default=0)
    d.set_defaults(fn=cmd_demo, outputs={"out": "dir"})

    t = sub.add_parser("tasks", help="list the LIBERO-Object tasks")
    t.add_argument("--json", action="store_true")
    t.set_defaults(fn=cmd_tasks)

    ex = sub.add_parser("expert", help="the scripted expert").add_subparsers(dest="expert_cmd", required=True)
    ee = ex.add_parser("eval", help="per-task success of the scripted expert over official init states")
    ee.add_argument("--tasks", nargs="*", help="indices or names (default: all 10)")
    ee.add_argument("--episodes", type=int, default=50, help="init states per task, from index 0")
    ee.add_argument("--workers", type=int, default=1)
    ee.add_argument("--seed", type=int, default=0)
    ee.add_argument("--json", action="store_true")
    ee.set_defaults(fn=cmd_expert_eval)

    dm = sub.add_parser("demos", help="demo datasets").add_subparsers(dest="demos_cmd", required=True)
    g = dm.add_parser("generate", help="record successful expert demos (LIBERO HDF5 layout)")
    g.add_argument("--task", required=True)
    g.add_argument("--num", type=int, required=True)
    g.add_argument("--out", required=True)
    g.add_argument("--image-size", type=int, default=K.SIM_IMAGE_SIZE)
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--workers", type=int, default=1)
    g.add_argument("--expert", nargs="*", metavar="NAME=VALUE",
                   help="scripted-expert overrides, e.g. max_grasp_depth_m=inf "
                        "(no grasp-depth limit, as the first demos)")
    g.add_argument("--json", action="store_true")
    g.set_defaults(fn=cmd_demos_generate, outputs={"out": "dir"})
    i = dm.add_parser("info", help="summarize a demo file")
    i.add_argument("file")
    i.add_argument("--json", action="store_true")
    i.set_defaults(fn=cmd_demos_info)
    r = dm.add_parser("replay", help="replay actions, report divergence from recorded states")
    r.add_argument("file")
    r.add_argument("--tol", type=float, default=1e-6, help="max |state error| for a demo to count as reproduced")
    r.add_argument("--json", action="store_true")
    r.set_defaults(fn=cmd_demos_replay)
    x = sub.add_parser("extract", help="cut grasp and place clips out of full demos (Sec. III-B)")
    x.add_argument("--demos", nargs="+", required=True, help="LIBERO-layout HDF5 demo files")
    x.add_argument("--out", required=True)
    x.add_argument("--r-o", type=float, default=0.20, help="grasp-region radius r_o, m")
    x.add_argument("--r-b", type=float, default=0.20, help="place-region radius r_b, m")
    x.add_argument("--json", action="store_true")
    x.set_defaults(fn=cmd_extract, outputs={"out": "dir"})

    ev = sub.add_parser("eval", help="evaluate FullVLA or GloVLA with the paper's protocol (runs x episodes)")
    ev.add_argument("--backend", default="local", choices=["local", "ray"],
                    help="local spawned workers, or Ray (run it inside `unshare -n` or on your own cluster)")
    ev.add_argument("--address", help="Ray cluster address (default: start a local Ray instance)")
    ev.add_argument("--videos", type=int, default=0, metavar="K",
                    help="save an agentview GIF of the first K init states per task and scene (for the report)")
    ev.add_argument("--suite", default="libero_object", choices=["libero_object", "libero_challenge"])
    ev.add_argument("--scenes", nargs="*", help="challenge scenes: ids, difficulties or perturbation types, "
                    "or 'clean' (default with --suite libero_challenge: all 50)")
    ev.add_argument("--method", nargs="+", choices=list(METHODS), required=True,
                    help="one or both; with both, --policy takes one spec each, in the same order")
    ev.add_argument("--policy", nargs="+", required=True,
                    help=f"one per --method: {spec_help()}, or grasp=SPEC,place=SPEC")
    ev.add_argument("--tasks", nargs="*")
    ev.add_argument("--episodes", type=int, default=10, help="episodes per run")
    ev.add_argument("--runs", type=int, default=5)
    ev.add_argument("--first-run", type=int, default=0, metavar="R",
                    help="start at run R (run r uses init states episodes*r .. episodes*r + episodes - 1)")
    ev.add_argument("--workers", type=int, default=1)
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--image-size", type=int, default=None, help="default: the checkpoints' training size")
    ev.add_argument("--transport", nargs="*", metavar="NAME=VALUE",
                    help="transport-controller overrides, e.g. z_p=0.2 rho_o=0.01,0 epsilon=0.02 N_trans=150")
    ev.add_argument("--corruption", default=None, metavar="NAME",
                    help="policies see their images through this held-out corruption (dark, bright, hue, tint, "
                         "blur, noise, occlusion, shift): a validation set for training recipes that is not "
                         "LIBERO-Challenge")
    ev.add_argument("--render-profile", default=DEFAULT_PROFILE, choices=sorted(PROFILES),
                    help="how camera frames are drawn: faithful (default; robosuite's pixels with less work), "
                         "reference (robosuite's renderer) or fast (no anti-aliasing: other pixels; its "
                         "episodes are kept apart in the tables as policy '...|render=fast')")
    ev.add_argument("--eta", type=float, default=0.0, metavar="M",
                    help="bound on the center estimate's error for the Eq. 12 coverage check, m "
                         "(default 0: the simulator's centers are exact)")
    ev.add_argument("--strict", action="store_true",
                    help="refuse to run GloVLA when Eq. 12 shows handoffs outside the local policies' "
                         "clip regions")
    ev.add_argument("--out", required=True)
    ev.add_argument("--json", action="store_true")
    ev.set_defaults(fn=cmd_eval, outputs={"out": "dir"})

    rp = sub.add_parser("report", help="tables from episode records alone (Markdown, CSV, LaTeX)")
    rp.add_argument("dirs", nargs="+", help="glovla eval output directories")
    rp.add_argument("--out", required=True)
    rp.add_argument("--json", action="store_true")
    rp.set_defaults(fn=cmd_report, outputs={"out": "dir"})


    ro = sub.add_parser("rollout", help="one episode with any policy spec (record as JSON, optional GIF)")
    ro.add_argument("--method", required=True, choices=list(METHODS))
    ro.add_argument("--policy", required=True, help=f"{spec_help()}, or grasp=SPEC,place=SPEC")
    ro.add_argument("--task", required=True)
    ro.add_argument("--init", type=int, default=0, help="official init state index")
    ro.add_argument("--scene", help="LIBERO-Challenge scene id or a scene file (FILE.json; default: clean)")
    ro.add_argument("--seed", type=int, default=0)
    ro.add_argument("--image-size", type=int, default=None)
    ro.add_argument("--transport", nargs="*", metavar="NAME=VALUE")
    ro.add_argument("--video", help="write the agentview frames to this GIF")
    ro.add_argument("--fps", type=int, default=20)
    ro.add_argument("--json", action="store_true")
    ro.set_defaults(fn=cmd_rollout, outputs={"video": "file"})

    ch = sub.add_parser("challenge", help="LIBERO-Challenge: the 50 perturbed scenes").add_subparsers(
        dest="challenge_cmd", required=True)
    cl = ch.add_parser("list", help="print the scene registry")
    cl.add_argument("--scenes", nargs="*", help="ids, difficulties (easy/medium/hard) or perturbation types")
    cl.add_argument("--json", action="store_true")
    cl.set_defaults(fn=cmd_challenge_list)
    cf = ch.add_parser("feasibility", help="scripted-expert success per scene x task (bar: 90 %%)")
    cf.add_argument("--scenes", nargs="*", help="ids, difficulties, types or 'clean' (default: all 50)")
    cf.add_argument("--tasks", nargs="*", help="indices or names (default: all 10)")
    cf.add_argument("--episodes", type=int, default=10, help="init states per pair, from index 0")
    cf.add_argument("--workers", type=int, default=1)
    cf.add_argument("--seed", type=int, default=0)
    cf.add_argument("--out", default="runs/feasibility", help="records (resumed) and feasibility.json")
    cf.add_argument("--json", action="store_true")
    cf.set_defaults(fn=cmd_challenge_feasibility, outputs={"out": "dir"})
    cr = ch.add_parser("render", help="picture of one scene, or a contact sheet of many (agentview | wrist)")
    cr.add_argument("--task", required=True)
    cr.add_argument("--scene", help="one scene id, a scene file (FILE.json) or 'clean'; without it, a contact sheet")
    cr.add_argument("--scenes", nargs="*", help="contact-sheet scenes (default: clean + all 50)")
    cr.add_argument("--init", type=int, default=0, help="official init state index")
    cr.add_argument("--image-size", type=int, default=None)
    cr.add_argument("--workers", type=int, default=1)
    cr.add_argument("--out", required=True, help="PNG path")
    cr.set_defaults(fn=cmd_challenge_render, outputs={"out": "file"})

    from glovla.policies.server import build_parser as _serve_parser

    sv = sub.add_parser("serve", help="serve a policy over openpi's websocket protocol (127.0.0.1 by default)")
    _serve_parser(sv)
    sv.set_defaults(fn=_cmd_serve)

    tr = sub.add_parser("train", help="train our small VLA on full demos (FullVLA) or on clips (local policies)")
    tr.add_argument("--data", nargs="+", required=True, help="HDF5 demo or clip files")
    tr.add_argument("--out", required=True, help="checkpoint directory (resumed if it holds a run)")
    tr.add_argument("--steps", type=int, default=3000)
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--batch-size", type=int, default=64)
    tr.add_argument("--lr", type=float, default=3e-4)
    tr.add_argument("--ckpt-every", type=int, default=500)
    tr.add_argument("--threads", type=int, default=0, help="torch threads (0 = default)")
    tr.add_argument("--hold-out-inits", default="", metavar="SPEC",
                    help="official init states whose demos and clips are left out, e.g. 40-49 or 3,7")
    tr.add_argument("--state-features", choices=["rot6d", "axis_angle"], default="rot6d",
                    help="the state's orientation as the network sees it (axis_angle: as trained before rot6d)")
    tr.add_argument("--augment", choices=["robust", "plain"], default="robust",
                    help="image augmentation recipe (plain: random shift only, the first policies' recipe)")
    tr.add_argument("--augment-set", nargs="+", default=[], metavar="NAME=VALUE",
                    help="override fields of the recipe, e.g. brightness=0.5,2 p_blur=0")
    tr.add_argument("--image-norm", choices=["affine", "instance"], default="affine",
                    help="image input normalization (instance: per-image, per-channel standardization)")
    tr.add_argument("--cameras", nargs="+", choices=["agentview", "wrist"], default=["agentview", "wrist"],
                    help="cameras the network looks at (wrist: the wrist-only variant)")
    tr.add_argument("--json", action="store_true")
    tr.set_defaults(fn=cmd_train, outputs={"out": "dir"})

    ap = sub.add_parser("augment-preview", help="a PNG of a demo's frames as the training recipe shows them")
    ap.add_argument("--data", required=True, help="an HDF5 demo or clip file")
    ap.add_argument("--out", required=True, help="PNG path")
    ap.add_argument("--augment", choices=["robust", "plain"], default="robust")
    ap.add_argument("--augment-set", nargs="+", default=[], metavar="NAME=VALUE")
    ap.add_argument("--demo", type=int, default=0, help="which demo of the file (0 = first)")
    ap.add_argument("--frames", type=int, default=3, help="frames, evenly spaced through the demo")
    ap.add_argument("--samples", type=int, default=6, help="augmented draws per frame")
    ap.add_argument("--seed", type=int, default=0)
    ap.set_defaults(fn=cmd_augment_preview, outputs={"out": "file"})
    return p


#: Numeric arguments, wherever a command has them: the range a value must lie in (None: open).
NUMERIC_RANGES = {
    "workers": (1, None), "episodes": (1, None), "runs": (1, None), "num": (1, None), "demos": (1, None),
    "steps": (1, None), "train_steps": (1, None), "first_run": (0, None), "init": (0, None),
    "videos": (0, None), "threads": (0, None), "frames": (1, None), "samples": (1, None), "fps": (1, None),
    "image_size": (16, 1024), "tol": (0, None), "eta": (0, None),
}


def check_numbers(args) -> None:
    """Every numeric argument in its range (:data:`NUMERIC_RANGES`), before any work or directory."""
    for name, (lo, hi) in NUMERIC_RANGES.items():
        value = getattr(args, name, None)
        if value is None or isinstance(value, list) or isinstance(value, bool):
            continue
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            want = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
            raise ValueError(f"--{name.replace('_', '-')} {value}: must be {want}")


def check_outputs(args) -> None:
    """Every output path of a command, checked before any work: one place, one message style.

    ``args.outputs`` (set per subcommand) maps an argument to ``"dir"`` (created if missing; must
    not be a file) or ``"file"`` (its directory must exist; must not be a directory). Either must
    be writable: a read-only file system or a missing permission fails here, not after the work.
    """
    for name, kind in getattr(args, "outputs", {}).items():
        value = getattr(args, name, None)
        if not value:
            continue
        flag = "--" + name.replace("_", "-")
        path = Path(value)
        if kind == "dir" and path.exists() and not path.is_dir():
            raise ValueError(f"{flag} {value}: exists and is not a directory (give a directory)")
        if kind == "file":
            if path.is_dir():
                raise ValueError(f"{flag} {value}: is a directory (give a file name)")
            if not path.absolute().parent.is_dir():
                raise ValueError(f"{flag} {value}: directory {path.absolute().parent} does not exist")
        base = missing_dirs(path if kind == "dir" else path.absolute().parent)[1]
        if not base.is_dir():
            raise ValueError(f"{flag} {value}: {base} is not a directory")
        if not os.access(base, os.W_OK):
            raise PermissionError(f"{flag} {value}: {base} is not writable (read-only file system or no "
                                  f"permission); write somewhere else")


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        check_numbers(args)
        check_outputs(args)
        return int(args.fn(args) or 0)
    except KeyboardInterrupt:
        print("glovla: interrupted", file=sys.stderr)
        return 130
    except (KeyError, IndexError, ValueError, FileNotFoundError, PermissionError, RuntimeError, ImportError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"glovla: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
