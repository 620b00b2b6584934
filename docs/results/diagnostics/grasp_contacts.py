"""Where a GloVLA grasp stops, and what the gripper touches on the way down.

    python docs/results/diagnostics/grasp_contacts.py [--task cream_cheese] [--init 1] [--policy SPEC]

Runs the first 45 steps of a GloVLA episode (fixed handoff) and prints, at steps 20-42, the end
effector and the target's center (m, world) and every contact of a gripper body. With the shipped
policies, cream cheese at init state 1: the hand stops ~2.4 cm above the box center and
``gripper0_right_gripper`` touches ``tomato_sauce_1_main``.
"""

import argparse

import numpy as np
from contacts import print_contacts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="cream_cheese")
    ap.add_argument("--init", type=int, default=1)
    ap.add_argument("--policy", default="ckpt:src/glovla/assets/policies/libero_object")
    args = ap.parse_args()

    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.policies.factory import make_policies
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    with simulator(SimConfig(image_size=64)) as sim:
        pol = make_policies("glovla", args.policy, sim, seed=0)
        real = sim.step

        def step(a):
            if sim.t in range(20, 43, 2):
                o = sim.observe()
                rel = np.asarray(o["eef_pos"]) - np.asarray(o["object_center"])
                print(f"t {sim.t}: eef - center {np.round(rel, 4)}, fingers {np.round(o['gripper_qpos'], 4)}")
                print_contacts(sim, lambda names: any("gripper" in n or "finger" in n for n in names))
            return real(a)

        sim.step = step
        run_episode(sim, args.task, args.init, pol, EpisodeConfig(method="glovla", max_steps=45), seed=0)


if __name__ == "__main__":
    main()
