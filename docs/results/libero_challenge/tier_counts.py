"""Successes per task, tier and method in a sweep's challenge-stage records (init states 0-4),
and the pooled medium and hard tiers over the tasks whose medium and hard scenes are complete.

    python docs/results/libero_challenge/tier_counts.py OUT/robust/challenge

(The report's Table II averages over whatever is recorded; this says which tasks are complete.)
"""

import sys
from collections import defaultdict

from glovla.evaluation.protocol import RecordStore

TIERS = ("medium", "hard", "easy")
METHODS = ("fullvla", "glovla")
COMPLETE = 50  # 10 scenes x 5 init states per tier and method


def tier(scene: str | None) -> str:
    return scene.split("-")[0] if scene and scene.startswith(("medium", "hard")) else "easy"


def main(path: str) -> None:
    counts = defaultdict(lambda: [0, 0])
    for r in RecordStore(path).latest().values():
        if r["init_index"] <= 4 and not r.get("error"):
            c = counts[(r["task"], tier(r["scene"]), r["method"])]
            c[0] += bool(r["success"])
            c[1] += 1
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


if __name__ == "__main__":
    main(sys.argv[1])
