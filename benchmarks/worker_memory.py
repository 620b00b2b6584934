"""Resident memory of one simulator process across scene builds (what an evaluation worker holds).

    python benchmarks/worker_memory.py [--scenes N] [--image-size 64] [--render-profile faithful]
                                       [--asset-cache-mb MIB] [--keep-texture-pixels] [--keep-last-xml]
                                       [--no-fit-render-buffers]

Imports torch first (an evaluation worker holds a policy: ~190 MiB), then builds a sequence of
(task, scene) pairs the way a worker meets them (clean, easy, hard scenes of several tasks, then
clean again), renders both cameras once in each, and prints the process's
resident memory after each build and how many MuJoCo simulators are still alive (1 = every old
one was freed). Nothing here asserts; the simulator tests check that old simulators are freed.
"""

from __future__ import annotations

import argparse
import gc
import weakref

PAIRS = [("alphabet_soup", None), ("alphabet_soup", "visual-shift-3"), ("alphabet_soup", "hard-03"),
         ("butter", None), ("butter", "visual-shift-3"), ("butter", "hard-03"), ("tomato_sauce", None),
         ("tomato_sauce", "hard-03"), ("milk", "hard-05"), ("ketchup", "hard-07"), ("alphabet_soup", None)]


def _model_sizes(sim) -> None:
    import mujoco

    m = sim.raw_env.env.sim.model._model
    meshes = m.mesh_vert.nbytes + m.mesh_normal.nbytes + m.mesh_face.nbytes + m.mesh_texcoord.nbytes
    print(f"  first model: {mujoco.mj_sizeModel(m) / 2**20:.0f} MiB, of which textures "
          f"{m.tex_data.nbytes / 2**20:.0f} MiB (largest {int(max(m.tex_width))} px) and meshes "
          f"{meshes / 2**20:.0f} MiB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", type=int, default=len(PAIRS), help=f"builds (up to {len(PAIRS)})")
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--render-profile", default="faithful",
                    help="reference = textures as LIBERO ships them; the others cap them (glovla.sim.textures)")
    ap.add_argument("--asset-cache-mb", type=int, default=None,
                    help="MuJoCo's asset cache capacity (SimConfig.asset_cache_mb; default: SimConfig's, "
                         "glovla.constants.SIM_ASSET_CACHE_MB; -1: MuJoCo's own 500 MiB)")
    ap.add_argument("--keep-texture-pixels", action="store_true",
                    help="keep the model's copy of its texture pixels (SimConfig.release_texture_pixels=False)")
    ap.add_argument("--keep-last-xml", action="store_true",
                    help="keep MuJoCo's spec of the last compiled XML (SimConfig.keep_last_xml=True)")
    ap.add_argument("--no-fit-render-buffers", action="store_true",
                    help="LIBERO's 640 x 480 framebuffer and 4096 px shadow map (SimConfig.fit_render_buffers=False)")
    args = ap.parse_args()

    import time

    import torch  # noqa: F401 - resident like a worker's policy

    from glovla.parallel import rss_mb
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    cache = {} if args.asset_cache_mb is None else {"asset_cache_mb": None if args.asset_cache_mb < 0
                                                    else args.asset_cache_mb}
    config = SimConfig(image_size=args.image_size, render_profile=args.render_profile, **cache,
                       release_texture_pixels=not args.keep_texture_pixels, keep_last_xml=args.keep_last_xml,
                       fit_render_buffers=not args.no_fit_render_buffers)
    print(f"start (torch imported): {rss_mb():.0f} MiB resident; render profile {args.render_profile}; "
          f"asset cache {'MuJoCo default' if config.asset_cache_mb is None else f'{config.asset_cache_mb} MiB'}; "
          f"texture pixels {'kept' if args.keep_texture_pixels else 'released once uploaded'}; last XML spec "
          f"{'kept' if args.keep_last_xml else 'freed after each build'}; render buffers "
          f"{'as LIBERO makes them' if args.no_fit_render_buffers else 'fitted'}")
    sim = simulator(config)
    alive = []
    peak = 0.0
    import mujoco

    builds = []
    for task, scene in PAIRS[:args.scenes]:
        t0 = time.perf_counter()
        sim.reset(task, 0, scene=scene)
        sim.observe(pixels=True)
        builds.append(time.perf_counter() - t0)
        if len(alive) == 0:
            _model_sizes(sim)
        alive.append(weakref.ref(sim.raw_env.env.sim))
        gc.collect()
        rss = rss_mb()
        peak = max(peak, rss)
        print(f"  {task:<14} {scene or 'clean':<15} {rss:7.0f} MiB   simulators alive: "
              f"{sum(r() is not None for r in alive)}   build {builds[-1]:.1f} s   MuJoCo asset cache "
              f"{mujoco.mj_getCacheSize(mujoco.mj_getCache()) / 2**20:.0f} MiB   texture pixels released "
              f"{sim.renderer.released_bytes / 2**20:.0f} MiB")
    later = builds[1:] or builds
    print(f"peak {peak:.0f} MiB; builds: first {builds[0]:.1f} s, later {sum(later) / len(later):.2f} s on average")
    sim.close()


if __name__ == "__main__":
    main()
