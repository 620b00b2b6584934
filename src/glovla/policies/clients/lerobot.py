"""A LeRobot policy checkpoint run in-process behind our policy interface.

Targets LeRobot's processor-pipeline API (0.4.x and 0.5.x): ``lerobot.configs.policies.
PreTrainedConfig.from_pretrained``, ``lerobot.policies.factory.get_policy_class`` and
``make_pre_post_processors(policy_cfg, pretrained_path=..., preprocessor_overrides=...)``, then
``policy.select_action`` / ``policy.predict_action_chunk`` between the pre- and post-processor,
as ``lerobot-eval`` does. Tested with LeRobot 0.4.4 in its own environment (``make
test-lerobot``: ACT policies, random and trained, in GloVLA and FullVLA episodes); LeRobot >= 0.5
needs Python >= 3.12 and is untested here.

The ``lerobot:PATH`` spec builds GloVLA's local policies with ``chunk=True`` (a fresh chunk on
each query, so a mode entry never executes actions queued in the mode before) and a FullVLA
policy with ``chunk=False`` (``select_action`` and its queue, as ``lerobot-eval`` runs it).
Actions are clipped to [-1, 1] (:func:`~glovla.policies.base.clip_to_action_range`): ACT's
unnormalized outputs overshoot (a gripper of -1.02 was the first thing a trained ACT returned).

Observation mapping, as LeRobot's LIBERO env and its ``LiberoProcessorStep`` build it
(``src/lerobot/envs/libero.py``, ``src/lerobot/processor/env_processor.py``)::

    observation.images.image    (1, 3, H, W) float32 in [0, 1]   <- our image (already rotated)
    observation.images.image2   (1, 3, H, W) float32 in [0, 1]   <- our wrist_image
    observation.state           (1, 8) float32                   <- our state (same layout)
    task                        [prompt]

LeRobot's LIBERO processor rotates raw renders by 180 deg; ours are rotated already, so no flip
here. LeRobot's LIBERO datasets keep LIBERO's gripper sign (-1 open, +1 close): no conversion.

Usage::

    policy = LeRobotPolicy("outputs/train/smolvla_libero/checkpoints/last/pretrained_model")
    policy.infer(obs)["actions"]   # (1, 7), or (H, 7) with chunk=True

Needs LeRobot (``pip install lerobot``; 0.4.4 is the newest for Python 3.11) and torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from glovla import constants as K
from glovla.constants import ACTION_DIM
from glovla.extras import require
from glovla.policies.base import BasePolicy, check_actions, clip_to_action_range

#: LeRobot's LIBERO camera names (``camera_name_mapping`` of ``LiberoEnv``)
DEFAULT_IMAGE_KEYS = {K.IMAGE: "observation.images.image", K.WRIST_IMAGE: "observation.images.image2"}
STATE_KEY = "observation.state"
TASK_KEY = "task"


def to_lerobot_batch(obs: dict, image_keys: dict[str, str] | None = None) -> dict[str, Any]:
    """Our observation -> a LeRobot batch of one (torch tensors on CPU; see the module docstring)."""
    torch = require("torch")
    image_keys = DEFAULT_IMAGE_KEYS if image_keys is None else image_keys
    missing = [k for k in (*image_keys, K.STATE, K.PROMPT) if k not in obs]
    if missing:
        raise KeyError(f"LeRobot policy needs observation keys {missing}; got {sorted(obs)}")
    batch: dict[str, Any] = {}
    for ours, theirs in image_keys.items():
        img = np.asarray(obs[ours])
        if img.ndim != 3 or img.shape[-1] != 3 or img.dtype != np.uint8:
            raise ValueError(f"observation {ours!r} must be (H, W, 3) uint8, got {img.shape} {img.dtype}")
        x = torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1).float().div_(255.0)
        batch[theirs] = x.unsqueeze(0)
    state = np.asarray(obs[K.STATE], dtype=np.float32)
    if state.shape != (8,):
        raise ValueError(f"observation {K.STATE!r} must have shape (8,), got {state.shape}")
    batch[STATE_KEY] = torch.from_numpy(state.copy()).unsqueeze(0)
    batch[TASK_KEY] = [str(obs[K.PROMPT])]
    return batch


class LeRobotPolicy(BasePolicy):
    """A LeRobot ``pretrained_model`` directory (config.json, model.safetensors, processor files).

    Args:
        checkpoint_dir: the directory ``save_pretrained`` wrote (LeRobot's ``pretrained_model``).
        device: torch device for the model and the pre-processor (``"cpu"``, ``"cuda"``, ...).
        image_keys: our image key -> the policy's image feature name (LeRobot LIBERO by default).
        chunk: if True, return the whole predicted chunk (``predict_action_chunk``, (H, 7));
            otherwise one action per call through the policy's own queue (``select_action``, (1, 7)).
    """

    def __init__(self, checkpoint_dir, device: str = "cpu", image_keys: dict[str, str] | None = None,
                 chunk: bool = False):
        path = Path(checkpoint_dir)
        if not (path / "config.json").is_file():
            raise FileNotFoundError(f"{path} is not a LeRobot pretrained_model directory (no config.json)")
        require("lerobot")
        self.torch = require("torch")
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        cfg = PreTrainedConfig.from_pretrained(str(path))
        cfg.pretrained_path = str(path)
        cfg.device = device
        self.config = cfg
        self.image_keys = dict(DEFAULT_IMAGE_KEYS if image_keys is None else image_keys)
        expected = set(getattr(cfg, "input_features", None) or {})
        unknown = sorted(k for k in self.image_keys.values() if expected and k not in expected)
        if unknown:
            raise ValueError(f"policy in {path} has no input features {unknown}; its inputs are "
                             f"{sorted(expected)} (pass image_keys to map our images onto them)")
        self.policy = get_policy_class(cfg.type).from_pretrained(str(path), config=cfg)
        self.policy.to(device)
        self.policy.eval()
        self.preprocessor, self.postprocessor = make_pre_post_processors(
            policy_cfg=cfg, pretrained_path=str(path),
            preprocessor_overrides={"device_processor": {"device": device}})
        self.chunk = bool(chunk)
        self.checkpoint_dir = str(path)
        self._who = f"LeRobot policy {cfg.type} from {path}"

    @property
    def metadata(self) -> dict:
        return {"policy": f"lerobot-{self.config.type}", "checkpoint": self.checkpoint_dir, "chunk": self.chunk}

    def infer(self, obs: dict) -> dict[str, Any]:
        batch = self.preprocessor(to_lerobot_batch(obs, self.image_keys))
        with self.torch.inference_mode():
            if self.chunk:
                action = self.policy.predict_action_chunk(batch)  # (1, H, D), normalized
            else:
                action = self.policy.select_action(batch)  # (1, D), normalized
        action = self.postprocessor(action)
        a = np.asarray(action.detach().float().cpu().numpy())
        a = a[0] if a.ndim == 3 else a
        if a.ndim != 2 or a.shape[-1] < ACTION_DIM:
            raise ValueError(f"{self._who} returned actions of shape {a.shape}; expected (H, >= {ACTION_DIM})")
        return {"actions": clip_to_action_range(check_actions(a[:, :ACTION_DIM], who=self._who))}

    def reset(self) -> None:
        """Clear the policy's action queue and any temporal state."""
        self.policy.reset()
