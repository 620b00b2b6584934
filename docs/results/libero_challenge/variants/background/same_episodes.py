"""Do two sets of records hold the same episodes, step for step? (A rebuilt policy set is the
evaluated one only if its episodes repeat exactly: the simulator and our policies are deterministic.)

    python docs/results/libero_challenge/variants/background/same_episodes.py NEW OLD

NEW, OLD: records.jsonl or .jsonl.gz files. Episodes are paired by (suite, scene, task, init state,
method); for each pair the outcome fields below are compared. Prints the pairs that differ and a
summary line; exits 1 if any differs or none pairs.
"""

from __future__ import annotations

import gzip
import json
import sys

FIELDS = ("success", "steps", "exits", "policy_queries", "steps_per_mode", "retries", "handoffs", "contacts")


def load(path: str) -> dict[tuple, dict]:
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        rows = [json.loads(line) for line in f if line.strip()]
    return {(r["suite"], r.get("scene"), r["task"], int(r["init_index"]), r["method"]): r for r in rows}


def main(new_path: str, old_path: str) -> int:
    new, old = load(new_path), load(old_path)
    keys = sorted(set(new) & set(old), key=str)
    differ = []
    for k in keys:
        bad = [f for f in FIELDS if new[k].get(f) != old[k].get(f)]
        if bad:
            differ.append((k, bad))
            print(f"differs {k}: " + ", ".join(f"{f} {old[k].get(f)!r} -> {new[k].get(f)!r}" for f in bad))
    print(f"{len(keys)} episodes paired, {len(keys) - len(differ)} identical in {', '.join(FIELDS)}")
    return 1 if differ or not keys else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
