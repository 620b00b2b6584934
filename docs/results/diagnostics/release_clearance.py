"""How high above the basket rim the expert releases each object, measured in its place clips.

    python docs/results/diagnostics/release_clearance.py CLIPS_DIR [--rim 0.141]

CLIPS_DIR holds ``grasp_clips.hdf5`` and ``place_clips.hdf5`` (``glovla extract``'s output). At
the first open command of each place clip: the object's bottom (its center's z minus its half
height, which is its resting center's z in the grasp clips: objects rest on the floor at z 0)
minus the basket rim (the basket's collision-box top, world z, m). Prints mean and std per task
and over all clips; ``glovla.control.handoff.RELEASE_ABOVE_RIM_M`` is that overall mean.
"""

import argparse
from collections import defaultdict
from pathlib import Path

import h5py
import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("clips")
    ap.add_argument("--rim", type=float, default=0.141, help="basket rim height, world z, m")
    args = ap.parse_args()
    rest = defaultdict(list)
    with h5py.File(Path(args.clips) / "grasp_clips.hdf5", "r") as f:
        for g in f["data"].values():
            rest[g.attrs["task"]].append(float(g["obs/object_center"][0, 2]))
    above = defaultdict(list)
    with h5py.File(Path(args.clips) / "place_clips.hdf5", "r") as f:
        for g in f["data"].values():
            task = g.attrs["task"]
            opens = np.where(g["actions"][:, 6] < 0)[0]
            if not len(opens):
                continue
            bottom = float(g["obs/object_center"][opens[0], 2]) - float(np.median(rest[task]))
            above[task].append(bottom - args.rim)
    for task, v in sorted(above.items()):
        print(f"{task:<18} {len(v):>4} clips  {100 * np.mean(v):5.1f} +- {100 * np.std(v):.1f} cm")
    every = np.concatenate([np.asarray(v) for v in above.values()])
    print(f"{'all':<18} {len(every):>4} clips  {100 * every.mean():5.1f} +- {100 * every.std():.1f} cm")


if __name__ == "__main__":
    main()
