"""Where a frame's cost goes: the visual triangles per top-level body, and a 64 px frame of each
camera with and without the meshes of more than ``--min-faces`` faces (hidden by moving their
geoms to a group the renderer skips, then back).

    python docs/results/rendering/lod/heavy_meshes.py [--task alphabet_soup] [--min-faces 5000] [--frames 20]

Prints the triangle counts and ms per frame (mean over ``--frames``); nothing is asserted.
"""

import argparse
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--min-faces", type=int, default=5000)
    ap.add_argument("--frames", type=int, default=20)
    args = ap.parse_args()

    import mujoco

    from glovla.sim import LiberoSim, SimConfig

    sim = LiberoSim(SimConfig(image_size=64))
    sim.reset(args.task, 0)
    m = sim.raw_env.env.sim.model._model
    visual = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and m.geom_group[g] == 1]
    faces = {g: int(m.mesh_facenum[m.geom_dataid[g]]) for g in visual}
    per_body: dict[str, int] = {}
    for g, n in faces.items():
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.body_rootid[m.geom_bodyid[g]]))
        per_body[body] = per_body.get(body, 0) + n
    heavy = [g for g, n in faces.items() if n > args.min_faces]
    print(f"{args.task}: {sum(faces.values())} visual mesh faces in {len(visual)} geoms; "
          f"{len(heavy)} meshes over {args.min_faces} faces hold {sum(faces[g] for g in heavy)}")
    for body, n in sorted(per_body.items(), key=lambda kv: -kv[1]):
        print(f"  {body:<28} {n:>7}")

    def ms_per_frame(cam: str) -> float:
        sim.render(cam)
        t = time.perf_counter()
        for _ in range(args.frames):
            sim.render(cam)
        return 1000 * (time.perf_counter() - t) / args.frames

    cams = (sim.config.agentview_camera, sim.config.wrist_camera)
    full = {c: ms_per_frame(c) for c in cams}
    groups = m.geom_group[heavy].copy()
    m.geom_group[heavy] = 3  # not drawn (robosuite shows groups 1 and 2)
    light = {c: ms_per_frame(c) for c in cams}
    m.geom_group[heavy] = groups
    for c in cams:
        print(f"{c:<20} all meshes {full[c]:6.1f} ms   without the {len(heavy)} heavy ones {light[c]:6.1f} ms")
    sim.close()


if __name__ == "__main__":
    main()
