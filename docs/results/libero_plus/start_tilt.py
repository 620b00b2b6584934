"""How far the gripper's approach axis tilts from straight down at the start of an episode:
LIBERO's official init states (all 10 tasks x 50, after warm-up) and LIBERO-Plus's robot-init poses.

    PYTHONPATH=src MUJOCO_GL=egl .venv/bin/python docs/results/libero_plus/start_tilt.py
"""

import numpy as np

from glovla import constants as K
from glovla.geometry import Rotation
from glovla.scenes import simulator
from glovla.sim import TASKS


def tilt_deg(obs) -> float:
    r = Rotation.from_xyzw(obs[K.EEF_QUAT]).matrix()
    return float(np.degrees(np.arccos(np.clip(-r[2, 2], -1.0, 1.0))))


def main() -> None:
    sim = simulator()
    official = [tilt_deg(sim.reset(t, i)) for t in TASKS for i in range(50)]
    print(f"official starts (500): largest tilt {max(official):.2f} deg")
    base = "pick_up_the_cream_cheese_and_place_it_in_the_basket_view_0_0_100_0_0_initstate_"
    for n in (22, 122, 222, 312, 412):  # 0.1, 0.2, 0.3, 0.4, 0.5 rad from the default pose
        print(f"robot-init pose {n}: tilt {tilt_deg(sim.reset('cream_cheese', 0, scene=base + str(n))):.1f} deg")


if __name__ == "__main__":
    main()
