"""Where a control step (``LiberoSim.step``) goes: MuJoCo, robosuite's controller, its observables.

    python benchmarks/step_profile.py [--task alphabet_soup] [--steps 100] [--observables]

Profiles ``--steps`` steps with ``cProfile`` and prints the share of the step spent in MuJoCo's
``mj_step`` and ``mj_forward``, in robosuite's OSC controller (Python, around its own
``mj_forward`` and mass-matrix calls) and in robosuite's observables (off by default in
``LiberoSim``; ``--observables`` turns them on to see what they cost). Profiling inflates Python
time; the shares, not the milliseconds, are the point. Nothing here asserts.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

import numpy as np

ROWS = {  # label -> (file suffix, function name) whose cumulative time is counted
    "mj_step": ("~", "<built-in method mujoco._functions.mj_step>"),
    "mj_forward": ("~", "<built-in method mujoco._functions.mj_forward>"),
    "OSC controller (run_controller, incl. its mj_forward)": ("osc.py", "run_controller"),
    "observables (_update_observables)": ("base.py", "_update_observables"),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--observables", action="store_true", help="robosuite's observables on")
    args = ap.parse_args()

    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    sim = simulator(SimConfig(image_size=64, robosuite_observables=args.observables))
    sim.reset(args.task, 0)
    rng = np.random.default_rng(0)
    actions = [np.r_[0.5 * rng.uniform(-1, 1, 6), [-1.0]] for _ in range(args.steps)]
    prof = cProfile.Profile()
    prof.enable()
    for a in actions:
        sim.step(a)
    prof.disable()
    stats = pstats.Stats(prof).stats  # {(file, line, name): (cc, nc, tt, ct, callers)}
    total = sum(ct for (f, _, name), (_, _, _, ct, _) in stats.items() if name == "step" and f.endswith("env.py")
                and "glovla" in f)
    print(f"{args.task}, {args.steps} steps, observables {'on' if args.observables else 'off'}: "
          f"{1e3 * total / args.steps:.1f} ms per step under the profiler")
    for label, (suffix, fn) in ROWS.items():
        ct = sum(v[3] for (f, _, name), v in stats.items() if name == fn and (suffix == "~" or f.endswith(suffix)))
        print(f"  {label:<55} {100 * ct / total:5.1f} %")
    sim.close()


if __name__ == "__main__":
    main()
