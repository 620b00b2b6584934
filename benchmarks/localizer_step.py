"""The learned localizer's training step on one vs two torch threads, side by side in one run.

    python benchmarks/localizer_step.py [--steps 10] [--batch 32] [--width 16] [--size 128]

Random 128 px frames, the default network (11 classes) and the default recipe's augmentation
without its geometric part (``glovla.localization.train.augment_recipe``); per step: the
augmentation, then the forward, backward and Adam step. The first two steps of each setting
are left out (warm-up).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--width", type=int, default=16)
    ap.add_argument("--size", type=int, default=128)
    args = ap.parse_args()

    import torch

    from glovla.localization.learned import build_model
    from glovla.localization.train import LocalizerTrainConfig, augment_recipe
    from glovla.policies.vla.augment import augment, to_tensor_images

    frames = (np.random.default_rng(0).random((200, args.size, args.size, 3)) * 255).astype(np.uint8)
    recipe = augment_recipe(LocalizerTrainConfig().augment)
    rows = {}
    for threads in (1, 2):
        torch.set_num_threads(threads)
        torch.manual_seed(0)
        model = build_model(11, args.width)
        opt = torch.optim.Adam(model.parameters(), lr=1e-3)
        aug_s = step_s = 0.0
        for s in range(args.steps + 2):
            idx = np.random.default_rng(s).integers(0, len(frames), args.batch)
            t0 = time.perf_counter()
            x = augment(to_tensor_images(frames[idx]), torch.Generator().manual_seed(s), recipe)
            t1 = time.perf_counter()
            logits, heights = model(x)
            loss = logits.mean() + heights.mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            t2 = time.perf_counter()
            if s >= 2:
                aug_s += t1 - t0
                step_s += t2 - t1
        rows[threads] = (aug_s / args.steps, step_s / args.steps)
    print("threads | augment s | forward+backward+Adam s | step s")
    for threads, (a, b) in rows.items():
        print(f"{threads:7} | {a:9.3f} | {b:23.3f} | {a + b:6.3f}")
    print(f"2 threads / 1 thread: {sum(rows[2]) / sum(rows[1]):.2f}x the step time")


if __name__ == "__main__":
    main()
