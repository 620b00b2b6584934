"""Cost of one camera frame: robosuite's 640 x 480 offscreen buffer vs an S x S one, measured side
by side (interleaved blocks), plus what the renderer has to draw.

    python benchmarks/render_cost.py [--image-size 64] [--task alphabet_soup] [--frames 60]

Prints ms per frame for both buffers, their ratio, whether the pixels are identical, and the
triangles of the visible meshes (the software renderer transforms every one of them per frame,
whatever the image size). Measured here (2 cores, 64 px, alphabet soup): 80.4 vs 80.3 ms, identical
pixels, 308,617 triangles - the buffer size does not matter, the meshes do. Nothing here asserts
on time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--frames", type=int, default=60, help="frames per buffer size")
    ap.add_argument("--block", type=int, default=10)
    args = ap.parse_args()

    import mujoco

    from glovla.sim import LiberoSim, SimConfig

    s = args.image_size
    sim = LiberoSim(SimConfig(image_size=s))
    sim.reset(args.task, 0)
    ctx = sim.raw_env.env.sim._render_context_offscreen
    model = sim.raw_env.env.sim.model._model
    cams = (sim.config.agentview_camera, sim.config.wrist_camera)
    times = {"640x480": [], f"{s}x{s}": []}
    frames = {}
    for _ in range(max(1, args.frames // args.block)):
        for label, size in (("640x480", (640, 480)), (f"{s}x{s}", (s, s))):
            ctx.update_offscreen_size(*size)
            t = time.perf_counter()
            for i in range(args.block):
                frames[label] = sim.render(cams[i % 2])
            times[label].append((time.perf_counter() - t) / args.block)
    visible = [bool(ctx.vopt.geomgroup[g]) for g in range(6)]
    faces = sum(int(model.mesh_facenum[model.geom_dataid[i]]) for i in range(model.ngeom)
                if model.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH and visible[model.geom_group[i]]
                and model.geom_rgba[i][3] > 0)
    a, b = (1000 * float(np.median(v)) for v in times.values())
    print(f"task {args.task}, {s} px, {args.frames} frames per buffer (median of blocks)")
    print(f"  640 x 480 buffer : {a:6.1f} ms/frame")
    print(f"  {s} x {s} buffer   : {b:6.1f} ms/frame   ({a / b:.2f}x faster)")
    print(f"  identical pixels : {np.array_equal(*frames.values())} (last frame of each)")
    print(f"  visible mesh triangles: {faces}; MSAA samples {model.vis.quality.offsamples}")


if __name__ == "__main__":
    main()
