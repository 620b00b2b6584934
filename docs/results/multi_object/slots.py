"""GloVLA with the privileged oracle local policies on the ten two-object tasks, init states 0-1,
for one layout of the basket's place points (the expert and GloVLA's place handoffs share it).

    python docs/results/multi_object/slots.py AXIS SPACING     # e.g. y 0.08 (the default), x 0.08

Prints the successes of 20 episodes. A design check with privileged policies (no learned policy,
no LIBERO-Challenge scene): it chose ``glovla.constants.BASKET_SLOT_SPACING_M``.
"""

import sys

import numpy as np

import glovla.evaluation.episode as episode
import glovla.expert.scripted as scripted
from glovla.evaluation.episode import EpisodeConfig, run_episode
from glovla.policies.oracle import OracleLocalPolicy
from glovla.scenes import simulator
from glovla.sim.tasks import PAIR_TASKS


def main(axis: str, spacing: float) -> None:
    def slots(n, _spacing):  # glovla.geometry.basket_slots, along the axis asked for
        off = (np.arange(n) - (n - 1) / 2.0) * spacing
        zero = np.zeros(n)
        return np.stack([off, zero] if axis == "x" else [zero, off], axis=1)

    scripted.basket_slots = episode.basket_slots = slots
    sim = simulator()
    ok = 0
    for task in PAIR_TASKS:
        for i in (0, 1):
            policies = {p: OracleLocalPolicy(sim, p, seed=i) for p in ("grasp", "place")}
            r = run_episode(sim, task.short_name, i, policies, EpisodeConfig(method="glovla"), seed=i)
            ok += bool(r["success"])
            print(task.short_name, i, r["success"], r["steps"], flush=True)
    print(f"{axis} {spacing}: {ok} / 20")


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]))
