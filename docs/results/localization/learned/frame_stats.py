"""Share of the localizer's training frames that show the task's target lifted (> 5 cm above its
height at the episode's start).

    PYTHONPATH=src python docs/results/localization/learned/frame_stats.py OUT/libero_object/frames
"""

import glob
import sys

import numpy as np

from glovla.sim import get_task


def main(frames_dir: str) -> None:
    n = lifted = 0
    for path in sorted(glob.glob(f"{frames_dir}/*.npz")):
        with np.load(path, allow_pickle=False) as z:
            classes = [str(c) for c in z["classes"]]
            c = classes.index(get_task(int(z["task"][0])).short_name)
            height = z["center"][:, c, 2]
            lifted += int((height > np.median(height[z["t"] == 0]) + 0.05).sum())
            n += len(height)
    print(f"{lifted} of {n} frames ({100 * lifted / max(1, n):.0f} %) show the target lifted by more than 5 cm")


if __name__ == "__main__":
    main(sys.argv[1])
