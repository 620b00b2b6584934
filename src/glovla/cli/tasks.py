"""``glovla tasks``: the LIBERO-Object task table."""

from __future__ import annotations

from glovla.cli.flags import print_json


def cmd_tasks(args) -> int:
    from glovla.sim import TASKS

    rows = [
        {"index": t.index, "short_name": t.short_name, "instruction": t.instruction, "object": t.object_name,
         "basket": t.basket_name, "init_states": t.init_states_file}
        for t in TASKS
    ]
    if args.json:
        print_json(rows)
    else:
        for r in rows:
            print(f"{r['index']:>2}  {r['short_name']:<18} {r['instruction']}")
    return 0


def register(sub) -> None:
    t = sub.add_parser("tasks", help="list the LIBERO-Object tasks")
    t.add_argument("--json", action="store_true")
    t.set_defaults(fn=cmd_tasks)
