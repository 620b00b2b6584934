"""Physics step with and without the OSC controller's duplicate mj_forward, side by side.

    python benchmarks/forward_once.py [--steps 300] [--task alphabet_soup] [--block 20]

Two simulators, one with ``SimConfig(duplicate_forward=True)`` (robosuite as it is: mj_forward
twice per physics substep) and one with the default (the controller's second call skipped),
step the same random actions in interleaved blocks (no pixels). Prints ms per control step of
each and the ratio, and checks that the states stayed equal. Nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=300, help="control steps per simulator")
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--block", type=int, default=20, help="steps per interleaved block")
    args = ap.parse_args()

    from glovla.sim import LiberoSim, SimConfig

    sims = {"robosuite (forward twice)": LiberoSim(SimConfig(image_size=64, duplicate_forward=True)),
            "glovla default (once)": LiberoSim(SimConfig(image_size=64))}
    for s in sims.values():
        s.reset(args.task, 0)
    rng = np.random.default_rng(0)
    times = {k: 0.0 for k in sims}
    done = 0
    while done < args.steps:
        n = min(args.block, args.steps - done)
        actions = [np.r_[0.5 * rng.uniform(-1, 1, 6), [rng.choice([-1.0, 1.0])]] for _ in range(n)]
        for name, s in sims.items():
            t0 = time.perf_counter()
            for a in actions:
                s.step(a)
            times[name] += time.perf_counter() - t0
        done += n
        if sims["glovla default (once)"].t >= 250:  # stay inside an episode's length
            for s in sims.values():
                s.reset(args.task, 0)
    states = [s.get_state() for s in sims.values()]
    for name, t in times.items():
        print(f"{name:<28} {1e3 * t / args.steps:7.2f} ms per control step")
    a, b = times.values()
    print(f"ratio (twice / once): {a / b:.2f}x; states equal: {bool(np.array_equal(*states))}")


if __name__ == "__main__":
    main()
