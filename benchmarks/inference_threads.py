"""A policy query's time on one vs two torch threads, with the other core idle and busy, side by side.

    python benchmarks/inference_threads.py [--queries 40] [--gap-ms 70] [--policy DIR] [--records FILE ...]

Each query is followed by ``--gap-ms`` of single-threaded work in this process (the physics and
frames between two queries of an episode). "Busy" starts one process that spins on the other core,
as a second evaluation worker does. The shipped small VLA's batch-1 forward is timed through
``SmallVLAPolicy.infer`` with the process left at the given thread count (``raw``) and through
its scoped single thread (``glovla.extras.inference_threads``, what ``infer`` does); the outputs
of one and two threads are compared bit for bit. ``--records`` (``records.jsonl`` or ``.jsonl.gz``
files of an evaluation) also prints what their queries cost: s inside ``infer`` per query, and
that time's share of the episodes' wall time.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np


def _spin(stop) -> None:
    while not stop.is_set():
        pass


def _obs(rng) -> dict:
    return {"image": rng.integers(0, 255, (64, 64, 3), dtype=np.uint8),
            "wrist_image": rng.integers(0, 255, (64, 64, 3), dtype=np.uint8),
            "state": rng.normal(size=8) * 0.1, "prompt": "pick up the milk and place it in the basket"}


def _records_cost(paths) -> None:
    import gzip
    import json

    queries = policy_s = wall_s = episodes = 0
    for path in paths:
        with (gzip.open(path, "rt") if str(path).endswith(".gz") else open(path)) as f:
            for line in f:
                r = json.loads(line)
                if r.get("policy_queries"):
                    episodes += 1
                    queries += r["policy_queries"]
                    policy_s += r["policy_time_s"]
                    wall_s += r["wall_s"]
    print(f"records: {episodes} episodes, {1e3 * policy_s / max(queries, 1):.1f} ms inside infer per query, "
          f"{100 * policy_s / max(wall_s, 1e-9):.1f} % of their wall time")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--queries", type=int, default=40)
    ap.add_argument("--gap-ms", type=float, default=70.0)
    ap.add_argument("--policy", default="src/glovla/assets/policies/libero_object/full")
    ap.add_argument("--records", nargs="*", default=[], help="evaluation records to read the query cost from")
    args = ap.parse_args()
    if args.records:
        _records_cost(args.records)

    import torch

    import glovla.policies.vla.policy as vla
    from glovla.policies.vla.policy import SmallVLAPolicy

    policy = SmallVLAPolicy(args.policy)
    scoped_infer = SmallVLAPolicy.infer

    def forward(obs):  # the network alone, at the process's thread count
        with torch.inference_mode():
            return policy.model(policy._img(obs["image"]), policy._img(obs["wrist_image"]),
                                torch.from_numpy(policy.normalizer.state(
                                    vla.state_features(obs["state"], policy.model.cfg.state_features)))[None],
                                torch.tensor([vla.tokenize(obs["prompt"], policy.model.cfg.lang_buckets,
                                                           policy.model.cfg.max_tokens)]))[0].numpy()

    def run(threads: int, scoped: bool) -> float:
        torch.set_num_threads(threads)
        rng = np.random.default_rng(0)
        call = (lambda o: scoped_infer(policy, o)) if scoped else forward
        for _ in range(5):
            call(_obs(rng))
        spent = 0.0
        for _ in range(args.queries):
            obs = _obs(rng)
            t = time.perf_counter()
            call(obs)
            spent += time.perf_counter() - t
            t = time.perf_counter()
            while time.perf_counter() - t < args.gap_ms / 1e3:
                pass
        return 1e3 * spent / args.queries

    rng = np.random.default_rng(1)
    probes = [_obs(rng) for _ in range(10)]
    outs = {}
    for th in (1, 2):
        torch.set_num_threads(th)
        outs[th] = [forward(o) for o in probes]
    same = all(np.array_equal(a, b) for a, b in zip(outs[1], outs[2]))

    rows = []
    for busy in (False, True):
        stop = mp.get_context("spawn").Event()
        spinner = None
        if busy:
            spinner = mp.get_context("spawn").Process(target=_spin, args=(stop,), daemon=True)
            spinner.start()
            time.sleep(0.5)
        try:
            rows.append((busy, run(1, False), run(2, False), run(2, True)))
        finally:
            stop.set()
            if spinner is not None:
                spinner.join(5)
    print(f"batch-1 forward, outputs of 1 and 2 threads identical: {same}")
    print("other core | 1 thread ms | 2 threads ms | 2 -> scoped 1 ms | 2 threads / 1 thread")
    for busy, one, two, scoped in rows:
        print(f"{'busy' if busy else 'idle':10} | {one:11.1f} | {two:12.1f} | {scoped:16.1f} | {two / one:.1f}x")


if __name__ == "__main__":
    main()
