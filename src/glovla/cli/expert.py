"""``glovla expert eval``: the privileged scripted expert's success over official init states."""

from __future__ import annotations

import sys
import time

from glovla.cli.common import add_run_flags, run_config
from glovla.cli.flags import print_json


def cmd_expert_eval(args) -> int:
    from tqdm import tqdm

    from glovla.expert.rollout import episode_seed, expert_eval_job, summarize
    from glovla.parallel import run_jobs

    run = run_config(args)
    tasks = run.task_list()
    n_init = tasks[0].suite_spec.num_init_states
    if not (1 <= run.episodes <= n_init):
        raise ValueError(f"--episodes must be in [1, {n_init}] (official init states per task), got {run.episodes}")
    jobs = [
        {"task": t.short_name, "init_index": i, "seed": episode_seed(run.seed, t.index, i)}
        for t in tasks
        for i in range(run.episodes)
    ]
    t0 = time.perf_counter()
    results = []
    for r in tqdm(run_jobs(expert_eval_job, jobs, workers=run.workers), total=len(jobs), desc="expert eval",
                  unit="ep", disable=args.json or not sys.stderr.isatty()):
        results.append(r)
    table = summarize(results)
    table = {t.short_name: table[t.short_name] for t in tasks}
    failures = sorted((r["task"], r["init_index"]) for r in results if not r["success"])
    mean = sum(v["success_rate"] for v in table.values()) / len(table)
    if args.json:
        print_json({"episodes_per_task": run.episodes, "seed": run.seed, "tasks": table,
                    "mean_success_rate": mean, "failures": failures, "wall_s": round(time.perf_counter() - t0, 1)})
        return 0
    print(f"{'task':<18} {'success':>9} {'rate':>7} {'steps':>6}")
    for k, v in table.items():
        print(f"{k:<18} {v['successes']:>4}/{v['episodes']:<4} {100 * v['success_rate']:>6.1f}% "
              f"{v['mean_steps']:>6.0f}")
    print(f"{'mean':<18} {'':>9} {100 * mean:>6.1f}%   ({time.perf_counter() - t0:.0f} s)")
    if failures:
        print("failures (task, init):", failures)
    return 0


def register(sub) -> None:
    ex = sub.add_parser("expert", help="the scripted expert").add_subparsers(dest="expert_cmd", required=True)
    ee = ex.add_parser("eval", help="per-task success of the scripted expert over official init states")
    add_run_flags(ee, only=("tasks", "episodes", "workers", "seed"), defaults={"episodes": 50})
    ee.add_argument("--json", action="store_true")
    ee.set_defaults(fn=cmd_expert_eval)
