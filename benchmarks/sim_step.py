"""Per-step cost of the LIBERO wrapper with and without pixels, measured side by side.

    python benchmarks/sim_step.py [--steps 200] [--image-size 128] [--task alphabet_soup]

Interleaves blocks of physics-only steps (step + observe()) and pixel steps
(step + observe(pixels=True), i.e. two camera renders) in one run and prints both costs and their
ratio. Nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=200, help="steps per mode")
    ap.add_argument("--image-size", type=int, default=128)
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--block", type=int, default=20, help="steps per interleaved block")
    args = ap.parse_args()

    from glovla.sim import LiberoSim, SimConfig

    sim = LiberoSim(SimConfig(image_size=args.image_size))
    t0 = time.perf_counter()
    sim.reset(args.task, 0)
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.reset(args.task, 1)
    reset_s = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    times = {False: [], True: []}
    done = {False: 0, True: 0}
    while min(done.values()) < args.steps:
        for pixels in (False, True):
            for _ in range(args.block):
                a = np.r_[rng.uniform(-0.3, 0.3, 6), -1.0]
                t = time.perf_counter()
                sim.step(a)
                sim.observe(pixels=pixels)
                times[pixels].append(time.perf_counter() - t)
                done[pixels] += 1
            if sim.t > 200:
                sim.reset(args.task, int(rng.integers(50)))
    no_px = 1e3 * float(np.median(times[False]))
    px = 1e3 * float(np.median(times[True]))
    print(f"task={args.task} image={args.image_size}px steps/mode={args.steps}")
    print(f"env build + first reset: {build_s:.2f} s; later reset (same task): {reset_s:.3f} s")
    print(f"step + observe()            : {no_px:7.2f} ms (median)")
    print(f"step + observe(pixels=True) : {px:7.2f} ms (median; 2 cameras)")
    print(f"ratio pixels / no pixels    : {px / no_px:7.2f} x")


if __name__ == "__main__":
    main()
