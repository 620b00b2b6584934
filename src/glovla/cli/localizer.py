"""``glovla localizer train|error``: the learned localizer's training, and any localizer's own error."""

from __future__ import annotations

from glovla.cli.flags import add_config_flags, config_from_args, index_set, print_json

#: FrameConfig fields that are flags of ``glovla localizer train``
FRAME_FLAGS = ("size", "train_states", "per_state", "shift_m", "turn_deg", "camera_shift_m", "camera_turn_deg")
#: LocalizerTrainConfig fields that are flags of ``glovla localizer train``
TRAIN_FLAGS = ("steps", "batch", "lr", "width", "z_weight", "heatmap_weight", "threads", "seed")


def cmd_localizer_train(args) -> int:
    from glovla.cli.common import tasks_arg
    from glovla.localization.frames import FrameConfig
    from glovla.localization.train import LocalizerTrainConfig, run

    tcfg = config_from_args(LocalizerTrainConfig, args, only=TRAIN_FLAGS)
    fcfg = config_from_args(FrameConfig, args, only=FRAME_FLAGS, seed=tcfg.seed)
    summary = run(args.out, tasks_arg(args.tasks), fcfg, tcfg, workers=args.workers, progress=not args.json)
    if args.json:
        print_json(summary)
        return 0
    e = summary["train_error_cm"]
    print(f"trained on {summary['frames']} frames for {summary['steps']} steps ({summary['seconds_this_run']} s "
          f"this run): final loss {summary['final_loss']}, 3D error on the training frames median {e['median']} cm, "
          f"p95 {e['p95']} cm")
    print(f"checkpoint -> {args.out}   (use: --localizer learned:{args.out}; measure: glovla localizer error)")
    return 0


def cmd_localizer_error(args) -> int:
    from glovla.cli.common import challenge_scenes, check_scene, tasks_arg
    from glovla.localization import make_localizer
    from glovla.localization.error import error_table, measure

    make_localizer(args.localizer)  # a bad spec fails before any simulator starts
    scenes = challenge_scenes(args.scenes) if args.scenes else [None]
    for s in scenes:
        check_scene(s)
    inits = index_set(args.inits)
    if not inits:
        raise ValueError("--inits names no init state")
    rows = measure(args.localizer, tasks_arg(args.tasks), scenes, inits, workers=args.workers,
                   out=args.out, progress=not args.json)
    table = error_table(rows)
    if args.json:
        print_json(table)
    else:
        print(table["markdown"])
        if args.out:
            print(f"per-episode errors -> {args.out}")
    return 0


def register(sub) -> None:
    from glovla.localization.frames import FrameConfig
    from glovla.localization.train import LocalizerTrainConfig

    lo = sub.add_parser("localizer", help="the learned localizer: train it, or measure any localizer's error")
    lsub = lo.add_subparsers(dest="localizer_command", required=True)
    tr = lsub.add_parser("train", help="render frames of clean LIBERO-Object scenes and train the learned "
                                      "localizer on them (both resume on rerun)")
    tr.add_argument("--out", required=True, help="directory: frames/ and the checkpoint (resumed if it holds a run)")
    tr.add_argument("--tasks", nargs="*", default=[],
                    help="LIBERO-Object tasks whose scenes are rendered (default: all 10)")
    tr.add_argument("--workers", type=int, default=2, help="processes rendering frames")
    add_config_flags(tr, FrameConfig, only=FRAME_FLAGS)
    add_config_flags(tr, LocalizerTrainConfig, only=TRAIN_FLAGS)
    tr.add_argument("--json", action="store_true")
    tr.set_defaults(fn=cmd_localizer_train, outputs={"out": "dir"})

    er = lsub.add_parser("error", help="a localizer's 3D error at the episode's start (no policy runs)")
    er.add_argument("--localizer", default="learned", metavar="SPEC",
                    help="learned, learned:CKPT_DIR, depth, noisy:SIGMA_CM, ... (default: the shipped learned one)")
    er.add_argument("--tasks", nargs="*", default=[], help="LIBERO-Object tasks (default: all 10)")
    er.add_argument("--scenes", nargs="*", help="challenge scenes (ids, difficulties, types, 'clean'); default clean")
    er.add_argument("--inits", default="40-49", metavar="SPEC",
                    help="official init states, e.g. 40-49 (the ones the shipped localizer never saw)")
    er.add_argument("--workers", type=int, default=2)
    er.add_argument("--out", help="JSON Lines file of the per-episode errors")
    er.add_argument("--json", action="store_true")
    er.set_defaults(fn=cmd_localizer_error, outputs={"out": "file"})
