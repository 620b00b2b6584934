"""Physics-only control step under three settings of the simulator, side by side in one run.

    python benchmarks/control_step.py [--steps 300] [--task alphabet_soup] [--scene clean] [--block 20]

Three simulators step the same random actions (gripper toggling every 15 steps) in interleaved
blocks, no pixels:
- ``robosuite``: robosuite as it is (``SimConfig(duplicate_forward=True, lean_control=False)``:
  its OSC controller's own ``mj_forward`` each substep, its control stack on every substep);
- ``forward once``: the controller's duplicate ``mj_forward`` skipped (``lean_control=False``);
- ``default``: that and :mod:`glovla.sim.lean_control` on the 24 non-policy substeps.
Prints ms per control step and the ratios, and whether the three stayed bit-identical (states
and actuator controls after every block). Nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=300, help="control steps per simulator")
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--scene", default="clean", help="a scene id (e.g. hard-03) or clean")
    ap.add_argument("--block", type=int, default=20, help="steps per interleaved block")
    args = ap.parse_args()

    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    configs = {"robosuite": SimConfig(image_size=64, duplicate_forward=True, lean_control=False),
               "forward once": SimConfig(image_size=64, lean_control=False),
               "default (lean)": SimConfig(image_size=64)}
    sims = {name: simulator(cfg) for name, cfg in configs.items()}
    scene = None if args.scene == "clean" else args.scene

    def reset(init):
        for s in sims.values():
            s.reset(args.task, init, scene=scene)

    reset(0)
    print(f"lean control: {sims['default (lean)'].lean_control_off or 'on'}")
    rng = np.random.default_rng(0)
    times = dict.fromkeys(sims, 0.0)
    identical, done, init = True, 0, 0
    while done < args.steps:
        n = min(args.block, args.steps - done)
        actions = [np.r_[0.5 * rng.uniform(-1, 1, 6), [1.0 if ((done + i) // 15) % 2 else -1.0]] for i in range(n)]
        for name, s in sims.items():
            t0 = time.perf_counter()
            for a in actions:
                s.step(a)
            times[name] += time.perf_counter() - t0
        done += n
        states = [s.get_state() for s in sims.values()]
        ctrls = [s.raw_env.env.sim.data.ctrl.copy() for s in sims.values()]
        identical &= all(np.array_equal(states[0], x) for x in states[1:])
        identical &= all(np.array_equal(ctrls[0], x) for x in ctrls[1:])
        if sims["default (lean)"].t >= 250:  # stay inside an episode's length
            init += 1
            reset(init)
    ms = {name: 1e3 * t / args.steps for name, t in times.items()}
    for name, v in ms.items():
        print(f"{name:<16} {v:7.2f} ms per control step   {ms['robosuite'] / v:5.2f}x robosuite")
    print(f"default vs forward once: {ms['forward once'] / ms['default (lean)']:.2f}x; "
          f"states and controls bit-identical: {identical}")


if __name__ == "__main__":
    main()
