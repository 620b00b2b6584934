"""``glovla train`` and ``glovla augment-preview``: our small VLA and its augmentation recipe."""

from __future__ import annotations

from pathlib import Path

from glovla.cli.flags import add_config_flags, config_from_args, index_set, print_json

#: TrainConfig fields that are flags of ``glovla train`` (the rest are the recipe's own)
TRAIN_FLAGS = ("steps", "seed", "batch_size", "lr", "ckpt_every", "threads", "state_features", "image_norm", "encoder",
               "cameras")


def cmd_train(args) -> int:
    from glovla.formats.lerobot import hdf5_inputs
    from glovla.policies.vla.config import TrainConfig, get_preset
    from glovla.policies.vla.train import train

    recipe = get_preset(args.augment).with_overrides(args.augment_set)
    cfg = config_from_args(TrainConfig, args, only=TRAIN_FLAGS, augment=recipe)
    data = hdf5_inputs(args.data, Path(args.out) / "lerobot_import", progress=not args.json)
    summary = train(data, args.out, cfg, progress=not args.json, hold_out_inits=index_set(args.hold_out_inits))
    if args.json:
        print_json(summary)
        return 0
    print(f"trained {summary['params'] / 1e6:.2f} M params on {summary['samples']} samples "
          f"({len(summary['instructions'])} instructions) for {summary['steps']} steps "
          f"(resumed from {summary['resumed_from']}): {summary['s_per_step']:.3f} s/step, "
          f"final loss {summary['final_loss']:.4f}")
    print(f"checkpoint -> {summary['out']}   loss curve -> {summary['loss_png']}")
    return 0


def cmd_augment_preview(args) -> int:
    import numpy as np

    from glovla.datafile import demo_names, open_demos
    from glovla.policies.vla.augment import get_preset, preview

    recipe = get_preset(args.augment).with_overrides(args.augment_set)
    with open_demos(args.data) as f:
        names = demo_names(f)
        if not names or args.demo >= len(names):
            from glovla.datafile import DemoFileError

            raise DemoFileError(f"{args.data}: --demo {args.demo}, but the file holds {len(names)} demos "
                                f"(give 0 .. {len(names) - 1})")
        g = f["data"][names[args.demo]]
        t = g["obs/agentview_rgb"].shape[0]
        steps = np.linspace(0, t - 1, args.frames).round().astype(int)
        image, wrist = g["obs/agentview_rgb"][()][steps], g["obs/eye_in_hand_rgb"][()][steps]
        masks = None
        if recipe.needs_masks:
            from glovla.datafile import MASK_KEYS, DemoFileError

            keys = [f"obs/{MASK_KEYS[k]}" for k in ("agentview_rgb", "eye_in_hand_rgb")]
            if any(k not in g for k in keys):
                raise DemoFileError(f"{args.data}: {names[args.demo]}: no background masks (recipe "
                                    f"{args.augment!r} replaces backgrounds): run `glovla demos masks {args.data}`")
            masks = tuple(g[k][()][steps] for k in keys)
    print(preview(image, wrist, recipe, args.out, samples=args.samples, seed=args.seed, masks=masks))
    return 0


def _recipe_flags(parser) -> None:
    from glovla.policies.vla.config import PRESETS

    parser.add_argument("--augment", choices=list(PRESETS), default="robust",
                        help="image augmentation recipe (plain: random shift only, the first policies' recipe)")
    parser.add_argument("--augment-set", nargs="+", default=[], metavar="NAME=VALUE",
                        help="override fields of the recipe, e.g. brightness=0.5,2 p_blur=0")


def register(sub) -> None:
    from glovla.policies.vla.config import CAMERAS, ENCODERS, IMAGE_NORMS, STATE_FEATURES, TrainConfig

    tr = sub.add_parser("train", help="train our small VLA on full demos (FullVLA) or on clips (local policies)")
    tr.add_argument("--data", nargs="+", required=True,
                    help="HDF5 demo or clip files, or LeRobot dataset directories (imported into OUT/lerobot_import)")
    tr.add_argument("--out", required=True, help="checkpoint directory (resumed if it holds a run)")
    add_config_flags(tr, TrainConfig, only=TRAIN_FLAGS,
                     choices={"state_features": sorted(STATE_FEATURES), "image_norm": IMAGE_NORMS,
                              "cameras": CAMERAS, "encoder": ENCODERS},
                     help={"threads": "torch threads (0 = torch's default)",
                           "encoder": "each camera's image encoder (efficientnet_lite0: a frozen ImageNet-pretrained "
                                      "trunk, extra 'encoder'; a labelled variant)",
                           "cameras": "cameras the network looks at (wrist: the wrist-only variant)",
                           "image_norm": "image input normalization (instance: per-image, per-channel "
                                         "standardization)"})
    tr.add_argument("--hold-out-inits", default="", metavar="SPEC",
                    help="official init states whose demos and clips are left out, e.g. 40-49 or 3,7")
    _recipe_flags(tr)
    tr.add_argument("--json", action="store_true")
    tr.set_defaults(fn=cmd_train, outputs={"out": "dir"})

    ap = sub.add_parser("augment-preview", help="a PNG of a demo's frames as the training recipe shows them")
    ap.add_argument("--data", required=True, help="an HDF5 demo or clip file")
    ap.add_argument("--out", required=True, help="PNG path")
    _recipe_flags(ap)
    ap.add_argument("--demo", type=int, default=0, help="which demo of the file (0 = first)")
    ap.add_argument("--frames", type=int, default=3, help="frames, evenly spaced through the demo")
    ap.add_argument("--samples", type=int, default=6, help="augmented draws per frame")
    ap.add_argument("--seed", type=int, default=0)
    ap.set_defaults(fn=cmd_augment_preview, outputs={"out": "file"})
