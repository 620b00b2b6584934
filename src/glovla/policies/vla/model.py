"""The small VLA network.

Inputs (batch B): agentview and wrist images (B, 3, S, S) float in [0, 1], the normalized features
(B, D) of the 8D state (see :func:`state_features`) and the instruction as hashed word ids (B, L)
int64 (0 = padding). Output: a normalized action chunk (B, H, 7).

Architecture (about 1.4 M parameters at S = 64):
- per camera, a 4-layer strided CNN (S -> S/16) whose third block is FiLM-modulated by the
  instruction embedding (language tells the network which object matters), flattened and projected;
- the instruction: a learned embedding of hashed word tokens, mean-pooled (no vocabulary file: the
  hash is stable across processes, see :func:`tokenize`);
- an MLP over [agentview, wrist, state, language] features predicting H x 7 actions.

With ``encoder="efficientnet_lite0"`` (a labelled variant) each camera's CNN is replaced by a
frozen ImageNet-pretrained trunk and one learned FiLM-modulated convolution on its feature map
(:class:`_PretrainedCamera`).
"""

from __future__ import annotations

import re
import zlib

import numpy as np

from glovla.extras import require
from glovla.policies.vla.config import CAMERAS, IMAGE_NORMS, STATE_FEATURES, ModelConfig  # noqa: F401 (re-exported)

torch = require("torch")
nn = torch.nn
F = torch.nn.functional


def _axis_angle_to_matrix(aa: np.ndarray) -> np.ndarray:
    """Rodrigues: (N, 3) axis-angle, rad -> (N, 3, 3) rotation matrices."""
    theta = np.linalg.norm(aa, axis=1, keepdims=True)
    k = aa / np.maximum(theta, 1e-12)
    kx, ky, kz = k[:, 0], k[:, 1], k[:, 2]
    zero = np.zeros_like(kx)
    kmat = np.stack([zero, -kz, ky, kz, zero, -kx, -ky, kx, zero], axis=1).reshape(-1, 3, 3)
    t = theta[:, :, None]
    return np.eye(3)[None] + np.sin(t) * kmat + (1.0 - np.cos(t)) * (kmat @ kmat)


def state_features(state, kind: str) -> np.ndarray:
    """(N, 8) or (8,) state -> (N, D) or (D,) float32 network input (before normalization).

    ``axis_angle``: the state as it is. ``rot6d``: position, the first two columns of the
    orientation's rotation matrix (the continuous 6D representation of Zhou et al., CVPR 2019),
    fingers. Axis-angle jumps where the rotation angle crosses pi, and LIBERO's downward-pointing
    gripper sits about 2 deg from there (quaternion w ~ 0.02): a few degrees of yaw flip the sign
    of two state entries (|jump| ~ 6), which put the place policy out of distribution after a
    learned grasp had turned the hand.
    """
    if kind not in STATE_FEATURES:
        raise ValueError(f"unknown state features {kind!r}; valid: {sorted(STATE_FEATURES)}")
    x = np.asarray(state, dtype=np.float64)
    single = x.ndim == 1
    x = x.reshape(-1, x.shape[-1])
    if x.shape[1] != 8:
        raise ValueError(f"state must have 8 entries (pos 3, axis-angle 3, fingers 2), got {x.shape[1]}")
    if kind == "rot6d":
        r = _axis_angle_to_matrix(x[:, 3:6])
        x = np.concatenate([x[:, :3], r[:, :, 0], r[:, :, 1], x[:, 6:8]], axis=1)
    x = x.astype(np.float32)
    return x[0] if single else x


_WORD = re.compile(r"[a-z0-9]+")


def tokenize(text: str, buckets: int, max_tokens: int) -> list[int]:
    """Lower-cased words -> stable hashed ids in [1, buckets); padded with 0 to ``max_tokens``."""
    ids = [1 + zlib.crc32(w.encode()) % (buckets - 1) for w in _WORD.findall(text.lower())][:max_tokens]
    return ids + [0] * (max_tokens - len(ids))


class _Camera(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        c = cfg.channels
        self.convs = nn.ModuleList([
            nn.Conv2d(3, c[0], 5, stride=2, padding=2),
            nn.Conv2d(c[0], c[1], 3, stride=2, padding=1),
            nn.Conv2d(c[1], c[2], 3, stride=2, padding=1),
            nn.Conv2d(c[2], c[3], 3, stride=2, padding=1),
        ])
        self.norms = nn.ModuleList([nn.GroupNorm(8, w) for w in c])
        self.image_norm = cfg.image_norm
        self.film = nn.Linear(cfg.lang_dim, 2 * c[2])
        side = cfg.image_size // 16
        self.proj = nn.Linear(c[3] * side * side, cfg.feat_dim)

    def forward(self, img, lang):
        if self.image_norm == "instance":
            mean = img.mean(dim=(2, 3), keepdim=True)
            x = (img - mean) / img.std(dim=(2, 3), keepdim=True).clamp(min=1e-3)
        else:
            x = img * 2.0 - 1.0
        for i, (conv, norm) in enumerate(zip(self.convs, self.norms)):
            x = norm(conv(x))
            if i == 2:  # FiLM: x * (1 + gamma) + beta, from the instruction
                gamma, beta = self.film(lang).chunk(2, dim=-1)
                x = x * (1.0 + gamma[:, :, None, None]) + beta[:, :, None, None]
            x = F.relu(x)
        return F.relu(self.proj(x.flatten(1)))


class _PretrainedCamera(nn.Module):
    """A camera branch on a frozen pretrained trunk (:mod:`glovla.policies.vla.encoders`): the
    trunk's feature map, a learned 3 x 3 convolution FiLM-modulated by the instruction, flattened
    and projected. The trunk is held outside the module's parameters and state dict: it is not
    trained and not saved (the package provides it again at load time)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        from glovla.policies.vla.encoders import TRUNKS, trunk

        _, channels, stride = TRUNKS[cfg.encoder]
        if cfg.image_size % stride:
            raise ValueError(f"image_size {cfg.image_size} is not a multiple of the {cfg.encoder} trunk's stride "
                             f"{stride}")
        self._trunk = (trunk(cfg.encoder),)  # a tuple: not registered as a submodule
        c = cfg.channels[3]
        self.conv = nn.Conv2d(channels, c, 3, padding=1)
        self.norm = nn.GroupNorm(8, c)
        self.film = nn.Linear(cfg.lang_dim, 2 * c)
        side = cfg.image_size // stride
        self.proj = nn.Linear(c * side * side, cfg.feat_dim)

    def forward(self, img, lang):
        with torch.no_grad():
            x = self._trunk[0](img * 2.0 - 1.0)  # EfficientNet-Lite's input range
        x = self.norm(self.conv(x))
        gamma, beta = self.film(lang).chunk(2, dim=-1)
        x = F.relu(x * (1.0 + gamma[:, :, None, None]) + beta[:, :, None, None])
        return F.relu(self.proj(x.flatten(1)))


class SmallVLA(nn.Module):
    """Two-camera, language-conditioned action-chunk predictor (see the module docstring)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        self.embed = nn.Embedding(cfg.lang_buckets, cfg.lang_dim, padding_idx=0)
        # attribute names kept from the two-camera network, so older weights load unchanged
        branch = _Camera if cfg.encoder == "cnn" else _PretrainedCamera
        if "agentview" in cfg.cameras:
            self.agent = branch(cfg)
        if "wrist" in cfg.cameras:
            self.wrist = branch(cfg)
        self.state = nn.Sequential(nn.Linear(STATE_FEATURES[cfg.state_features], 64), nn.ReLU())
        self.head = nn.Sequential(
            nn.Linear(len(cfg.cameras) * cfg.feat_dim + 64 + cfg.lang_dim, cfg.hidden), nn.ReLU(),
            nn.Linear(cfg.hidden, cfg.hidden), nn.ReLU(),
            nn.Linear(cfg.hidden, cfg.horizon * cfg.action_dim),
        )

    def language(self, tokens):
        mask = (tokens > 0).float()
        emb = self.embed(tokens) * mask[..., None]
        return emb.sum(1) / mask.sum(1, keepdim=True).clamp(min=1.0)

    def forward(self, image, wrist, state, tokens):
        """image, wrist (B, 3, S, S) in [0, 1]; state (B, D) normalized features; tokens (B, L) -> (B, H, 7)."""
        lang = self.language(tokens)
        views = {"agentview": image, "wrist": wrist}
        branch = {"agentview": "agent", "wrist": "wrist"}
        feats = [getattr(self, branch[c])(views[c], lang) for c in self.cfg.cameras]
        z = torch.cat([*feats, self.state(state), lang], dim=-1)
        return self.head(z).view(-1, self.cfg.horizon, self.cfg.action_dim)
