"""Two evaluations of the same clean episodes side by side, per method: successes, how many
outcomes differ, and wall time per episode.

    python docs/results/rendering/lod/pair.py DIR_A DIR_B NAME_A NAME_B
"""

import sys

from glovla.evaluation.protocol import RecordStore


def by_episode(d: str) -> dict:
    return {(r["method"], r["task"], r["init_index"], r["run"]): r for r in RecordStore(d).latest().values()}


def main(dir_a: str, dir_b: str, name_a: str, name_b: str) -> int:
    a, b = by_episode(dir_a), by_episode(dir_b)
    both = set(a) & set(b)
    for m in ("fullvla", "glovla"):
        ks = [k for k in both if k[0] == m]
        if not ks:
            continue
        ok_a = sum(bool(a[k]["success"]) for k in ks)
        ok_b = sum(bool(b[k]["success"]) for k in ks)
        flips = sum(bool(a[k]["success"]) != bool(b[k]["success"]) for k in ks)
        wall_a = sum(a[k]["wall_s"] for k in ks) / len(ks)
        wall_b = sum(b[k]["wall_s"] for k in ks) / len(ks)
        print(f"{m} {len(ks)} {name_a} {ok_a}  {name_b} {ok_b}  outcomes differing {flips}  "
              f"wall s/ep {wall_a:.2f} vs {wall_b:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:5]))
