"""Cost of the augmentation recipes per training batch (both cameras), one torch thread.

    python benchmarks/augment_cost.py [--batch 64] [--size 64] [--batches 20]

Prints ms per batch for ``plain``, ``robust`` and ``robust_bg`` side by side (random uint8 images
and, for ``robust_bg``, random background masks; the cost does not depend on their content).
Nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--batches", type=int, default=20)
    args = ap.parse_args()

    import torch

    from glovla.policies.vla.augment import PRESETS, augment_batch

    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    imgs = rng.integers(0, 255, (args.batch, args.size, args.size, 3), dtype=np.uint8)
    masks = tuple(rng.random((args.batch, args.size, args.size)) < 0.5 for _ in range(2))
    cost = {}
    for name in ("plain", "robust", "robust_bg"):
        t = time.perf_counter()
        for i in range(args.batches):
            augment_batch(imgs, imgs, np.random.default_rng(i), PRESETS[name], masks=masks)
        cost[name] = 1000 * (time.perf_counter() - t) / args.batches
    print(f"batch {args.batch} x 2 cameras at {args.size} px, 1 thread, {args.batches} batches each")
    for name, ms in cost.items():
        print(f"  {name:<9}: {ms:6.1f} ms / batch")
    print(f"  robust - plain: {cost['robust'] - cost['plain']:.1f} ms / batch; "
          f"robust_bg - robust: {cost['robust_bg'] - cost['robust']:.1f} ms / batch")


if __name__ == "__main__":
    main()
