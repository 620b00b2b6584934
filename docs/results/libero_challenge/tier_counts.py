"""Successes per task, tier and method in a sweep's challenge-stage records (init states 0-4),
the pooled medium and hard tiers over the tasks whose medium and hard scenes are complete, the
tasks complete over all 50 scenes (per task, pooled, easy tier by perturbation type), policy
queries per episode, and with ``--task T`` that task's medium and hard episodes by perturbation
type (a scene counts under each type it combines).

    python docs/results/libero_challenge/tier_counts.py OUT/robust/challenge [--task butter]

(The report's Table II averages over whatever is recorded; this says which tasks are complete.)
"""

import argparse
from collections import defaultdict

from glovla.challenge import get_scene
from glovla.evaluation.protocol import RecordStore

TIERS = ("medium", "hard", "easy")
METHODS = ("fullvla", "glovla")
COMPLETE = 50  # 10 scenes x 5 init states per tier and method


def tier(scene: str | None) -> str:
    return scene.split("-")[0] if scene and scene.startswith(("medium", "hard")) else "easy"


def _add(counts, key, success: bool) -> None:
    counts[key][0] += bool(success)
    counts[key][1] += 1


def _pct(c) -> str:
    return f"{100 * c[0] / max(c[1], 1):.1f} % ({c[0]}/{c[1]})"


def main(path: str, task: str | None = None) -> None:
    counts = defaultdict(lambda: [0, 0])
    records = [r for r in RecordStore(path).latest().values()
               if r["init_index"] <= 4 and not r.get("error") and r["scene"]]
    for r in records:
        _add(counts, (r["task"], tier(r["scene"]), r["method"]), r["success"])
    tasks = sorted({k[0] for k in counts})
    print(f"{'task':<18}" + "".join(f"{t + ' F':>12}{t + ' G':>12}" for t in TIERS))
    for t in tasks:
        cells = (f"{counts[(t, ti, m)][0]}/{counts[(t, ti, m)][1]}" for ti in TIERS for m in METHODS)
        print(f"{t:<18}" + "".join(f"{c:>12}" for c in cells))
    done = [t for t in tasks if all(counts[(t, ti, m)][1] == COMPLETE for ti in ("medium", "hard") for m in METHODS)]
    print(f"medium and hard complete for {len(done)} tasks: {', '.join(done)}")
    for ti in ("medium", "hard"):
        row = []
        for m in METHODS:
            s = sum(counts[(t, ti, m)][0] for t in done)
            n = sum(counts[(t, ti, m)][1] for t in done)
            row.append(f"{m} {100 * s / max(n, 1):.1f} % ({s}/{n})")
        print(f"  {ti:<6} " + "   ".join(row))
    full = [t for t in done if all(counts[(t, "easy", m)][1] == 3 * COMPLETE for m in METHODS)]
    print(f"all 50 scenes x 5 init states complete for {len(full)} tasks: {', '.join(full)}")
    whole, easy = defaultdict(lambda: [0, 0]), defaultdict(lambda: [0, 0])
    for r in records:
        if r["task"] in full:
            _add(whole, (r["task"], r["method"]), r["success"])
            _add(whole, ("pooled", r["method"]), r["success"])
            if tier(r["scene"]) == "easy":
                _add(easy, (r["scene"].rsplit("-", 1)[0], r["method"]), r["success"])
    for t in [*full, "pooled"] if full else []:
        print(f"  {t:<18} " + "   ".join(f"{m} {_pct(whole[(t, m)])}" for m in METHODS))
    for ty in sorted({k[0] for k in easy}):
        print(f"  easy {ty:<13} " + "   ".join(f"{m} {_pct(easy[(ty, m)])}" for m in METHODS))
    queries = defaultdict(list)
    for r in records:
        queries[r["method"]].append(r["policy_queries"])
    print("policy queries per episode: " + ", ".join(f"{m} {sum(q) / len(q):.1f}" for m, q in sorted(queries.items())))
    if task:
        by = defaultdict(lambda: [0, 0])
        for r in records:
            if r["task"] == task and tier(r["scene"]) != "easy":
                for ty in {p.type for p in get_scene(r["scene"]).perturbations}:
                    _add(by, (ty, r["method"]), r["success"])
        print(f"{task}, medium and hard scenes by perturbation type:")
        for ty in sorted({k[0] for k in by}):
            print(f"  {ty:<13} " + "   ".join(f"{m} {_pct(by[(ty, m)])}" for m in METHODS))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("records", help="a challenge-stage records directory")
    ap.add_argument("--task", help="also this task's medium and hard episodes by perturbation type")
    a = ap.parse_args()
    main(a.records, a.task)
