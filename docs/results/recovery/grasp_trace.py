"""How a GloVLA grasp ends, from the finger readings: the numbers behind grasp_check=closed.

    python docs/results/recovery/grasp_trace.py TASK:SCENE [TASK:SCENE ...]   # from the repository root
    python docs/results/recovery/grasp_trace.py --demos FILE.hdf5 [FILE ...]

The first form reruns init state 0 of LIBERO-Challenge episodes with the shipped policies, no
recovery, the seed of the main sweep's record (docs/results/libero_challenge/records/robust/), and
prints every 4th grasp step from the handoff: step, aperture max_k |G_t,k| (mm), the object's rise
(cm) and the commanded gripper (+1 close). The second prints, per demo, the smallest aperture while
the object is held 5 cm above its resting height (mm): how wide a real hold reads.
"""

from __future__ import annotations

import gzip
import json
import sys

import numpy as np

RECORDS = "docs/results/libero_challenge/records/robust/challenge.jsonl.gz"
POLICY = "ckpt:src/glovla/assets/policies/libero_object"


def trace(pairs: list[str]) -> None:
    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.gripper import aperture
    from glovla.policies.factory import make_policies
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    with gzip.open(RECORDS, "rt") as f:
        seeds = {(r["task"], r["scene"]): r["seed"] for r in map(json.loads, f)
                 if r["method"] == "glovla" and r["init_index"] == 0}
    with simulator(SimConfig(image_size=64)) as sim:
        real_step = sim.step
        for pair in pairs:
            task, scene = pair.split(":")
            rows = []

            def step(a, rows=rows):
                o = sim.observe()
                rows.append((sim.t, float(aperture(o["gripper_qpos"])), float(o["object_center"][2]), float(a[6])))
                return real_step(a)

            sim.step = step
            r = run_episode(sim, task, 0, make_policies("glovla", POLICY, sim, seed=0), EpisodeConfig(method="glovla"),
                            seed=seeds[(task, scene)], scene=scene)
            sim.step = real_step
            t_g = r["exits"][0]["t"]
            grasp = [x for x in rows if x[0] >= t_g][:110]
            print(f"{task} {scene}: success {r['success']}, exits {r['exits'][:3]}")
            print("  t:aperture mm/rise cm/gripper " + " ".join(
                f"{t}:{ap * 1000:.1f}/{(z - grasp[0][2]) * 100:.1f}/{c:+.0f}" for t, ap, z, c in grasp[::4]))


def holds(paths: list[str]) -> None:
    import h5py

    for path in paths:
        with h5py.File(path, "r") as h:
            for name, demo in h["data"].items():
                g = np.abs(demo["obs/gripper_states"][:]).max(axis=1)
                z = demo["obs/object_center"][:, 2]
                held = z > z[0] + 0.05
                print(f"{path} {name}: smallest aperture while held {1000 * g[held].min():.1f} mm"
                      if held.any() else f"{path} {name}: never held 5 cm up")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    if sys.argv[1] == "--demos":
        holds(sys.argv[2:])
    else:
        trace(sys.argv[1:])
