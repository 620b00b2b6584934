"""``glovla study data-efficiency|radius|offsets``: the paper's studies as resumable plans."""

from __future__ import annotations

import sys
from pathlib import Path

from glovla.cli.common import EXIT_EPISODE_ERRORS
from glovla.cli.flags import add_config_flags, config_from_args, print_json


def cmd_study(args) -> int:
    from glovla.studies import plan as P

    if args.study == "offsets" and not args.policy:
        from glovla.mainjob import shipped_policies

        args.policy = f"ckpt:{shipped_policies('libero_object')}"
    cfg = config_from_args(P.StudyConfig, args)
    plan = P.build(cfg)
    if args.dry_run:
        if args.json:
            print_json({**plan.to_dict(), "episodes": plan.episodes, "cost_s": round(plan.cost_s(args.workers))})
        else:
            print(P.describe(plan, args.workers))
        return 0
    if not cfg.out:
        raise ValueError("--out is needed (or --dry-run)")
    from glovla.evaluation.report import write_report
    from glovla.evaluation.tables import to_markdown
    from glovla.studies.run import run

    records = run(plan, cfg.out, workers=args.workers, backend=args.backend, address=args.address,
                  progress=not args.json)
    out = Path(cfg.out)
    tables = write_report([out / "eval"], out / "report")
    study = {k: t for k, t in tables.items() if k.startswith("study_")}
    errors = [r for r in records if r.get("error")]
    if args.json:
        print_json({"tables": study, "episodes": len(records), "errors": len(errors)})
    else:
        for t in study.values():
            print(to_markdown(t))
        print(f"report -> {out / 'report' / 'report.html'}")
    if errors:
        print(f"glovla: {len(errors)} of {len(records)} episodes ended in an error (exit {EXIT_EPISODE_ERRORS}); "
              f"rerun to retry them", file=sys.stderr)
        return EXIT_EPISODE_ERRORS
    return 0


def register(sub) -> None:
    from glovla.studies.plan import CONDITIONS, OFFSET_AXES, STUDIES, StudyConfig

    st = sub.add_parser("study", help="the paper's studies: data efficiency, extraction radii, handoff offsets")
    st.add_argument("study", choices=STUDIES)
    add_config_flags(st, StudyConfig, exclude=("study",), choices={"axis": OFFSET_AXES},
                     help={"conditions": "scenes every cell is evaluated under: 'clean' and challenge ids "
                                         f"(default: {' '.join(CONDITIONS)})",
                           "policy": "offsets: the GloVLA policy set (default: the shipped libero_object)"})
    st.add_argument("--workers", type=int, default=1)
    st.add_argument("--backend", default="local", choices=["local", "ray"])
    st.add_argument("--address", help="Ray cluster address (default: a local Ray instance)")
    st.add_argument("--dry-run", action="store_true", help="print the plan and its estimated cost; run nothing")
    st.add_argument("--json", action="store_true")
    st.set_defaults(fn=cmd_study, outputs={"out": "dir"})
