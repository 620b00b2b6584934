"""A render loop to profile from outside: both cameras of one scene, nothing else.

    MUJOCO_GL=egl .venv/bin/python docs/results/rendering/frame_perf.py [--frames 80] [--size 64] &
    perf record -F 999 -g -p $(cat /tmp/frame_perf.pid) -o /tmp/frame.perf -- sleep 14
    perf report -i /tmp/frame.perf --no-children --sort dso -g none

It builds alphabet soup's clean scene, renders a few warm-up frames, writes its pid to
/tmp/frame_perf.pid, waits 3 s (attach the profiler then) and renders ``--frames`` observations
with pixels (agentview + wrist, the faithful profile), printing ms per observation.
"""

from __future__ import annotations

import argparse
import os
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=80)
    ap.add_argument("--size", type=int, default=64)
    args = ap.parse_args()

    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    sim = simulator(SimConfig(image_size=args.size))
    sim.reset("alphabet_soup", 0)
    for _ in range(5):
        sim.observe(pixels=True)
    with open("/tmp/frame_perf.pid", "w") as f:
        f.write(str(os.getpid()))
    time.sleep(3)
    t = time.perf_counter()
    for _ in range(args.frames):
        sim.observe(pixels=True)
    print(f"{1000 * (time.perf_counter() - t) / args.frames:.1f} ms per observe(pixels=True), {args.size} px")


if __name__ == "__main__":
    main()
