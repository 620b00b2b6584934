"""Episodes per hour: GloVLA and FullVLA against the public-example evaluation loop, one run.

    python benchmarks/throughput.py [--task alphabet_soup] [--scenes clean clutter-3]
                                    [--episodes 4] [--policies DIR]

Three ways to run the same episodes (same policies, same init states, same scenes, same query
rate: chunks of H = 10 actions, n_act = 8 executed, re-query):

- ``reference``: FullVLA written the way the public LIBERO examples evaluate (openpi's LIBERO
  client): LIBERO's ``OffScreenRenderEnv`` with robosuite's camera observables on, so robosuite
  renders both cameras inside every ``env.step`` (warm-up included) whether or not the policy
  is queried; images from robosuite's observation dict, rotated 180 degrees; the state in our
  policies' convention. None of our rendering or physics-step work is in it (robosuite's
  renderer, its own simulator, its controller's own ``mj_forward`` and substep control);
- ``fullvla``: our runner, which renders only on the steps where the policy is queried;
- ``glovla``: our hybrid policy (the transport controller needs no pixels at all).

Both of ours use the default (faithful) rendering profile. Before timing, the reference loop's
first frames are checked to equal ours to within the texture cap's tolerance
(``glovla.sim.textures``: 2 levels; the reference loop builds LIBERO's textures as shipped). All
three run in this process (each simulator built before timing), so the ratios compare loops, not
start-up. Then GloVLA runs through ``glovla.evaluation.protocol.evaluate`` in a fresh process per
setting (start-up and scene builds included): 1 worker, 2 workers (the evaluating process and one
spawned one, the default) and 2 spawned workers with the evaluating process only collecting; ``--worker-scenes``
sets how many scenes that plan spans. Prints ratios; asserts nothing about time. Policies default
to the shipped small VLAs.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np


def reference_loop_simulator(size: int):
    """A simulator whose LIBERO ``OffScreenRenderEnv`` has robosuite's camera observables on, so
    every ``env.step`` renders both cameras with robosuite's own renderer (the public examples'
    environment). Init states and LIBERO-Challenge placement go through our scene machinery, the
    same for every loop."""
    from glovla.scenes import resolve
    from glovla.sim import LiberoSim, SimConfig

    class CameraObservablesSim(LiberoSim):
        def _build(self, task, scene=None):
            import libero.libero.envs as envs

            original = envs.OffScreenRenderEnv
            envs.OffScreenRenderEnv = lambda **kw: original(**{**kw, "use_camera_obs": True})
            try:
                super()._build(task, scene)
            finally:
                envs.OffScreenRenderEnv = original

    # robosuite's physics step as it is too: its controller's own mj_forward, its substep control
    return CameraObservablesSim(SimConfig(image_size=size, render_profile="reference", robosuite_observables=True,
                                          duplicate_forward=True, lean_control=False), scenes=resolve)


def check_reference_frames(ref, sim) -> None:
    """robosuite's camera observations, rotated as the examples do, must be our frames (to within
    the texture cap's tolerance)."""
    from glovla import constants as K
    from glovla.sim.textures import CAP_TOLERANCE_LEVELS

    obs = ref.raw_env.env._get_observations(force_update=True)
    ours = sim.observe(pixels=True)
    for key, cam in ((K.IMAGE, "agentview_image"), (K.WRIST_IMAGE, "robot0_eye_in_hand_image")):
        d = np.abs(obs[cam][::-1, ::-1].astype(int) - ours[key].astype(int)).max()
        if d > CAP_TOLERANCE_LEVELS:
            raise SystemExit(f"reference loop's {cam} differs from our {key} by {d} levels: "
                             f"the loops would not be comparable")


def reference_episode(sim, task, init_index: int, policy, scene, n_act: int = 8) -> dict:
    """FullVLA as the public LIBERO examples loop: robosuite renders both cameras on every step
    (inside ``env.step``, whether or not the policy is queried); its images, rotated 180 degrees,
    go to the policy."""
    from glovla import constants as K

    t0 = time.perf_counter()
    sim.reset(task, init_index, scene=scene)  # warm-up steps render too, as in the examples
    env = sim.raw_env
    obs = env.env._get_observations(force_update=True)
    policy.reset()
    queue: list = []
    queries = success = steps = 0
    while steps < sim.task.suite_spec.max_steps:
        if not queue:
            q = {K.IMAGE: np.ascontiguousarray(obs["agentview_image"][::-1, ::-1]),
                 K.WRIST_IMAGE: np.ascontiguousarray(obs["robot0_eye_in_hand_image"][::-1, ::-1]),
                 # the state our policies were trained on (grip-site orientation; robosuite's
                 # robot0_eef_quat is another body's frame): proprioception only, no render
                 K.STATE: sim.observe()[K.STATE],
                 K.PROMPT: sim.task.instruction}
            queue = list(np.asarray(policy.infer(q)["actions"])[:n_act])
            queries += 1
        obs, _, _, _ = env.step(np.clip(queue.pop(0), -1, 1))
        steps += 1
        if env.check_success():
            success = 1
            break
    return {"success": bool(success), "steps": steps, "queries": queries, "renders": 2 * steps,
            "wall_s": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--scenes", nargs="+", default=["clean", "clutter-3"])
    ap.add_argument("--episodes", type=int, default=4, help="init states per scene")
    ap.add_argument("--policies", default=None,
                    help="dir with full/, grasp/, place/ (default: the shipped libero_object set)")
    ap.add_argument("--skip-workers", action="store_true", help="skip the 1-vs-2-worker part")
    ap.add_argument("--skip-loops", action="store_true", help="skip the loop comparison")
    ap.add_argument("--worker-episodes", type=int, default=10, help="init states per scene, worker part")
    ap.add_argument("--worker-scenes", type=int, default=0,
                    help="worker part over the first N LIBERO-Challenge scenes (0: --scenes)")
    args = ap.parse_args()

    from pathlib import Path

    from glovla.evaluation.protocol import plan
    from glovla.mainjob import shipped_policies
    from glovla.policies.vla.checkpoint import read_config
    from glovla.policies.vla.policy import SmallVLAPolicy

    ck = Path(args.policies) if args.policies else shipped_policies("libero_object")
    size = int(read_config(ck / "full")["model"]["image_size"])
    full, grasp, place = (SmallVLAPolicy(ck / r) for r in ("full", "grasp", "place"))
    scenes = [None if s == "clean" else s for s in args.scenes]
    if not args.skip_loops:
        loops(args, scenes, size, ck, full, grasp, place)
    if args.skip_workers:
        return
    if args.worker_scenes:
        from glovla.challenge import scene_ids

        scenes = scene_ids()[:args.worker_scenes]
    jobs = plan([args.task], 1, args.worker_episodes, "glovla", f"ckpt:{ck}", 0, size, scenes=scenes)
    # each setting in a fresh process, timed from its start, as `glovla eval` would be: imports,
    # policy loading and cold asset caches are paid by every setting (in this process the first
    # setting would warm them for the next)
    settings = (("1 worker", 1, True), ("2 workers", 2, True), ("2 spawned workers", 2, False))
    runs = {name: evaluate_in_fresh_process(jobs, w, parent) for name, w, parent in settings}
    one = runs["1 worker"]["wall_s"]
    print(f"GloVLA through evaluate(), {len(jobs)} episodes on {len(scenes)} scenes, each setting a fresh "
          "process (start-up and scene builds included):")
    for name, w, parent in settings:
        who = "the evaluating process alone" if w == 1 else ("it + 1 spawned" if parent else
                                                   "2 spawned, it only collects")
        t = runs[name]["wall_s"]
        print(f"  {name:18s} ({who}): {t:.1f} s, {3600 * len(jobs) / t:.0f} episodes/h, speed-up {one / t:.2f}x")
        for k, wk in enumerate(runs[name]["workers"]):
            print(f"      worker {k}: {wk['episodes']} episodes, {wk['episode_s']:.1f} s in episodes (scene builds "
                  f"included), "
                  f"{wk['other_s']:.1f} s start-up and hand-over, {wk['idle_s']:.1f} s idle at the end")


def worker_split(records: list[dict], t_start: float, t_end: float) -> list[dict]:
    """Per worker process (by ``worker_pid``), where the run's wall time went: its episodes' own
    ``wall_s`` (a reset into a new scene builds it inside the episode), the rest up to its last
    record (start-up: imports, policy loading; results handed over) and the time from its last
    record to the run's end (idle, s)."""
    by_pid: dict = {}
    for r in records:
        by_pid.setdefault(r["worker_pid"], []).append(r)
    out = []
    for recs in sorted(by_pid.values(), key=len, reverse=True):
        busy = sum(r["wall_s"] for r in recs)
        last = max(r["finished_unix_s"] for r in recs)
        out.append({"episodes": len(recs), "episode_s": busy, "other_s": last - t_start - busy,
                    "idle_s": t_end - last})
    return out


def evaluate_in_fresh_process(jobs: list[dict], workers: int, parent_works: bool) -> dict:
    """``evaluate(jobs, workers=..., parent_works=...)`` in a new interpreter (the jobs go through
    a JSON file): its wall seconds from launch to exit and :func:`worker_split` of its records."""
    import json
    import subprocess
    import sys

    with tempfile.TemporaryDirectory() as d:
        plan_file = f"{d}/jobs.json"
        with open(plan_file, "w") as f:
            json.dump(jobs, f)
        code = ("import json, sys; from glovla.evaluation.protocol import evaluate; "
                "evaluate(json.load(open(sys.argv[1])), sys.argv[2], workers=int(sys.argv[3]), "
                "progress=False, parent_works=sys.argv[4] == '1')")
        t0, u0 = time.perf_counter(), time.time()
        subprocess.run([sys.executable, "-c", code, plan_file, f"{d}/out", str(workers),
                        "1" if parent_works else "0"], check=True)
        wall, u1 = time.perf_counter() - t0, time.time()
        with open(f"{d}/out/records.jsonl") as f:
            records = [json.loads(line) for line in f if line.strip()]
    return {"wall_s": wall, "workers": worker_split(records, u0, u1)}


def loops(args, scenes, size, ck, full, grasp, place) -> None:
    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    sim = simulator(SimConfig(image_size=size))  # faithful rendering, the default
    ref = reference_loop_simulator(size)
    rows = {"reference": [], "fullvla": [], "glovla": []}
    for scene in scenes:
        sim.reset(args.task, 0, scene=scene)  # build outside the timings
        ref.reset(args.task, 0, scene=scene)
        check_reference_frames(ref, sim)
        for i in range(args.episodes):
            rows["reference"].append(reference_episode(ref, args.task, i, full, scene))
            for method, pol in (("fullvla", {"full": full}), ("glovla", {"grasp": grasp, "place": place})):
                r = run_episode(sim, args.task, i, pol, EpisodeConfig(method=method), seed=i, scene=scene)
                rows[method].append({"success": r["success"], "steps": r["steps"], "queries": r["policy_queries"],
                                     "renders": r["renders"], "wall_s": r["wall_s"]})
    n = len(scenes) * args.episodes
    print(f"task={args.task} scenes={args.scenes} {args.episodes} init states each ({n} episodes per loop), "
          f"{size}px, policies {ck}")
    print(f"{'loop':<10} {'success':>8} {'steps/ep':>9} {'queries/ep':>11} {'renders/ep':>11} {'s/ep':>7} "
          f"{'episodes/h':>11} {'x reference':>12}")
    ref_rate = None
    for name, rs in rows.items():
        wall = float(np.mean([r["wall_s"] for r in rs]))
        rate = 3600.0 / wall
        ref_rate = ref_rate or rate
        print(f"{name:<10} {100 * np.mean([r['success'] for r in rs]):>7.0f}% "
              f"{np.mean([r['steps'] for r in rs]):>9.1f} {np.mean([r['queries'] for r in rs]):>11.1f} "
              f"{np.mean([r['renders'] for r in rs]):>11.1f} {wall:>7.2f} {rate:>11.0f} {rate / ref_rate:>12.2f}")
    sim.close()
    ref.close()

if __name__ == "__main__":
    main()
