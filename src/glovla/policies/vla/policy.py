"""The small VLA behind the policy interface."""

from __future__ import annotations

import time

import numpy as np

from glovla import constants as K
from glovla.extras import inference_threads, require
from glovla.policies.base import BasePolicy
from glovla.policies.vla.checkpoint import load_checkpoint
from glovla.policies.vla.data import Normalizer
from glovla.policies.vla.model import state_features, tokenize

torch = require("torch")


class SmallVLAPolicy(BasePolicy):
    """Loads a checkpoint directory; ``infer(obs)`` -> ``{"actions": (H, 7)}`` in [-1, 1].

    ``obs`` needs ``image``, ``wrist_image`` (S x S x 3 uint8, any S; resized to the model's),
    ``state`` (8,) and ``prompt``.
    """

    def __init__(self, ckpt_dir, threads: int = 0):
        if threads:
            torch.set_num_threads(threads)
        self.model, self.config = load_checkpoint(ckpt_dir)
        self.ckpt_dir = str(ckpt_dir)
        m = self.model.cfg
        self.normalizer = Normalizer.from_dict(self.config["norm"])
        self._tokens: dict[str, "torch.Tensor"] = {}
        self.size = m.image_size

    @property
    def metadata(self) -> dict:
        m = self.model.cfg
        return {"policy": "glovla-small-vla", "checkpoint": self.ckpt_dir, "horizon": m.horizon,
                "image_size": m.image_size, "instructions": self.config.get("train", {}).get("instructions", [])}

    def _img(self, img) -> "torch.Tensor":
        x = torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1)[None].float().div_(255.0)
        if x.shape[-1] != self.size or x.shape[-2] != self.size:
            x = torch.nn.functional.interpolate(x, size=(self.size, self.size), mode="area")
        return x

    def infer(self, obs: dict) -> dict:
        for key in (K.IMAGE, K.WRIST_IMAGE, K.STATE, K.PROMPT):
            if key not in obs:
                raise KeyError(f"small VLA needs observation key {key!r}; got {sorted(obs)}")
        t0 = time.perf_counter()
        prompt = str(obs[K.PROMPT])
        if prompt not in self._tokens:
            m = self.model.cfg
            self._tokens[prompt] = torch.tensor([tokenize(prompt, m.lang_buckets, m.max_tokens)])
        state = self.normalizer.state(state_features(obs[K.STATE], self.model.cfg.state_features))
        with inference_threads(), torch.inference_mode():
            out = self.model(self._img(obs[K.IMAGE]), self._img(obs[K.WRIST_IMAGE]),
                             torch.from_numpy(state)[None], self._tokens[prompt])[0].numpy()
        actions = np.clip(self.normalizer.unaction(out), -1.0, 1.0)
        return {"actions": actions.astype(np.float64), "policy_timing": {"infer_ms": 1e3 * (time.perf_counter() - t0)}}
