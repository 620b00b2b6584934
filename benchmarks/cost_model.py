"""Where an episode's wall time goes, per method, and how far it is above its floor.

    python benchmarks/cost_model.py [--task alphabet_soup] [--scenes clean clutter-3]
                                    [--episodes 3] [--policies DIR] [--render-profile faithful]

Runs GloVLA and FullVLA episodes (interleaved, same init states) with the shipped small VLAs in
this process, with every cost centre timed by wrapping it:

- ``scene build``: building the LIBERO environment of a task and scene, reported apart (once per
  scene; the evaluation orders jobs so a worker builds each scene once);
- ``reset + warm-up``: loading the init state and LIBERO's no-op warm-up steps;
- ``physics``: ``LiberoSim.step`` (robosuite's controller and MuJoCo's substeps);
- ``frames``, split into ``scene update`` (``mjv_updateScene``), ``culling``, ``draw``
  (``mjr_render``: issuing the geometry, which the software rasterizer transforms and bins) and
  ``read-back`` (``mjr_readPixels``, which waits for the rasterizer to finish the frame);
- ``observe (state)``: the rest of ``LiberoSim.observe`` (proprioception, object centres);
- ``policy``: ``infer`` of the learned policies, after one untimed warm-up episode per method
  (GloVLA's controller steps are in ``other``);
- ``other``: everything else in the episode loop (controller, guards, records).

The floor of an episode is physics + the frames it needs + policy; the last column is wall time
over that floor. Worker start-up and IPC are not in here (one process); ``throughput.py`` measures
them. Nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from contextlib import contextmanager

import numpy as np

ROWS = ("reset + warm-up", "physics", "scene update", "culling", "draw", "read-back",
        "observe (state)", "policy", "other")
FRAME_ROWS = ("scene update", "culling", "draw", "read-back")


class Clock:
    """Seconds per cost centre, kept in the account now in use (one per method); nested
    centres are subtracted from their parent."""

    def __init__(self):
        self.accounts: dict[str, defaultdict] = {}
        self.t = self.use("setup")
        self._stack: list[list[float]] = []

    def use(self, account: str) -> defaultdict:
        self.t = self.accounts.setdefault(account, defaultdict(float))
        return self.t

    @contextmanager
    def __call__(self, name: str):
        self._stack.append([0.0])
        t0 = time.perf_counter()
        try:
            yield
        finally:
            dt = time.perf_counter() - t0
            inner = self._stack.pop()[0]
            self.t[name] += dt - inner
            if self._stack:
                self._stack[-1][0] += dt

    def wrap(self, obj, attr: str, name: str) -> None:
        fn = getattr(obj, attr)

        def timed(*a, **k):
            with self(name):
                return fn(*a, **k)

        setattr(obj, attr, timed)


class _TimedMujoco:
    """Stands in for the ``mujoco`` module inside a FrameRenderer, timing the three GL calls."""

    CALLS = {"mjv_updateScene": "scene update", "mjr_render": "draw", "mjr_readPixels": "read-back"}

    def __init__(self, mujoco, clock: Clock):
        self._m, self._clock = mujoco, clock

    def __getattr__(self, name):
        fn = getattr(self._m, name)
        if name not in self.CALLS:
            return fn
        label = self.CALLS[name]

        def timed(*a, **k):
            with self._clock(label):
                return fn(*a, **k)

        return timed


def instrument(sim, clock: Clock) -> None:
    """Wrap ``sim``'s cost centres (and those of every renderer it builds) with ``clock``."""
    from glovla.sim import render

    clock.wrap(sim, "_build", "scene build")
    clock.wrap(sim, "reset_to_state", "reset + warm-up")
    clock.wrap(sim, "step", "physics")
    clock.wrap(sim, "observe", "observe (state)")
    init = render.FrameRenderer.__init__
    cull = render.FrameRenderer._cull

    def timed_init(self, *a, **k):
        init(self, *a, **k)
        self._mj = _TimedMujoco(self._mj, clock)

    def timed_cull(self, *a, **k):
        with clock("culling"):
            return cull(self, *a, **k)

    render.FrameRenderer.__init__ = timed_init
    render.FrameRenderer._cull = timed_cull


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="alphabet_soup")
    ap.add_argument("--scenes", nargs="+", default=["clean", "clutter-3"])
    ap.add_argument("--episodes", type=int, default=3, help="init states per scene")
    ap.add_argument("--policies", default=None, help="dir with full/, grasp/, place/ (default: shipped)")
    ap.add_argument("--render-profile", default="faithful")
    args = ap.parse_args()

    from pathlib import Path

    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.mainjob import shipped_policies
    from glovla.policies.vla.checkpoint import read_config
    from glovla.policies.vla.policy import SmallVLAPolicy
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    ck = Path(args.policies) if args.policies else shipped_policies("libero_object")
    size = int(read_config(ck / "full")["model"]["image_size"])
    clock = Clock()
    sim = simulator(SimConfig(image_size=size, render_profile=args.render_profile))
    instrument(sim, clock)
    policies = {"glovla": {"grasp": SmallVLAPolicy(ck / "grasp"), "place": SmallVLAPolicy(ck / "place")},
                "fullvla": {"full": SmallVLAPolicy(ck / "full")}}
    for pol in policies.values():
        for p in pol.values():
            clock.wrap(p, "infer", "policy")
    episodes = defaultdict(list)
    for k, scene in enumerate([None if s == "clean" else s for s in args.scenes]):
        clock.use("build")
        sim.reset(args.task, 0, scene=scene)
        if k == 0:  # first queries load weights and warm torch up: an untimed episode each
            for method in policies:
                clock.use("warm-up")
                run_episode(sim, args.task, 0, policies[method], EpisodeConfig(method=method), scene=scene)
        for i in range(args.episodes):
            for method in policies:  # interleaved, same init state
                clock.use(method)
                t0 = time.perf_counter()
                r = run_episode(sim, args.task, i, policies[method], EpisodeConfig(method=method),
                                seed=i, scene=scene)
                r["wall"] = time.perf_counter() - t0
                episodes[method].append(r)
    builds = clock.accounts["build"]["scene build"] / len(args.scenes)
    report(args, size, {m: clock.accounts[m] for m in policies}, episodes, builds)
    sim.close()


def report(args, size, clocks, episodes, build_s: float) -> None:
    print(f"task {args.task}, scenes {args.scenes}, {args.episodes} init states each, {size} px, "
          f"render profile {args.render_profile}; seconds per episode")
    print(f"  {'':<18}" + "".join(f"{m:>10}" for m in clocks))
    per = {}
    for m, c in clocks.items():
        n = len(episodes[m])
        wall = sum(r["wall"] for r in episodes[m]) / n
        t = {k: c.get(k, 0.0) / n for k in ROWS if k != "other"}
        t["other"] = wall - sum(t.values())
        per[m] = (wall, t)
    for k in ROWS:
        print(f"  {k:<18}" + "".join(f"{per[m][1][k]:>10.3f}" for m in clocks))
    print(f"  {'wall':<18}" + "".join(f"{per[m][0]:>10.3f}" for m in clocks))
    for m in clocks:
        wall, t = per[m]
        frames = sum(t[k] for k in FRAME_ROWS)
        floor = t["physics"] + frames + t["policy"]
        rs = episodes[m]
        print(f"  {m}: {np.mean([r['steps'] for r in rs]):.1f} steps, {np.mean([r['renders'] for r in rs]):.1f} "
              f"frames ({1e3 * frames / max(1e-9, np.mean([r['renders'] for r in rs])):.1f} ms each), "
              f"{np.mean([r['policy_queries'] for r in rs]):.1f} queries, success "
              f"{100 * np.mean([r['success'] for r in rs]):.0f} %; floor (physics + frames + policy) "
              f"{floor:.3f} s; wall {wall:.3f} s = {wall / floor:.2f}x the floor")
    print(f"  scene build (once per scene and worker, not in the episodes above): {build_s:.2f} s")

if __name__ == "__main__":
    main()
