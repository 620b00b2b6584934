"""``glovla tasks``: the LIBERO-Object task table and the two-object tasks on its scenes."""

from __future__ import annotations

from glovla.cli.flags import print_json


def cmd_tasks(args) -> int:
    from glovla.sim.tasks import PAIR_TASKS, TASKS

    rows = [
        {"suite": t.suite, "index": t.index, "short_name": t.short_name, "instruction": t.instruction,
         "object": t.object_name, "objects": list(t.targets), "basket": t.basket_name,
         "init_states": t.init_states_file, "max_steps": t.suite_spec.max_steps}
        for t in (*TASKS, *PAIR_TASKS)
    ]
    if args.json:
        print_json(rows)
    else:
        suite = None
        for r in rows:
            if r["suite"] != suite:
                suite = r["suite"]
                print(f"{suite} (max {r['max_steps']} steps)")
            print(f"  {r['index']:>2}  {r['short_name']:<32} {r['instruction']}")
    return 0


def register(sub) -> None:
    t = sub.add_parser("tasks", help="list the LIBERO-Object tasks and the two-object tasks on their scenes")
    t.add_argument("--json", action="store_true")
    t.set_defaults(fn=cmd_tasks)
