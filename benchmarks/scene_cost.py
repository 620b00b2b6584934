"""What a LIBERO-Challenge scene costs against the clean scene, measured side by side.

    python benchmarks/scene_cost.py [--task ketchup] [--scenes illumination-6 clutter-6 hard-06]
                                    [--steps 100] [--image-size 128]

For the clean task and each scene: environment build, reset (incl. placing the added objects and
warm-up), a physics step (step + observe(), no pixels) and a step with both cameras rendered.
Prints each as a ratio to the clean scene. Light, camera and texture changes cost nothing per
step; added objects cost physics (contacts), which is what the ratios show. No assertions on time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def measure(sim, task, scene, steps: int, rng) -> dict:
    t0 = time.perf_counter()
    sim.reset(task, 0, scene=scene)
    build = time.perf_counter() - t0
    resets, no_px, px = [], [], []
    for k in range(3):
        t0 = time.perf_counter()
        sim.reset(task, 1 + k, scene=scene)
        resets.append(time.perf_counter() - t0)
        for i in range(steps):
            a = np.r_[rng.uniform(-0.3, 0.3, 6), -1.0]
            pixels = i % 2 == 1
            t = time.perf_counter()
            sim.step(a)
            sim.observe(pixels=pixels)
            (px if pixels else no_px).append(time.perf_counter() - t)
    n_added = len(sim.scene.added) if sim.scene is not None else 0
    return {"build_s": build, "reset_s": float(np.median(resets)), "step_ms": 1e3 * float(np.median(no_px)),
            "pixel_step_ms": 1e3 * float(np.median(px)), "added": n_added}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="ketchup")
    ap.add_argument("--scenes", nargs="*", default=["illumination-6", "visual-shift-6", "clutter-6", "hard-06"])
    ap.add_argument("--steps", type=int, default=100, help="steps per reset (3 resets per scene)")
    ap.add_argument("--image-size", type=int, default=128)
    args = ap.parse_args()

    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    sim = simulator(SimConfig(image_size=args.image_size))
    rng = np.random.default_rng(0)
    rows = [("clean", measure(sim, args.task, None, args.steps, rng))]
    for s in args.scenes:
        rows.append((s, measure(sim, args.task, s, args.steps, rng)))
    base = rows[0][1]
    print(f"task={args.task} image={args.image_size}px, {3 * args.steps} steps per scene (half with pixels)")
    print(f"{'scene':<16} {'added':>5} {'build s':>8} {'reset s':>8} {'step ms':>8} {'x clean':>8} "
          f"{'px step ms':>10} {'x clean':>8}")
    for name, r in rows:
        print(f"{name:<16} {r['added']:>5} {r['build_s']:>8.2f} {r['reset_s']:>8.3f} {r['step_ms']:>8.2f} "
              f"{r['step_ms'] / base['step_ms']:>8.2f} {r['pixel_step_ms']:>10.2f} "
              f"{r['pixel_step_ms'] / base['pixel_step_ms']:>8.2f}")


if __name__ == "__main__":
    main()
