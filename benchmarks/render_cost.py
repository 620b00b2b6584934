"""Cost of one camera frame under each rendering profile, measured side by side in one run.

    python benchmarks/render_cost.py [--image-size 64] [--task alphabet_soup] [--scene clean]
                                     [--steps 60] [--every 3]

One simulator per profile (``reference`` = robosuite's own renderer, ``faithful``, ``fast``,
``lod``; see ``glovla.sim.render``), all driven by the same random arm motion; every ``--every`` steps each
renders both cameras, timed per frame and interleaved so load changes hit all profiles alike.
Prints ms per frame (median over frames) for each profile and camera, the ratio to
``reference``, a physics-only step for scale, how many geoms culling dropped, and how far each
profile's pixels are from the reference's (``faithful``: at most 2 levels, from its texture cap,
``glovla.sim.textures``; its culling alone changes none). Nothing here asserts on time.

An earlier finding this rests on: the buffer size does not matter (robosuite's 640 x 480 buffer
and a 64 x 64 one cost the same per frame, identical pixels); the ~300 k mesh triangles do.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

PROFILES = ("reference", "faithful", "fast", "lod")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--scene", default="clean", help="scene id, e.g. hard-03")
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--every", type=int, default=3, help="render every N steps")
    args = ap.parse_args()

    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    s = args.image_size
    sims = {p: simulator(SimConfig(image_size=s, render_profile=p)) for p in PROFILES}
    for sim in sims.values():
        sim.reset(args.task, 0, scene=args.scene)
    ref = sims["reference"]
    cams = (ref.config.agentview_camera, ref.config.wrist_camera)
    ms = {(p, c): [] for p in PROFILES for c in cams}
    diff = {p: 0 for p in PROFILES}
    changed = {p: [] for p in PROFILES}
    step_ms = []
    rng = np.random.default_rng(0)
    for i in range(args.steps):
        a = np.r_[0.8 * rng.uniform(-1, 1, 6), [1.0 if i > args.steps // 2 else -1.0]]
        for sim in sims.values():
            t = time.perf_counter()
            sim.step(a)
            step_ms.append(1e3 * (time.perf_counter() - t))
        if i % args.every:
            continue
        order = list(PROFILES) if (i // args.every) % 2 == 0 else list(reversed(PROFILES))
        for c in cams:
            frames = {}
            for p in order:
                t = time.perf_counter()
                frames[p] = sims[p].render(c)
                ms[(p, c)].append(1e3 * (time.perf_counter() - t))
            for p in PROFILES:
                d = np.abs(frames[p].astype(int) - frames["reference"])
                diff[p] = max(diff[p], int(d.max()))
                changed[p].append(float((d.max(-1) > 0).mean()))
    print(f"task {args.task}, scene {args.scene}, {s} px, {len(ms[(PROFILES[0], cams[0])])} frames "
          f"per camera and profile (median ms per frame)")
    print(f"  physics-only step: {np.median(step_ms):6.1f} ms")
    print(f"  {'profile':<10} {'agentview':>10} {'wrist':>8} {'both':>8} {'vs ref':>7} "
          f"{'max px diff':>12} {'px changed':>11}")
    both_ref = sum(np.median(ms[("reference", c)]) for c in cams)
    for p in PROFILES:
        a, w = (float(np.median(ms[(p, c)])) for c in cams)
        print(f"  {p:<10} {a:>10.1f} {w:>8.1f} {a + w:>8.1f} {both_ref / (a + w):>6.2f}x "
              f"{diff[p]:>12d} {100 * np.mean(changed[p]):>10.1f}%")
    r = sims["faithful"].renderer
    print(f"  culling dropped {r.culled_geoms} of {r.culled_geoms + r.drawn_geoms} geoms "
          f"({100 * r.culled_geoms / max(1, r.culled_geoms + r.drawn_geoms):.0f} %) over both cameras")
    print(f"  one faithful frame = {np.median(ms[('faithful', cams[0])]) / np.median(step_ms):.1f}x "
          f"a physics-only step (agent view)")
    for sim in sims.values():
        sim.close()


if __name__ == "__main__":
    main()
