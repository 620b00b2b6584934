"""``glovla challenge list|feasibility|render``: the LIBERO-Challenge scenes."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from glovla import constants as K
from glovla.cli.common import add_run_flags, challenge_scenes, check_scene, run_config
from glovla.cli.flags import print_json
from glovla.sim.scene import is_clean


def cmd_challenge_list(args) -> int:
    from glovla.challenge import LEVELS, select

    scenes = select(args.scenes)
    if args.json:
        print_json({"scenes": [s.to_dict() for s in scenes],
                    "levels": {k: {str(lv): dict(v) for lv, v in t.items()} for k, t in LEVELS.items()}})
        return 0
    print(f"{'id':<16} {'difficulty':<10} {'seed':>5}  perturbations")
    for s in scenes:
        print(f"{s.id:<16} {s.difficulty:<10} {s.seed:>5}  {s.description}")
    counts = {d: sum(1 for s in scenes if s.difficulty == d) for d in ("easy", "medium", "hard")}
    print(f"{len(scenes)} scenes: " + ", ".join(f"{n} {d}" for d, n in counts.items()))
    return 0


def cmd_challenge_feasibility(args) -> int:
    from glovla.io import write_json_atomic
    from glovla.tools import feasibility as F

    run = run_config(args)
    scenes = challenge_scenes(args.scenes)
    tasks = run.task_list()
    n_init = tasks[0].suite_spec.num_init_states
    if not (1 <= run.episodes <= n_init):
        raise ValueError(f"--episodes must be in [1, {n_init}], got {run.episodes}")
    t0 = time.perf_counter()
    records = F.run(scenes, tasks, list(range(run.episodes)), run.out, workers=run.workers, seed=run.seed,
                    progress=not args.json)
    tab = F.table(records)
    tab["summary"]["wall_s"] = round(time.perf_counter() - t0, 1)
    write_json_atomic(Path(run.out) / "feasibility.json", tab)
    if args.json:
        print_json(tab)
        return 0
    names = [t.short_name for t in tasks]
    print(f"{'scene':<16}" + "".join(f"{n[:6]:>7}" for n in names))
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
    print(f"records -> {Path(run.out) / 'feasibility.jsonl'}")
    return 0 if sm["feasible_pairs"] == sm["pairs"] else 1


def cmd_challenge_render(args) -> int:
    from glovla.tools import preview

    if args.image_size is None:
        args.image_size = K.PREVIEW_IMAGE_SIZE if args.scene else K.SHEET_IMAGE_SIZE
    if args.scene:
        scene = None if is_clean(args.scene) else args.scene
        check_scene(scene)
        out = preview.render_scene(args.task, scene, args.out, init_index=args.init, image_size=args.image_size)
    else:
        scenes = challenge_scenes(args.scenes)
        if not args.scenes:
            scenes = [None] + scenes  # the clean scene first, for comparison
        out = preview.contact_sheet(args.task, scenes, args.out, init_index=args.init, image_size=args.image_size,
                                    workers=args.workers, progress=sys.stderr.isatty())
    print(f"wrote {out}")
    return 0


def register(sub) -> None:
    ch = sub.add_parser("challenge", help="LIBERO-Challenge: the 50 perturbed scenes").add_subparsers(
        dest="challenge_cmd", required=True)
    cl = ch.add_parser("list", help="print the scene registry")
    cl.add_argument("--scenes", nargs="*", help="ids, difficulties (easy/medium/hard) or perturbation types")
    cl.add_argument("--json", action="store_true")
    cl.set_defaults(fn=cmd_challenge_list)

    cf = ch.add_parser("feasibility", help="scripted-expert success per scene x task (bar: 90 %%)")
    cf.add_argument("--scenes", nargs="*", help="ids, difficulties, types or 'clean' (default: all 50)")
    add_run_flags(cf, defaults={"out": "runs/feasibility"},
                  help={"episodes": "init states per pair, from index 0",
                        "out": "records (resumed) and feasibility.json"})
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
