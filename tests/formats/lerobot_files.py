"""Small demo and clip files in our LIBERO layout with known values, for the format tests."""

from __future__ import annotations

import json

import h5py
import numpy as np

LENGTHS = (5, 9, 7)
SIZE = 32
D = 110


def smooth_frames(rng, T: int, size: int = SIZE) -> np.ndarray:
    """Frames a video codec can keep: a moving colour gradient with a bright square."""
    y, x = np.mgrid[0:size, 0:size] / size
    base = rng.uniform(40, 200, 3)
    out = np.empty((T, size, size, 3), np.uint8)
    for t in range(T):
        img = base + 50 * np.stack([x + 0.05 * t, y, (x + y) / 2], -1)
        c = 4 + t % (size - 12)
        img[c:c + 8, c:c + 8] = 235
        out[t] = np.clip(img, 0, 255)
    return out


def write_demo_file(path, task="ketchup", lengths=LENGTHS, seed=0, clip_phase=None):
    """A small file in our LIBERO layout (``glovla.datafile``) with known values."""
    rng = np.random.default_rng(seed)
    demos = []
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs.update({"task": task, "instruction": f"pick up the {task} and place it in the basket",
                           "env_args": json.dumps({"type": "libero", "env_kwargs": {"camera_heights": SIZE}}),
                           "suite": "libero_object"})
        if clip_phase:
            data.attrs.update({"phase": clip_phase, "r_o": 0.12, "r_b": 0.2, "tasks": json.dumps([task])})
        for i, T in enumerate(lengths):
            g = data.create_group(f"demo_{i}")
            arr = {"actions": rng.uniform(-1, 1, (T, 7)), "states": rng.normal(size=(T, D)),
                   "obs/agentview_rgb": smooth_frames(rng, T), "obs/eye_in_hand_rgb": smooth_frames(rng, T),
                   "obs/ee_pos": rng.normal(size=(T, 3)), "obs/ee_ori": rng.normal(size=(T, 3)),
                   "obs/gripper_states": rng.uniform(-0.04, 0.04, (T, 2)),
                   "obs/object_center": rng.normal(size=(T, 3)), "obs/basket_center": rng.normal(size=(T, 3)),
                   "obs/joint_states": rng.normal(size=(T, 7))}
            for k, v in arr.items():
                g.create_dataset(k, data=v)
            g.attrs.update({"num_samples": T, "init_index": 10 + i, "seed": 100 + i, "success": True})
            if clip_phase:
                g.attrs.update({"phase": clip_phase, "instruction": f"pick up the {task}", "task": task,
                                "source_demo": f"demo_{i}", "t0": 3, "t1": 3 + T})
            demos.append(arr)
    return demos


