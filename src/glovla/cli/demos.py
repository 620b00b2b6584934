"""``glovla demos generate|info|replay`` and ``glovla extract``: demo files and the clips cut from them."""

from __future__ import annotations

from pathlib import Path

from glovla import constants as K
from glovla.cli.common import tasks_arg
from glovla.cli.flags import add_config_flags, config_from_args, parse_overrides, print_json


def cmd_demos_generate(args) -> int:
    from glovla.expert.recording import info
    from glovla.expert.rollout import generate_demos
    from glovla.expert.scripted import ExpertConfig

    (task,) = tasks_arg([args.task])
    expert = parse_overrides(ExpertConfig, "--expert", args.expert)
    randomize = None
    if args.randomize is not None:
        from glovla.randomization import RandomizationConfig

        randomize = parse_overrides(RandomizationConfig, "--randomize", args.randomize)
    path, results = generate_demos(task, args.num, args.out, image_size=args.image_size, seed=args.seed,
                                   workers=args.workers, progress=not args.json, expert=expert,
                                   randomize=randomize)
    summary = info(path)
    summary["attempts"] = len(results)
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {summary['demos']} demos ({summary['total_steps']} steps, {len(results)} attempts) to {path}")
    return 0


def cmd_demos_info(args) -> int:
    from glovla.expert.recording import info

    s = info(args.file)
    if args.json:
        print_json(s)
    else:
        for k, v in s.items():
            print(f"{k:<14} {v}")
    return 0


def cmd_demos_replay(args) -> int:
    from glovla.expert.recording import replay

    rep = replay(args.file, tol=args.tol)
    if args.json:
        print_json(rep)
    else:
        for r in rep["demos"]:
            flag = "ok" if r["ok"] else "DIVERGED"
            print(f"{r['demo']:<10} steps={r['steps']:>4} max_state_error={r['max_state_error']:.3g} "
                  f"success={r['success']} {flag}")
        print("all demos reproduce" if rep["all_ok"] else f"some demos diverge beyond {args.tol:g}")
    return 0 if rep["all_ok"] else 1


def cmd_demos_masks(args) -> int:
    from tqdm import tqdm

    from glovla.expert.recording import masks_job
    from glovla.parallel import run_jobs

    files = [str(p) for p in args.files]
    rows = []
    jobs = [{"path": p, "tol": args.tol} for p in files]
    with tqdm(total=len(jobs), desc="masks", unit="file", disable=args.json or len(jobs) < 2) as bar:
        for r in run_jobs(masks_job, jobs, workers=args.workers):
            rows.append(r)
            bar.update(1)
            if not args.json:
                frac = r["background_fraction"]
                extra = (f", frames re-rendered within {r['frame_diff_max']:.2f} grey levels ({r['orientation']}), "
                         f"arena share agentview {frac[0]:.2f} / wrist {frac[1]:.2f}") if r["masked"] else ""
                tqdm.write(f"{r['file']}: masked {r['masked']} demos, {r['kept']} had masks{extra}")
    if args.json:
        print_json(sorted(rows, key=lambda r: files.index(r["file"])))
    return 0


def cmd_demos_export(args) -> int:
    from glovla.formats.lerobot import ExportConfig, export_lerobot

    cfg = config_from_args(ExportConfig, args, only=("fps", "codec", "crf"))
    s = export_lerobot(args.files, args.out, config=cfg, progress=not args.json)
    if args.json:
        print_json(s)
    else:
        print(f"wrote a LeRobot v3.0 dataset of {s['episodes']} {s['kind']} ({s['frames']} frames, {len(s['tasks'])} "
              f"tasks, {s['image_size']} px) to {s['out']}")
    return 0


def cmd_demos_import(args) -> int:
    from glovla.formats.lerobot import import_lerobot

    s = import_lerobot(args.dataset, args.out, progress=not args.json)
    if args.json:
        print_json(s)
    else:
        print(f"imported {s['episodes']} episodes ({s['frames']} frames) as {s['kind']}:")
        for p in s["outputs"]:
            print(f"  {p}")
    return 0


def cmd_extract(args) -> int:
    from glovla.extraction.dataset import extract
    from glovla.extraction.rules import ExtractionConfig
    from glovla.formats.lerobot import hdf5_inputs

    cfg = config_from_args(ExtractionConfig, args, only=("r_o", "r_b"))
    demos = hdf5_inputs(args.demos, Path(args.out) / "lerobot_import", kind="demos", progress=not args.json)
    m = extract(demos, args.out, config=cfg, progress=not args.json)
    if args.json:
        print_json({k: v for k, v in m.items() if k != "demos"})
        return 0
    s = m["summary"]
    unit = "demos" if s["segments"] == s["demos"] else f"target segments of {s['demos']} demos"
    print(f"r_o={cfg.r_o} m, r_b={cfg.r_b} m: retained {s['retained']}/{s['segments']} {unit} "
          f"({100 * s['retained_fraction']:.0f}%)")
    w = max([18, *(len(t) for t in s["per_task"])])
    print(f"{'task':<{w}} {'kept':>7} {'grasp len min/mean/max':>24} {'place len min/mean/max':>24} "
          f"{'to lift':>12} {'to success':>12}")
    fmt = lambda x: "-" if x["count"] == 0 else f"{x['min']}/{x['mean']:.0f}/{x['max']}"  # noqa: E731
    for t, row in s["per_task"].items():
        print(f"{t:<{w}} {row['retained']:>3}/{row.get('segments', row['demos']):<3} {fmt(row['grasp_len']):>24} "
              f"{fmt(row['place_len']):>24} {fmt(row['grasp_steps']):>12} {fmt(row['place_steps']):>12}")
        for reason in row["reasons"]:
            print(f"    not retained: {reason}")
    b = s["budgets"]
    print(f"step budgets these demos support (2 x the slowest demo, glovla.control.budgets): "
          f"N_grasp={b['N_grasp']} N_place={b['N_place']}")
    for ph, path in m["outputs"].items():
        print(f"{ph} clips -> {path}")
    print(f"manifest  -> {Path(args.out) / 'manifest.json'}")
    return 0


def register(sub) -> None:
    from glovla.extraction.rules import ExtractionConfig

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
    g.add_argument("--randomize", nargs="*", metavar="NAME=VALUE",
                   help="labelled variant, not the main comparison: a randomized look per episode (procedural "
                        "floor and wall textures, tints, lights, camera jitter; the same physics), e.g. "
                        "--randomize or --randomize p_floor=1 light=0.3,2 (glovla.randomization)")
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

    mk = dm.add_parser("masks", help="add per-step background masks (arena vs robot and objects) to demo or "
                                     "clip files, for the recipe's background replacement")
    mk.add_argument("files", nargs="+", help="HDF5 demo or clip files with states and images (rewritten atomically; "
                                             "demos that have masks are kept)")
    mk.add_argument("--workers", type=int, default=1, help="files masked at once, one process each")
    mk.add_argument("--tol", type=float, default=K.MASK_CHECK_TOL,
                    help="largest mean grey-level difference between a recorded frame and its state rendered "
                         "again (the check that the masks fit the file's pixels)")
    mk.add_argument("--json", action="store_true")
    mk.set_defaults(fn=cmd_demos_masks)

    from glovla.formats.lerobot import ExportConfig

    ex = dm.add_parser("export", help="write demo or clip files as a LeRobot dataset (v3.0)")
    ex.add_argument("files", nargs="+", help="HDF5 demo files, or clip files (not both)")
    ex.add_argument("--format", choices=["lerobot"], default="lerobot")
    ex.add_argument("--out", required=True, help="a new directory (LeRobotDataset(repo_id, root=OUT) loads it)")
    add_config_flags(ex, ExportConfig, only=("fps", "codec", "crf"),
                     help={"codec": "ffmpeg video encoder (libsvtav1 = AV1, LeRobot's default; libx264)",
                           "crf": "video quality: lower keeps the frames closer (LeRobot: 30)"})
    ex.add_argument("--json", action="store_true")
    ex.set_defaults(fn=cmd_demos_export, outputs={"out": "dir"})
    im = dm.add_parser("import", help="write a LeRobot dataset (v3.0) as HDF5 demo or clip files")
    im.add_argument("dataset", help="the dataset directory (meta/info.json inside)")
    im.add_argument("--format", choices=["lerobot"], default="lerobot")
    im.add_argument("--out", required=True)
    im.add_argument("--json", action="store_true")
    im.set_defaults(fn=cmd_demos_import, outputs={"out": "dir"})

    x = sub.add_parser("extract", help="cut grasp and place clips out of full demos (Sec. III-B)")
    x.add_argument("--demos", nargs="+", required=True,
                   help="LIBERO-layout HDF5 demo files or LeRobot dataset directories (imported into "
                        "OUT/lerobot_import first)")
    x.add_argument("--out", required=True)
    add_config_flags(x, ExtractionConfig, only=("r_o", "r_b"))
    x.add_argument("--json", action="store_true")
    x.set_defaults(fn=cmd_extract, outputs={"out": "dir"})
