"""Where the challenge episodes are lost: scenes whose visual shift retextures the floor and walls
(severity >= 3, the level table's ``retexture``) against all others, per method and difficulty.

    python docs/results/libero_challenge/retexture_split.py DIR [DIR ...]

DIR: an evaluation directory (``records.jsonl``); the last record of each episode counts, errors
as failures. An analysis of evaluation records only (no training choice reads it).
"""

import sys
from collections import Counter

from glovla.evaluation.protocol import RecordStore
from glovla.scenes import spec_of


def retextured(scene: str) -> bool:
    p = spec_of(scene).get("visual_shift")
    return p is not None and bool(p.params["retexture"])


def main(*dirs: str) -> int:
    n, ok = Counter(), Counter()
    for d in dirs:
        for r in RecordStore(d).latest().values():
            if r.get("suite") != "libero_challenge":
                continue
            key = (r["method"], r["policy_id"], spec_of(r["scene"]).difficulty,
                   "retextured" if retextured(r["scene"]) else "not retextured")
            for k in (key, key[:2] + ("all", key[3])):
                n[k] += 1
                ok[k] += bool(r["success"]) and not r.get("error")
    print(f"{'method':<8} {'difficulty':<10} {'scenes':<15} {'episodes':>8} {'success':>8}  policy")
    for k in sorted(n, key=lambda k: (k[1], k[0], ["all", "easy", "medium", "hard"].index(k[2]), k[3])):
        print(f"{k[0]:<8} {k[2]:<10} {k[3]:<15} {n[k]:>8} {100 * ok[k] / n[k]:>7.1f}%  {k[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
