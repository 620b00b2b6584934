"""A GloVLA episode's grasp, seen at 160 px: agentview over wrist every 9 steps, and the actions.

    python docs/results/libero_challenge/variants/randomized/grasp_look.py CKPT_DIR \
        [--task cream_cheese] [--init 1] [--out look.png]

CKPT_DIR holds ``grasp/`` and ``place/`` (e.g. the variant's ``OUT/ckpt``). Prints the outcome,
the mode exits and, per shot, the step, the action and the finger positions (m; both near 0 =
closed on nothing), then writes the shots side by side. Used to see why cream cheese fails:
its grasp closes the fingers fully above the flat box and lifts an empty hand.
"""

import argparse

import numpy as np
from PIL import Image


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ckpt")
    ap.add_argument("--task", default="cream_cheese")
    ap.add_argument("--init", type=int, default=1)
    ap.add_argument("--out", default="grasp_look.png")
    args = ap.parse_args()

    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.policies.factory import make_policies
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    size = 160
    with simulator(SimConfig(image_size=64)) as sim:
        pol = make_policies("glovla", f"grasp=ckpt:{args.ckpt}/grasp,place=ckpt:{args.ckpt}/place", sim, seed=0)
        shots = []
        real_step = sim.step

        def step(a):  # a shot before the step, every 9 steps through the grasp
            if sim.t in range(16, 125, 9):
                views = [sim.render_depth_segmentation(c, size)["rgb"]
                         for c in (sim.config.agentview_camera, sim.config.wrist_camera)]
                shots.append((sim.t, np.concatenate(views, 0), np.round(a, 2), sim.observe()["gripper_qpos"]))
            return real_step(a)

        sim.step = step
        r = run_episode(sim, args.task, args.init, pol, EpisodeConfig(method="glovla"), seed=0)
    print(r["success"], r["exits"])
    for t, _, a, g in shots:
        print(t, a.tolist(), np.round(g, 5).tolist())
    sheet = Image.new("RGB", (size * len(shots), 2 * size))
    for k, (_, img, *_rest) in enumerate(shots):
        sheet.paste(Image.fromarray(img), (k * size, 0))
    sheet.save(args.out)
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
