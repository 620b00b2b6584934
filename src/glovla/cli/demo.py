"""``glovla demo``: the main job (the README's first command), FullVLA vs GloVLA end to end."""

from __future__ import annotations

from dataclasses import asdict

from glovla.cli.common import add_run_flags, run_config
from glovla.cli.flags import add_config_flags, config_from_args


def cmd_demo(args) -> int:
    from glovla.mainjob import MainJobConfig, run

    return run(config_from_args(MainJobConfig, args, exclude=("run",), run=run_config(args)))


def register(sub) -> None:
    from glovla.mainjob import DEFAULT_RUN, MainJobConfig

    d = sub.add_parser("demo", help="main job: FullVLA vs GloVLA, clean + challenge scenes, tables and report")
    add_run_flags(d, defaults=asdict(DEFAULT_RUN),
                  help={"tasks": "LIBERO-Object tasks, names or indices",
                        "episodes": "init states per task and scene, for both methods"})
    add_config_flags(d, MainJobConfig, exclude=("run",))
    d.set_defaults(fn=cmd_demo, outputs={"out": "dir"})
