"""Two GloVLA runs of the same episodes under different place heights or localizers: the z_p
each chose at the transport handoff, and where the basket was then.

    PYTHONPATH=src python docs/results/localization/learned/release_pairs.py A B [TASK]

Prints the z_p differences A - B over the episodes both ran (cm: median, 5th / 95th percentile,
largest magnitude), the episodes whose outcome differs, and for TASK (default ketchup) the range
of the basket's true y at the transport handoff in each run (m).
"""

import gzip
import json
import sys

import numpy as np


def _read(path: str) -> dict:
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        return {(r["task"], r["init_index"]): r for r in map(json.loads, f)}  # the latest record of an episode


def _transport(r: dict) -> dict | None:
    return next((h for h in r["handoffs"] if h["mode"] == "trans"), None)


def main(a_path: str, b_path: str, task: str = "ketchup") -> None:
    a, b = _read(a_path), _read(b_path)
    both = sorted(set(a) & set(b))
    zp = [(_transport(a[k]) or {}).get("z_p") for k in both], [(_transport(b[k]) or {}).get("z_p") for k in both]
    d = [100 * (x - y) for x, y in zip(*zp) if x is not None and y is not None]  # a fixed z_p is not recorded
    print(f"{len(both)} episodes in both")
    if d:
        print(f"z_p A - B over {len(d)} transports: median {np.median(d):.2f} cm, 5th {np.percentile(d, 5):.2f}, "
              f"95th {np.percentile(d, 95):.2f}, largest |.| {np.abs(d).max():.2f}")
    for k in both:
        if a[k]["success"] != b[k]["success"]:
            print(f"  outcome differs: {k[0]} init {k[1]}: A {a[k]['success']}, B {b[k]['success']}")
    for name, runs in (("A", a), ("B", b)):
        ys = [h["true_center"][1] for k, r in runs.items() if k[0] == task
              and (h := _transport(r)) and "true_center" in h]
        if ys:
            print(f"{task} basket true y at the transport handoff, {name}: {min(ys):.3f} .. {max(ys):.3f} m")


if __name__ == "__main__":
    main(*sys.argv[1:4])
