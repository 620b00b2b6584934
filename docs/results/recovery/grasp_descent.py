"""Where a grasp's descent stops, and what the hand touches: the numbers behind "grasp: no lift".

    python docs/results/recovery/grasp_descent.py TASK INIT [INIT ...] [--policy SPEC] [--expert] [--every 4]

Reruns clean LIBERO-Object episodes (the evaluation's seed for init state INIT, run 0) and prints,
every ``--every`` steps from the grasp handoff (for ``--expert``, from step 10), the grip site's
offset from the target's center (cm), the aperture max_k |G_t,k| (mm), the target's rise (cm),
the commanded translation and gripper, and the robot geoms touching objects other than the target
and the basket (``hand`` for the gripper's palm collision geom). ``--policy``: GloVLA's local
policies (default: the shipped set); ``--expert``: the scripted expert drives the whole episode,
as it does when it records demos.
"""

from __future__ import annotations

import argparse

import numpy as np

POLICY = "ckpt:src/glovla/assets/policies/libero_object"


def touching(sim, target: str) -> list[str]:
    """``robot geom -> object`` for each current contact of the robot with a non-target object."""
    import mujoco

    inner = sim.raw_env.env
    m, d = inner.sim.model._model, inner.sim.data._data
    robot = sim.robot_root()
    roots = sim.contact_roots()
    out = set()
    for i, (r1, r2) in enumerate(roots):
        if robot not in (r1, r2) or r1 == r2:
            continue
        ours, theirs = (d.contact.geom1[i], d.contact.geom2[i]) if r1 == robot else (d.contact.geom2[i],
                                                                                       d.contact.geom1[i])
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.body_rootid[m.geom_bodyid[theirs]])) or "?"
        if body.startswith(target) or "basket" in body or "floor" in body or "table" in body:
            continue
        geom = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(ours)) or str(int(ours))
        out.add(f"{geom.replace('gripper0_', '').replace('_collision', '')}->{body.replace('_main', '')}")
    return sorted(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("task")
    ap.add_argument("inits", nargs="+", type=int)
    ap.add_argument("--policy", default=POLICY)
    ap.add_argument("--expert", action="store_true")
    ap.add_argument("--every", type=int, default=4)
    ap.add_argument("--steps", type=int, default=60, help="steps shown after the start")
    args = ap.parse_args()

    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.expert.rollout import episode_seed
    from glovla.gripper import aperture
    from glovla.policies.factory import make_policies
    from glovla.scenes import simulator
    from glovla.sim import SimConfig
    from glovla.sim.tasks import get_task

    method, spec = ("fullvla", "expert") if args.expert else ("glovla", args.policy)
    task = get_task(args.task)
    with simulator(SimConfig(image_size=64)) as sim:
        real_step = sim.step
        for init in args.inits:
            rows = []

            def step(a, rows=rows):
                out = real_step(a)
                o = sim.observe()
                rows.append((sim.t, float(aperture(o["gripper_qpos"])), np.array(o["object_center"]),
                             np.array(o["eef_pos"]), np.array(a, dtype=float), touching(sim, sim.target)))
                return out

            sim.step = step
            try:
                r = run_episode(sim, task.short_name, init, make_policies(method, spec, sim, seed=0),
                                EpisodeConfig(method=method), seed=episode_seed(0, task.index, init))
            finally:
                sim.step = real_step
            t0 = r["exits"][0]["t"] if r["exits"] else 10
            shown = [x for x in rows if x[0] >= t0][: args.steps + 1]
            print(f"{task.short_name} init {init} ({'expert' if args.expert else spec}): success {r['success']}, "
                  f"exits {[(e['mode'], e['guard'], e['t']) for e in r['exits'][:3]]}")
            z0 = shown[0][2][2]
            for t, ap_m, c, ee, a, hits in shown[:: args.every]:
                d = (ee - c) * 100
                print(f"  t{t:4d}  grip-center [{d[0]:5.1f} {d[1]:5.1f} {d[2]:5.1f}] cm  "
                      f"aperture {ap_m * 1e3:5.1f} mm  rise {(c[2] - z0) * 100:5.1f} cm  "
                      f"a [{a[0]:+.2f} {a[1]:+.2f} {a[2]:+.2f} | {a[6]:+.0f}]  "
                      f"{' '.join(hits)}")


if __name__ == "__main__":
    main()
