"""How our frames differ from those of another MuJoCo version (e.g. the one LIBERO's reference stack pins).

Two steps, each in the environment whose MuJoCo it measures (``docs/results/rendering/run.sh``
runs both and the comparison)::

    python benchmarks/render_parity.py render --out ours.npz              # this environment's MuJoCo
    /path/to/other-venv/bin/python benchmarks/render_parity.py render --out ref.npz
    python benchmarks/render_parity.py compare ref.npz ours.npz

``render`` sets each official init state (no physics step: the same state in both versions) and
renders the agentview and wrist cameras (``--profile``, default ``reference``: robosuite's own renderer),
plus a segmentation that marks the floor's pixels. ``compare`` prints, per camera: mean intensity
of the whole frame and of the floor (0-255), their ratio, the mean absolute per-pixel difference
and the share of pixels that differ by more than 8 levels.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

CAMERAS = ("agentview", "robot0_eye_in_hand")


def render(args) -> int:
    import mujoco

    from glovla.scenes import simulator
    from glovla.sim import SimConfig
    from glovla.sim.tasks import get_task

    out: dict[str, np.ndarray] = {}
    with simulator(SimConfig(image_size=args.size, render_profile=args.profile)) as sim:
        for task_name in args.tasks:
            task = get_task(task_name)
            for init in args.inits:
                sim.reset(task, init, warmup=False)
                msim = sim.raw_env.env.sim
                model = msim.model._model
                names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) or "" for i in range(model.ngeom)]
                floor = [i for i, n in enumerate(names) if "floor" in n]
                for cam in CAMERAS:
                    key = f"{task.short_name}/{init}/{cam}"
                    out[key + "/rgb"] = sim.render(cam, args.size)
                    sim.renderer.ctx.gl_ctx.make_current()
                    seg = msim.render(args.size, args.size, camera_name=cam, segmentation=True)[::-1, ::-1]
                    is_geom = seg[..., 0] == int(mujoco.mjtObj.mjOBJ_GEOM)
                    out[key + "/floor"] = is_geom & np.isin(seg[..., 1], floor)
    meta = {"mujoco": mujoco.__version__, "profile": args.profile, "size": args.size, "tasks": args.tasks,
            "inits": args.inits}
    np.savez_compressed(args.out, meta=json.dumps(meta), **out)
    print(f"MuJoCo {mujoco.__version__}, profile {args.profile}: {len(out) // 2} frames -> {args.out}")
    return 0


def compare(args) -> int:
    a, b = np.load(args.a), np.load(args.b)
    ma, mb = json.loads(str(a["meta"])), json.loads(str(b["meta"]))
    keys = sorted(k[:-4] for k in a.files if k.endswith("/rgb") and k in b.files)
    if not keys:
        print("no frames in common", file=sys.stderr)
        return 1
    print(f"A = MuJoCo {ma['mujoco']} ({ma.get('profile', 'reference')}), B = MuJoCo {mb['mujoco']} "
          f"({mb.get('profile', 'reference')}); {ma['size']} px; {len(keys)} frames")
    rows = []
    for cam in CAMERAS:
        ks = [k for k in keys if k.endswith(cam)]
        fa = np.stack([a[k + "/rgb"] for k in ks]).astype(np.float64)
        fb = np.stack([b[k + "/rgb"] for k in ks]).astype(np.float64)
        floor = np.stack([a[k + "/floor"] & b[k + "/floor"] for k in ks])
        diff = np.abs(fa - fb).max(-1)
        row = {"camera": cam, "frames": len(ks), "mean_A": fa.mean(), "mean_B": fb.mean(),
               "floor_share": floor.mean(),
               "floor_A": fa[floor].mean() if floor.any() else float("nan"),
               "floor_B": fb[floor].mean() if floor.any() else float("nan"),
               "mad": np.abs(fa - fb).mean(), "changed": (diff > 8).mean()}
        rows.append(row)
        print(f"{cam:<20} frame mean A {row['mean_A']:6.1f}  B {row['mean_B']:6.1f}  "
              f"(B/A {row['mean_B'] / row['mean_A']:.3f})"
              f" | floor ({100 * row['floor_share']:.0f} % of pixels) A {row['floor_A']:6.1f}  B {row['floor_B']:6.1f}"
              f"  (B/A {row['floor_B'] / row['floor_A']:.3f}) | mean |A-B| {row['mad']:.2f}, "
              f"{100 * row['changed']:.1f} % of pixels differ by > 8")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"A": ma, "B": mb, "rows": [{k: (float(v) if isinstance(v, np.floating) else v)
                                                   for k, v in r.items()} for r in rows]}, fh, indent=2)
    return 0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render")
    r.add_argument("--out", required=True)
    r.add_argument("--tasks", nargs="+", default=["alphabet_soup", "cream_cheese", "ketchup", "milk", "butter"])
    r.add_argument("--inits", nargs="+", type=int, default=[0, 1])
    r.add_argument("--size", type=int, default=128)
    r.add_argument("--profile", default="reference", help="rendering profile (glovla.sim.render.PROFILES)")
    r.set_defaults(fn=render)
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--json")
    c.set_defaults(fn=compare)
    args = p.parse_args()
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
