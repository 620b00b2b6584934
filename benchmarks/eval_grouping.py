"""Scene builds in a parallel evaluation: jobs dealt one by one vs grouped by (task, scene).

    python benchmarks/eval_grouping.py [--tasks butter milk] [--scenes clutter-1 illumination-2] [--episodes 2]

Runs the same plan (both methods, privileged policies: oracle for GloVLA, expert for FullVLA, so
no learned policy is involved) twice with 2 workers into fresh directories - first with the jobs
dealt out one by one (each worker ends up building most scenes), then grouped so that one worker
runs all episodes of a (task, scene) - and prints the wall times, their ratio and whether the
records agree. Nothing here asserts on time. Measured here (defaults, while a 2-worker demo job
shared the 2 cores): one by one 215.6 s, grouped 196.1 s (1.10x), same outcomes and steps.
"""

from __future__ import annotations

import argparse
import tempfile
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["butter", "milk"])
    ap.add_argument("--scenes", nargs="+", default=["clutter-1", "illumination-2"])
    ap.add_argument("--episodes", type=int, default=2, help="init states per (task, scene)")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()

    from glovla.evaluation.protocol import evaluate, plan

    jobs = []
    for method, spec in (("glovla", "oracle"), ("fullvla", "expert")):
        jobs += plan(args.tasks, 1, args.episodes, method, spec, 0, 64, scenes=args.scenes)
    times, outcomes = {}, {}
    for label, max_batch in (("one by one", 1), ("grouped", 20)):
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            recs = evaluate(jobs, d, workers=args.workers, progress=False, max_batch=max_batch)
            times[label] = time.perf_counter() - t
            outcomes[label] = sorted((r["method"], r["task"], r["scene"], r["init_index"], r["success"], r["steps"])
                                     for r in recs)
    n = len(jobs)
    print(f"{n} episodes ({len(args.tasks)} tasks x {len(args.scenes)} scenes x {args.episodes} init states "
          "x 2 methods), "
          f"{args.workers} workers")
    for label, t in times.items():
        print(f"  {label:<10}: {t:6.1f} s  ({3600 * n / t:.0f} episodes/h)")
    print(f"  grouped is {times['one by one'] / times['grouped']:.2f}x faster; "
          f"same outcomes and steps: {outcomes['one by one'] == outcomes['grouped']}")


if __name__ == "__main__":
    main()
