"""Renders and wall time per episode, GloVLA vs FullVLA, measured side by side in one run.

    python benchmarks/episode_cost.py [--tasks alphabet_soup milk] [--episodes 3] [--image-size 128]

Both methods use privileged stand-in policies that return one action per query (H = 1) and are
given the camera frames a learned policy would read (``reads_pixels=True``), so the
learned part is queried on every step it controls: GloVLA's local policies only in grasp and
place (the transport controller needs no pixels), FullVLA's policy on every step. The printed
ratios isolate what the runner saves by rendering only when a learned policy is queried. With a
real chunked VLA (n_act = 8) both render counts fall by about 8x; their ratio stays.
"""

from __future__ import annotations

import argparse

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["alphabet_soup", "milk"])
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--image-size", type=int, default=128)
    args = ap.parse_args()

    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.expert import ScriptedExpert
    from glovla.policies.oracle import OracleLocalPolicy
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    sim = simulator(SimConfig(image_size=args.image_size))
    rows = {"glovla": [], "fullvla": []}
    for task in args.tasks:
        sim.reset(task, 0)  # build once, outside the timings
        for i in range(args.episodes):
            for method in ("glovla", "fullvla"):  # interleaved, same init state
                if method == "glovla":
                    pol = {"grasp": OracleLocalPolicy(sim, "grasp", seed=i, reads_pixels=True),
                           "place": OracleLocalPolicy(sim, "place", seed=i, reads_pixels=True)}
                else:
                    pol = {"full": ScriptedExpert(sim, seed=i, reads_pixels=True)}
                rows[method].append(run_episode(sim, task, i, pol, EpisodeConfig(method=method)))
    print(f"{len(args.tasks)} tasks x {args.episodes} init states, {args.image_size}px, H = 1 stand-in policies")
    print(f"{'method':<8} {'success':>8} {'steps':>7} {'queries':>8} {'renders':>8} {'wall s':>8}")
    stats = {}
    for m, rs in rows.items():
        stats[m] = {k: float(np.mean([r[k] for r in rs])) for k in ("steps", "policy_queries", "renders", "wall_s")}
        succ = np.mean([r["success"] for r in rs])
        s = stats[m]
        print(f"{m:<8} {100 * succ:>7.0f}% {s['steps']:>7.1f} {s['policy_queries']:>8.1f} "
              f"{s['renders']:>8.1f} {s['wall_s']:>8.2f}")
    g, f = stats["glovla"], stats["fullvla"]
    print(f"ratio FullVLA / GloVLA: renders {f['renders'] / max(g['renders'], 1):.2f}x, "
          f"queries {f['policy_queries'] / max(g['policy_queries'], 1):.2f}x, "
          f"wall time {f['wall_s'] / g['wall_s']:.2f}x")


if __name__ == "__main__":
    main()
