"""``glovla eval`` (the paper's protocol, Sec. IV-A), ``glovla report`` and ``glovla rollout``."""

from __future__ import annotations

import sys
from pathlib import Path

from glovla.cli.common import EVAL_SUITES, EXIT_EPISODE_ERRORS, add_run_flags, check_scene, run_config, scenes_arg
from glovla.cli.flags import parse_overrides, print_json
from glovla.constants import GLOVLA, METHODS, SIM_ASSET_CACHE_MB
from glovla.evaluation.protocol import EPISODES_PER_RUN
from glovla.grounding import DEFAULT_IDENTIFIER, IDENTIFIERS
from glovla.policies.factory import image_size_for, spec_help
from glovla.sim.render import DEFAULT_PROFILE, PROFILES, UPSTREAM_PROFILE
from glovla.sim.scene import is_clean

#: policy schemes that reach policies trained on images of LIBERO's reference stack (MuJoCo 3.3.2)
UPSTREAM_SCHEMES = ("openpi", "gr00t", "lerobot")


def transport_overrides(items) -> dict:
    """``--transport`` overrides of :class:`~glovla.control.transport.TransportConfig`."""
    from glovla.control.transport import TransportConfig

    return parse_overrides(TransportConfig, "--transport", items)


def coverage_ok(args, policies: dict, transport: dict) -> bool:
    """Eq. 12 for GloVLA's local policies: warn on stderr; False (refuse) only with --strict."""
    from glovla.control.transport import TransportConfig
    from glovla.evaluation import coverage

    found = coverage.check(policies, TransportConfig(**transport), eta=args.eta)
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


def _plus_groups(variants: list[str], tasks) -> list:
    """One plan group per task of the selected LIBERO-Plus variants (1 run x 1 episode each)."""
    from glovla.liberoplus import parse_variant
    from glovla.liberoplus.scene import task_of

    wanted = {t.name for t in tasks}
    by_task: dict = {}
    for name in variants:
        task = task_of(parse_variant(name))
        if task.name in wanted:
            by_task.setdefault(task, []).append(name)
    if not by_task:
        raise ValueError("no LIBERO-Plus variant is left for these --tasks and --scenes")
    return [([t], names, 1, 1) for t, names in by_task.items()]


def render_profile_for(method: str, spec: str, given: str | None, quiet: bool = False) -> str:
    """``given``, or the profile a policy's training images call for: ``upstream`` (LIBERO's
    reference look) for remote VLAs and LeRobot checkpoints, else the default."""
    import sys

    from glovla.policies.factory import parse_spec, scheme_of

    if given is not None:
        return given
    remote = sorted({scheme_of(s) for s in parse_spec(method, spec).values()} & set(UPSTREAM_SCHEMES))
    if not remote:
        return DEFAULT_PROFILE
    if not quiet:
        print(f"{method}: rendering with profile '{UPSTREAM_PROFILE}' for the {'/'.join(remote)} policy: textures as "
              f"MuJoCo <= 3.3.2 (LIBERO's reference stack) draws them; --render-profile {DEFAULT_PROFILE} for this "
              f"MuJoCo's own look", file=sys.stderr)
    return UPSTREAM_PROFILE


def cmd_eval(args) -> int:
    from glovla.evaluation.protocol import evaluate, plan, summarize
    from glovla.io import write_json_atomic
    from glovla.policies.factory import parse_spec

    if len(args.method) != len(args.policy) or len(set(args.method)) != len(args.method):
        raise ValueError(f"--method and --policy pair up: got methods {args.method} and {len(args.policy)} "
                         f"policies (e.g. --method glovla fullvla --policy ckpt:DIR ckpt:DIR/full)")
    for method, spec in zip(args.method, args.policy):
        parse_spec(method, spec)  # fail fast on a bad spec
    run = run_config(args)
    scenes = scenes_arg(args.suite, args.scenes)
    tasks = run.task_list()
    transport = transport_overrides(args.transport)
    if GLOVLA in args.method:
        local = parse_spec(GLOVLA, args.policy[args.method.index(GLOVLA)])
        if not coverage_ok(args, local, transport):
            return 2
    # (tasks, scenes, runs, episodes) groups; LIBERO-Plus: each variant once, on its own task, from init 0
    if args.suite == "libero_plus_object":
        if args.runs not in (None, 1) or args.first_run or run.episodes not in (1, EPISODES_PER_RUN):
            raise ValueError("--suite libero_plus_object evaluates each variant once from init state 0, as "
                             "LIBERO-Plus does; leave out --runs, --first-run and --episodes")
        groups = _plus_groups(scenes, tasks)
    else:
        groups = [(tasks, scenes, 5 if args.runs is None else args.runs, run.episodes)]
    jobs = []  # several methods in one call share each (task, scene) build of a worker
    for method, spec in zip(args.method, args.policy):
        size = image_size_for(method, spec, args.image_size)
        profile = render_profile_for(method, spec, args.render_profile, quiet=args.json)
        for g_tasks, g_scenes, runs, episodes in groups:
            jobs += plan(g_tasks, runs, episodes, method, spec, run.seed, size,
                         scenes=g_scenes, transport=transport, first_run=args.first_run,
                         corruption=args.corruption, render_profile=profile, target=args.target,
                         localizer=args.localizer, max_steps=args.max_steps)
    if args.asset_cache_mb is not None:  # the workers' memory, not the episodes: not in the records
        for j in jobs:
            j["asset_cache_mb"] = args.asset_cache_mb
    records = evaluate(jobs, run.out, workers=run.workers, progress=not args.json, videos=args.videos,
                       backend=args.backend, address=args.address, video_format=args.video_format,
                       adopt_weights=args.adopt_weights)
    summary = summarize(records)
    write_json_atomic(Path(run.out) / "summary.json", summary)
    errs = [r for r in records if r.get("error")]
    if args.json:
        print_json(summary)
        return EXIT_EPISODE_ERRORS if errs else 0
    tw = max([18] + [len(r["task"]) for r in summary["rows"]])  # the task column fits a pair's name
    print(f"{'method':<8} {'scene':<15} {'task':<{tw}} {'success (mean±std over runs)':>30} "
          f"{'episodes':>9} {'errors':>7} {'queries/ep':>11} {'policy s/ep':>12} {'wall s/ep':>10}")
    fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
    for r in summary["rows"]:
        sd = f" ± {r['success_std']:.1f}" if r["success_std"] is not None else ""
        ms = f"{r['success_mean']:.1f}{sd}" if r["success_mean"] is not None else "-"
        print(f"{r['method']:<8} {r['scene'] or 'clean':<15} {r['task']:<{tw}} {ms:>30} {r['episodes']:>9} "
              f"{r['errors']:>7} {fmt(r['queries_per_episode'], '.1f'):>11} {fmt(r['policy_time_s'], '.2f'):>12} "
              f"{fmt(r['wall_s'], '.1f'):>10}")
    if errs:
        print(f"{len(errs)} episodes ended in an error (retried on the next run of this command); "
              f"first: {errs[0]['error']}")
    print(f"records -> {Path(run.out) / 'records.jsonl'}")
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
        print_json(tables)
        return 0
    for t in tables.values():
        print(to_markdown(t))
    print(f"tables (.md, .csv, .tex) and plots -> {args.out}")
    print(f"report -> {Path(args.out) / 'report.html'}")
    return 0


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
    check_scene(scene)
    size = image_size_for(args.method, args.policy, args.image_size)
    seed = episode_seed(args.seed, task.index, args.init)
    cfg = EpisodeConfig(method=args.method, transport=TransportConfig(**transport_overrides(args.transport)),
                        record_video=bool(args.video), target=args.target, localizer=args.localizer)
    profile = render_profile_for(args.method, args.policy, args.render_profile, quiet=args.json)
    with simulator(SimConfig(image_size=size, render_profile=profile)) as sim:
        policies = make_policies(args.method, args.policy, sim, seed=seed)
        rec = run_episode(sim, task, args.init, policies, cfg, seed=seed, policy_id=args.policy, scene=scene)
    rec["render_profile"] = profile
    rec["texture_cap_px"] = PROFILES[profile].max_texture_px  # glovla.sim.textures
    frames = rec.pop("video", None)
    if args.video and frames is not None and len(frames):
        from glovla.evaluation.video import write_video

        rec["video"] = str(write_video(frames, args.video, fps=args.fps))
    if args.json:
        print_json(rec)
        return 0 if not rec["error"] else 1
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


TARGET_HELP = ("GloVLA's target identification: privileged (the BDDL goal's object, the paper's "
               "simulation setting) or language (the object the instruction names; none or another: "
               "a failure)")
LOCALIZER_HELP = ("GloVLA's object localization (c_hat): privileged (the simulator's centers; default), "
                  "noisy:SIGMA_CM (seeded bias + jitter), depth (segmentation render + RGB-D back-projection), "
                  "learned / learned:CKPT_DIR (our small network on the agentview RGB; glovla localizer train) "
                  "or segmenter://HOST:PORT (masks from a segmentation server)")
TRANSPORT_HELP = ("transport-controller overrides, e.g. z_p=0.2 rho_o=0.01,0 epsilon=0.02 N_trans=150; "
                  "beyond the paper: planner=clearance, handoff=clearance, recovery=K")


def register(sub) -> None:
    ev = sub.add_parser("eval", help="evaluate FullVLA or GloVLA with the paper's protocol (runs x episodes)")
    ev.add_argument("--backend", default="local", choices=["local", "ray"],
                    help="local spawned workers, or Ray (run it inside `unshare -n` or on your own cluster)")
    ev.add_argument("--address", help="Ray cluster address (default: start a local Ray instance)")
    ev.add_argument("--videos", type=int, default=0, metavar="K",
                    help="save an agentview video of the first K init states per task and scene (for the report)")
    ev.add_argument("--video-format", default="gif", choices=["gif", "mp4"],
                    help="gif (Pillow) or mp4 (H.264; extra 'video': pip install 'glovla[video]')")
    ev.add_argument("--suite", default="libero_object", choices=list(EVAL_SUITES))
    ev.add_argument("--scenes", nargs="*", help="challenge scenes: ids, difficulties or perturbation types, "
                    "or 'clean' (default with --suite libero_challenge: all 50); LIBERO-Plus variants: axes, "
                    "'exact', tasks or variant names (default with --suite libero_plus_object: all 2518); "
                    "validation looks: look-K ids (default with --suite validation_looks: look-1 .. look-5)")
    ev.add_argument("--method", nargs="+", choices=list(METHODS), required=True,
                    help="one or both; with both, --policy takes one spec each, in the same order")
    ev.add_argument("--policy", nargs="+", required=True,
                    help=f"one per --method: {spec_help()}, or grasp=SPEC,place=SPEC")
    add_run_flags(ev, required=("out",), help={"episodes": "episodes per run (init states, see --first-run)"})
    ev.add_argument("--runs", type=int, default=None, help="runs per task and scene (default 5; LIBERO-Plus: 1)")
    ev.add_argument("--first-run", type=int, default=0, metavar="R",
                    help="start at run R (run r uses init states episodes*r .. episodes*r + episodes - 1)")
    ev.add_argument("--image-size", type=int, default=None, help="default: the checkpoints' training size")
    ev.add_argument("--transport", nargs="*", metavar="NAME=VALUE", help=TRANSPORT_HELP)
    ev.add_argument("--corruption", default=None, metavar="NAME",
                    help="policies see their images through this held-out corruption (dark, bright, hue, tint, "
                         "blur, noise, occlusion, shift): a validation set for training recipes that is not "
                         "LIBERO-Challenge")
    ev.add_argument("--max-steps", type=int, default=None, metavar="N",
                    help="episode step limit after warm-up, control steps (default: the suite's, 280 for "
                         "LIBERO-Object, 520 for two-object tasks); another limit is for a quick look and joins "
                         "the records' policy id, so its episodes never mix with the protocol's in a table")
    ev.add_argument("--adopt-weights", action="store_true",
                    help="records in --out without a weights fingerprint (written before records kept one) were "
                         "made with the checkpoints given now: count them as done instead of running them again, "
                         "stamped with these checkpoints' fingerprints and weights_adopted=true; only on your "
                         "word, so use it only when you know which weights made them")
    ev.add_argument("--asset-cache-mb", type=int, default=None, metavar="MIB",
                    help=f"capacity of MuJoCo's asset cache in each worker (default: {SIM_ASSET_CACHE_MB}; "
                         "MuJoCo's own: 500); 0 kept a worker 240-260 MiB smaller and made each later scene "
                         "build ~1.5 s slower (benchmarks/worker_memory.py)")
    ev.add_argument("--render-profile", default=None, choices=sorted(PROFILES),
                    help="how camera frames are drawn: faithful (the default for our policies; robosuite's "
                         "pixels with less work), upstream (the default for openpi / GR00T / LeRobot policies: "
                         "textures as MuJoCo <= 3.3.2, LIBERO's reference stack, draws them), reference "
                         "(robosuite's renderer) or fast (no anti-aliasing); episodes of upstream and fast are "
                         "kept apart in the tables as policy '...|render=NAME'")
    ev.add_argument("--target", default=DEFAULT_IDENTIFIER, choices=list(IDENTIFIERS), help=TARGET_HELP)
    ev.add_argument("--localizer", default="privileged", metavar="SPEC", help=LOCALIZER_HELP)
    ev.add_argument("--eta", type=float, default=0.0, metavar="M",
                    help="bound on the center estimate's error for the Eq. 12 coverage check, m "
                         "(default 0: the simulator's centers are exact)")
    ev.add_argument("--strict", action="store_true",
                    help="refuse to run GloVLA when Eq. 12 shows handoffs outside the local policies' "
                         "clip regions")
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
    ro.add_argument("--render-profile", default=None, choices=sorted(PROFILES),
                    help="how camera frames are drawn (default: upstream for openpi / GR00T / LeRobot policies, "
                         "faithful for ours; see glovla eval --help)")
    ro.add_argument("--init", type=int, default=0, help="official init state index")
    ro.add_argument("--scene", help="LIBERO-Challenge scene id, a scene file (FILE.json) or a LIBERO-Plus "
                    "variant name (default: clean)")
    ro.add_argument("--target", default=DEFAULT_IDENTIFIER, choices=list(IDENTIFIERS), help=TARGET_HELP)
    ro.add_argument("--localizer", default="privileged", metavar="SPEC", help=LOCALIZER_HELP)
    ro.add_argument("--seed", type=int, default=0)
    ro.add_argument("--image-size", type=int, default=None)
    ro.add_argument("--transport", nargs="*", metavar="NAME=VALUE", help=TRANSPORT_HELP)
    ro.add_argument("--video", help="write the agentview frames to this video (.mp4: extra 'video'; or .gif)")
    ro.add_argument("--fps", type=int, default=20)
    ro.add_argument("--json", action="store_true")
    ro.set_defaults(fn=cmd_rollout, outputs={"video": "file"})
