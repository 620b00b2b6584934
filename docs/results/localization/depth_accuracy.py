"""The depth localizer's error on clean LIBERO-Object, init state 0 of every task (one frame each).

    PYTHONPATH=src MUJOCO_GL=egl .venv/bin/python docs/results/localization/depth_accuracy.py
"""

import numpy as np

from glovla import constants as K
from glovla.localization import make_localizer
from glovla.scenes import simulator
from glovla.sim import TASKS


def main() -> None:
    sim = simulator()
    loc = make_localizer("depth")
    errs = {"target": [], "basket": []}
    for task in TASKS:
        obs = sim.reset(task, 0)
        loc.reset(sim, 0)
        est = loc.localize(obs, sim)
        e_o = float(np.linalg.norm(est.object_center - obs[K.OBJECT_CENTER]))
        e_b = float(np.linalg.norm(est.basket_center - obs[K.BASKET_CENTER]))
        errs["target"].append(e_o)
        errs["basket"].append(e_b)
        print(f"{task.short_name:<18} target {100 * e_o:.1f} cm  basket {100 * e_b:.1f} cm")
    for k, v in errs.items():
        print(f"{k}: {100 * min(v):.1f}-{100 * max(v):.1f} cm, median {100 * np.median(v):.1f} cm")


if __name__ == "__main__":
    main()
