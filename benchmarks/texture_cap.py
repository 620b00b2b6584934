"""How far a texture-capped build's frames are from the uncapped build's, and what it saves.

    python benchmarks/texture_cap.py [--caps 2048 1024] [--image-size 64] [--tasks alphabet_soup cream_cheese milk]

For each cap, one simulator built with 2D textures shrunk to that size (``glovla.sim.textures``)
beside one built as LIBERO ships them (the ``reference`` profile); both render the same states
(init states 0-1 of each task: the first frame, and again after 40 steps of one fixed action),
both cameras. Prints per camera the largest and mean absolute difference (0-255 levels) and the
share of pixels that differ at all and by more than 8, then the model's texture bytes and each
process's resident memory after the last build. Nothing here asserts; the simulator tests check
the shipped cap's bound.
"""

from __future__ import annotations

import argparse

import numpy as np

ACTION = np.array([0.3, 0.0, -0.6, 0.0, 0.0, 0.0, -1.0])


def frames(sim, tasks) -> np.ndarray:
    out = []
    for task in tasks:
        for init in (0, 1):
            sim.reset(task, init)
            for _ in range(2):
                o = sim.observe(pixels=True)
                out.append(np.stack([o["image"], o["wrist_image"]]))
                for _ in range(40):
                    sim.step(ACTION)
    return np.stack(out).astype(np.int16)  # (N, 2 cameras, S, S, 3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--caps", type=int, nargs="+", default=[2048, 1024])
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--tasks", nargs="+", default=["alphabet_soup", "cream_cheese", "milk"])
    args = ap.parse_args()

    from glovla.parallel import rss_mb
    from glovla.scenes import simulator
    from glovla.sim import SimConfig
    from glovla.sim.render import PIXEL_CLASS, PROFILES, RenderProfile

    def tex_mb(sim) -> float:
        return sim.raw_env.env.sim.model._model.tex_data.nbytes / 2**20

    with simulator(SimConfig(image_size=args.image_size, render_profile="reference")) as ref:
        base = frames(ref, args.tasks)
        print(f"uncapped (reference): textures {tex_mb(ref):.0f} MiB; this process {rss_mb():.0f} MiB resident")
    print(f"{len(base)} frames per camera, {args.image_size} px, tasks {' '.join(args.tasks)}")
    print(f"{'cap px':>7} {'camera':<10} {'max':>4} {'mean':>6} {'px changed':>11} {'by > 8':>8} {'textures MiB':>13}")
    for cap in args.caps:
        name = f"cap{cap}"
        PROFILES[name] = RenderProfile(cull=False, msaa=True, max_texture_px=cap)
        PIXEL_CLASS[name] = name
        with simulator(SimConfig(image_size=args.image_size, render_profile=name)) as sim:
            d = np.abs(frames(sim, args.tasks) - base)
            mb = tex_mb(sim)
        for c, cam in enumerate(("agentview", "wrist")):
            dc = d[:, c].max(axis=-1)
            print(f"{cap:>7} {cam:<10} {int(dc.max()):>4} {d[:, c].mean():>6.3f} {100 * (dc > 0).mean():>10.2f}% "
                  f"{100 * (dc > 8).mean():>7.2f}% {mb:>13.0f}")


if __name__ == "__main__":
    main()
