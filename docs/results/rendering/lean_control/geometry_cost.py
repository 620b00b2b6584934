"""What the clearance planner's and handoffs' boxes cost per step, next to a physics step.

    python docs/results/rendering/lean_control/geometry_cost.py > geometry_cost.txt

Times ``glovla.evaluation.episode.geometry`` (200 calls) and ``LiberoSim.step`` (20 no-op steps)
on clean alphabet soup and on hard-03. Nothing asserts.
"""

import time

from glovla.evaluation.episode import geometry
from glovla.scenes import simulator
from glovla.sim import SimConfig

s = simulator(SimConfig(image_size=64))
for scene in (None, "hard-03"):
    s.reset("alphabet_soup", 0, scene=scene)
    t0 = time.perf_counter()
    for _ in range(200):
        geometry(s, s.target, s.task.basket_name)
    t1 = time.perf_counter()
    for _ in range(20):
        s.step([0, 0, 0, 0, 0, 0, -1])
    t2 = time.perf_counter()
    print(f"{scene or 'clean'}: boxes {1e3 * (t1 - t0) / 200:.2f} ms, physics step {1e3 * (t2 - t1) / 20:.2f} ms, "
          f"{len(s.body_boxes())} bodies")
