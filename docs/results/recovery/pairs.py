"""GloVLA records of the same episodes, paired: what recovery (or another machine) changed.

    python docs/results/recovery/pairs.py NEW OLD

NEW, OLD: records.jsonl or .jsonl.gz files. Episodes are paired by (scene, task, init state);
prints the successes of each, the episodes NEW recovers and loses, NEW's retries by check, and,
over the pairs in which NEW made no retry (so recovery changed nothing), the largest difference of
the first handoff's end-effector position and the outcomes that differ anyway (rounding across
machines or revisions).
"""

from __future__ import annotations

import collections
import gzip
import json
import sys

import numpy as np


def load(path: str) -> dict[tuple, dict]:
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        rows = [json.loads(line) for line in f if line.strip()]
    return {(r["scene"], r["task"], int(r["init_index"])): r for r in rows if r["method"] == "glovla"}


def main(new_path: str, old_path: str) -> None:
    new, old = load(new_path), load(old_path)
    keys = sorted(set(new) & set(old), key=str)
    won = [k for k in keys if new[k]["success"] and not old[k]["success"]]
    lost = [k for k in keys if old[k]["success"] and not new[k]["success"]]
    print(f"{len(keys)} episodes paired: OLD {sum(old[k]['success'] for k in keys)} successes, "
          f"NEW {sum(new[k]['success'] for k in keys)}; NEW recovers {len(won)}, loses {len(lost)}")
    checks = collections.Counter(x["check"] for k in keys for x in new[k].get("retries") or [])
    print("NEW's retries by check:", dict(checks))
    for k in lost:
        print("  lost", k, [(x["t"], x["check"]) for x in new[k].get("retries") or []])
    plain = [k for k in keys if not new[k].get("retries")]
    if plain:
        d = max(float(np.abs(np.subtract(new[k]["handoffs"][0]["p_ee"], old[k]["handoffs"][0]["p_ee"])).max())
                for k in plain if new[k]["handoffs"] and old[k]["handoffs"])
        flips = sum(new[k]["success"] != old[k]["success"] for k in plain)
        print(f"{len(plain)} pairs without a retry in NEW: first handoff p_ee differs by at most {d:.2g} m; "
              f"{flips} outcomes differ")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
