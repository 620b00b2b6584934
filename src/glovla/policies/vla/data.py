"""Training data for the small VLA: windows of (observation, next H actions) from HDF5 datasets.

Reads full demo files (``glovla demos generate``) and clip files (``glovla extract``) alike. Each
sample at step t of a demo (or clip) holds both images, the 8D state
(``ee_pos``, ``ee_ori``, ``gripper_states``), the instruction (the clip's phase instruction, or the
file's task instruction) and the actions ``a_t .. a_{t+H-1}``, padded past the end with the last
action.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glovla.datafile import MASK_KEYS, DemoFileError, check_action_range, demo_names, open_demos
from glovla.datafile import POLICY_OBS_KEYS as OBS_KEYS


@dataclass
class Episodes:
    """All steps of all demos, concatenated. N = total steps.

    Attributes:
        image, wrist: (N, S, S, 3) uint8.
        state: (N, 8) float32.
        actions: (N, 7) float32.
        episode_end: (N,) int64, the index one past the last step of each step's demo.
        instruction_id: (N,) int64 into ``instructions``.
        instructions: list of distinct instruction strings.
        image_bg, wrist_bg: (N, S, S) uint8 background masks (1 = arena), or None when not loaded
            (``load_episodes(..., masks=True)``; the recipe's background replacement needs them).
    """

    image: np.ndarray
    wrist: np.ndarray
    state: np.ndarray
    actions: np.ndarray
    episode_end: np.ndarray
    instruction_id: np.ndarray
    instructions: list[str]
    image_bg: np.ndarray | None = None
    wrist_bg: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.actions)

    def windows(self, idx: np.ndarray, horizon: int) -> np.ndarray:
        """Action chunks (len(idx), H, 7): a_t .. a_{t+H-1}, clamped to the demo's last step."""
        steps = idx[:, None] + np.arange(horizon)[None, :]
        steps = np.minimum(steps, self.episode_end[idx][:, None] - 1)
        return self.actions[steps]


def load_episodes(paths, hold_out_inits=(), masks: bool = False) -> Episodes:
    """Read every demo of every file in ``paths`` into memory (validated).

    ``hold_out_inits``: official init-state indices whose demos (or clips cut from them) are left
    out, so that an evaluation on those init states is on held-out ones. Needs the demos'
    ``init_index`` attribute (demo files and clip files written by this package have it).
    ``masks``: also read both cameras' background masks (``glovla demos masks`` adds them).
    """
    hold_out = {int(i) for i in hold_out_inits}
    parts = {k: [] for k in ("image", "wrist", "state", "actions", "end", "instr", "image_bg", "wrist_bg")}
    instructions: list[str] = []
    n = 0
    size = None
    for path in paths:
        with open_demos(path) as f:
            file_instr = str(f["data"].attrs.get("instruction", ""))
            for name in demo_names(f):
                g = f["data"][name]
                for k in ("actions",) + tuple(f"obs/{k}" for k in OBS_KEYS):
                    if k not in g:
                        raise DemoFileError(f"{path}: {name}/{k}: missing key (the small VLA trains on images, "
                                            f"ee_pos, ee_ori and gripper_states)")
                if masks:
                    for k in MASK_KEYS.values():
                        if f"obs/{k}" not in g:
                            raise DemoFileError(f"{path}: {name}/obs/{k}: missing key (the recipe's background "
                                                f"replacement needs masks: run `glovla demos masks {path}`)")
                if hold_out:
                    if "init_index" not in g.attrs:
                        raise DemoFileError(f"{path}: {name}: no init_index attribute, so init states cannot be "
                                            f"held out (clip files from before 2026-12-13: extract them again)")
                    if int(g.attrs["init_index"]) in hold_out:
                        continue
                T = int(g["actions"].shape[0])
                if T == 0:
                    continue
                img = g["obs/agentview_rgb"][()]
                if size is None:
                    size = img.shape[1:3]
                elif img.shape[1:3] != size:
                    raise DemoFileError(f"{path}: {name}/obs/agentview_rgb: image size {img.shape[1:3]} differs "
                                        f"from the first file's {size}")
                instr = str(g.attrs.get("instruction", file_instr))
                if not instr:
                    raise DemoFileError(f"{path}: {name}: no instruction (attribute 'instruction' on the demo or data)")
                if instr not in instructions:
                    instructions.append(instr)
                state = np.concatenate([g["obs/ee_pos"][()], g["obs/ee_ori"][()], g["obs/gripper_states"][()]], 1)
                arrays = {"image": img, "wrist": g["obs/eye_in_hand_rgb"][()], "state": state,
                          "actions": g["actions"][()]}
                if masks:
                    arrays["image_bg"] = g[f"obs/{MASK_KEYS['agentview_rgb']}"][()]
                    arrays["wrist_bg"] = g[f"obs/{MASK_KEYS['eye_in_hand_rgb']}"][()]
                    for k in ("image_bg", "wrist_bg"):
                        if arrays[k].shape[1:] != img.shape[1:3]:
                            raise DemoFileError(f"{path}: {name}: {k} masks of shape {arrays[k].shape[1:]} do not "
                                                f"match the images' {img.shape[1:3]}")
                check_action_range(path, name, arrays["actions"])
                for k, v in arrays.items():
                    if len(v) != T:
                        raise DemoFileError(f"{path}: {name}/{k}: length {len(v)} differs from actions ({T})")
                    if v.dtype.kind == "f" and not np.all(np.isfinite(v)):
                        raise DemoFileError(f"{path}: {name}/{k}: non-finite values")
                    parts[k].append(v)
                n += T
                parts["end"].append(np.full(T, n, dtype=np.int64))
                parts["instr"].append(np.full(T, instructions.index(instr), dtype=np.int64))
    if n == 0:
        held = f" outside the held-out init states {sorted(hold_out)}" if hold_out else ""
        raise DemoFileError(f"no training steps{held} in {list(map(str, paths))}")
    return Episodes(
        image=np.concatenate(parts["image"]), wrist=np.concatenate(parts["wrist"]),
        state=np.concatenate(parts["state"]).astype(np.float32),
        actions=np.concatenate(parts["actions"]).astype(np.float32),
        episode_end=np.concatenate(parts["end"]), instruction_id=np.concatenate(parts["instr"]),
        instructions=instructions,
        image_bg=np.concatenate(parts["image_bg"]) if masks else None,
        wrist_bg=np.concatenate(parts["wrist_bg"]) if masks else None,
    )


@dataclass(frozen=True)
class Normalizer:
    """The one state/action normalization of a checkpoint, used by training and inference alike.

    Stored in the checkpoint's ``config.json`` as ``norm`` (:meth:`to_dict`): per-dimension
    float32 means and standard deviations of the network's state features and of the actions.
    """

    state_mean: np.ndarray
    state_std: np.ndarray
    action_mean: np.ndarray
    action_std: np.ndarray

    @classmethod
    def from_dict(cls, d: dict) -> Normalizer:
        return cls(*(np.asarray(d[k], np.float32) for k in ("state_mean", "state_std", "action_mean", "action_std")))

    def to_dict(self) -> dict:
        return {"state_mean": self.state_mean.tolist(), "state_std": self.state_std.tolist(),
                "action_mean": self.action_mean.tolist(), "action_std": self.action_std.tolist()}

    def state(self, x: np.ndarray) -> np.ndarray:
        """State features (..., D) -> normalized."""
        return (x - self.state_mean) / self.state_std

    def action(self, a: np.ndarray) -> np.ndarray:
        """Actions (..., 7) -> what the network is trained to output."""
        return (a - self.action_mean) / self.action_std

    def unaction(self, y: np.ndarray) -> np.ndarray:
        """The network's output (..., 7) -> actions (not yet clipped)."""
        return y * self.action_std + self.action_mean


def normalization(ep: Episodes, min_std: float = 0.05) -> dict:
    """Mean / std of states and actions (std floored at ``min_std``), JSON-ready lists."""
    return {
        "state_mean": ep.state.mean(0).tolist(), "state_std": np.maximum(ep.state.std(0), min_std).tolist(),
        "action_mean": ep.actions.mean(0).tolist(), "action_std": np.maximum(ep.actions.std(0), min_std).tolist(),
    }
