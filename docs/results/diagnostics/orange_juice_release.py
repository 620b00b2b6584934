"""Why GloVLA's orange-juice place fails on clean: the carton stays on an open fingertip.

    python docs/results/diagnostics/orange_juice_release.py [--policy SPEC] [--inits 0 3 4 7 8]

For each init state, runs a GloVLA episode with the shipped policies and prints, at steps 100 and
140 (the place policy opened the gripper at ~78), the carton's and the basket's bounding boxes (m)
and every contact of the carton; then runs the same episode with the place policy replaced, from
its first open command on, by a straight retreat upward (open gripper) and prints the outcome.
"""

import argparse

import numpy as np
from contacts import print_contacts


class RetreatAfterRelease:
    """The wrapped place policy until its first open command, then straight up with open fingers."""

    def __init__(self, inner):
        self.inner, self.opened = inner, False

    def reset(self):
        self.inner.reset()
        self.opened = False

    def infer(self, obs):
        if self.opened:
            return {"actions": np.tile([0, 0, 1.0, 0, 0, 0, -1.0], (8, 1))}
        a = np.array(self.inner.infer(obs)["actions"])
        opens = np.where(a[:, 6] < 0)[0]
        if len(opens):
            self.opened = True
            a = a[: opens[0] + 1]
        return {"actions": a}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", default="ckpt:src/glovla/assets/policies/libero_object")
    ap.add_argument("--inits", type=int, nargs="+", default=[0, 3, 4, 7, 8])
    args = ap.parse_args()

    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.policies.factory import make_policies
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    with simulator(SimConfig(image_size=64)) as sim:
        real = sim.step

        def step(a):
            if sim.t in (100, 140):
                lo, hi = sim.object_bounds()
                blo, bhi = sim.basket_bounds()
                print(f"  t {sim.t}: carton {np.round(lo, 3)} .. {np.round(hi, 3)}, basket top z {bhi[2]:.3f}")
                print_contacts(sim, lambda names: any("orange_juice" in n for n in names))
            return real(a)

        for init in args.inits:
            pol = make_policies("glovla", args.policy, sim, seed=0)
            sim.step = step
            r = run_episode(sim, "orange_juice", init, pol, EpisodeConfig(method="glovla"), seed=0)
            sim.step = real
            print(f"init {init}: success {r['success']}, exits {[(e['mode'], e['guard'], e['t']) for e in r['exits']]}")
            pol["place"] = RetreatAfterRelease(pol["place"])
            r = run_episode(sim, "orange_juice", init, pol, EpisodeConfig(method="glovla"), seed=0)
            print(f"init {init} with a straight retreat after the release: success {r['success']}, {r['steps']} steps")


if __name__ == "__main__":
    main()
