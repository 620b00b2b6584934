"""Ad hoc trace: the learned localizer's object estimate against the truth at each of its estimates
(every 8 steps) in one GloVLA episode (oracle local policies, ketchup, init state 40).

    MUJOCO_GL=egl PYTHONPATH=src python docs/results/localization/learned/lift_trace.py [--no-depth-check]

``--no-depth-check``: the height head alone (the localizer as first evaluated, before
``learned.depth_checked``).
"""

import sys

import numpy as np

from glovla.evaluation.episode import EpisodeConfig, run_episode
from glovla.localization import learned
from glovla.policies.factory import make_policies
from glovla.scenes import simulator
from glovla.sim import SimConfig


def main() -> None:
    sim = simulator(SimConfig(image_size=64))
    localize = learned.LearnedLocalizer.localize
    if "--no-depth-check" in sys.argv:
        learned.depth_checked = lambda center, *rest: center

    def traced(self, obs, sim_):
        est = localize(self, obs, sim_)
        c = sim_.object_center()
        print(f"t={sim_.t:3d}  estimated z {est.object_center[2]:.3f} m  true z {c[2]:.3f} m  "
              f"xy error {100 * np.linalg.norm(est.object_center[:2] - c[:2]):.1f} cm")
        return est

    learned.LearnedLocalizer.localize = traced
    rec = run_episode(sim, "ketchup", 40, make_policies("glovla", "oracle", sim, seed=0),
                      EpisodeConfig(localizer="learned"))
    print("success", rec["success"], "exits", rec["exits"])


if __name__ == "__main__":
    main()
