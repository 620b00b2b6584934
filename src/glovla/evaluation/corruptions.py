"""Held-out image corruptions: a validation set for training recipes, separate from LIBERO-Challenge.

LIBERO-Challenge is evaluation-only: no training choice may be tuned on it. To compare augmentation
recipes (or encoders) by measurement, evaluate on the clean LIBERO-Object scenes with the images a
policy receives corrupted by one fixed transform of this table (``glovla eval --corruption NAME``).
The simulator and the success predicate are untouched; only the policy's view changes.

Each corruption is deterministic (the same episode gives the same images) and lies at or past the
edge of the ``robust`` training recipe's ranges, so it measures how far the invariance reaches
rather than what the recipe trained on:

| name | what | vs. the ``robust`` recipe |
| --- | --- | --- |
| dark | x0.3 brightness | recipe >= x0.4 |
| bright | x2.0 brightness, then gamma 0.6 | recipe gamma >= 0.6 with gains <= 2.5 |
| hue | hue rotated by 0.15 turn | recipe <= 0.08 |
| tint | channel gains (1.35, 1.0, 0.65) | recipe 1 +- 0.25 |
| blur | Gaussian, sigma 1.6 px | recipe <= 1.2 |
| noise | Gaussian, std 0.06 (seeded by the frame) | recipe <= 0.03 |
| occlusion | a checkered square over a fifth of the agentview, top left | textured occluders anywhere |
| shift | agentview moved 6 px right and 4 px down, rotated 6 deg | recipe +-4 px, +-5 deg |

Wrist-camera images get the photometric ones (dark ... noise) too, not occlusion or shift.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import MappingProxyType

import numpy as np

from glovla import constants as K
from glovla.policies.base import reads_pixels


def _gain(img, g):
    return np.clip(img.astype(np.float32) * np.asarray(g, np.float32), 0, 255)


def _gamma(img, gamma):
    return 255.0 * (np.clip(img, 0, 255) / 255.0) ** gamma


def _hue(img, turns):
    t = np.array([[0.299, 0.587, 0.114], [0.596, -0.274, -0.322], [0.211, -0.523, 0.312]], np.float32)
    c, s = math.cos(2 * math.pi * turns), math.sin(2 * math.pi * turns)
    rot = np.array([[1, 0, 0], [0, c, -s], [0, s, c]], np.float32)
    m = np.linalg.inv(t) @ rot @ t
    return np.clip(img.astype(np.float32) @ m.T, 0, 255)


def _blur(img, sigma):
    r = int(math.ceil(3 * sigma))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    x = np.pad(img.astype(np.float32), ((r, r), (r, r), (0, 0)), mode="edge")
    x = sum(k[i] * x[:, i:i + img.shape[1]] for i in range(2 * r + 1))
    return sum(k[i] * x[i:i + img.shape[0]] for i in range(2 * r + 1))


def _noise(img, std):
    seed = int(np.frombuffer(img.tobytes()[:4096], np.uint8).sum()) + img.size
    rng = np.random.default_rng(seed)
    return np.clip(img.astype(np.float32) + rng.normal(0, 255 * std, img.shape), 0, 255)


def _occlude(img, frac=0.2):
    s = img.shape[0]
    side = int(round(s * math.sqrt(frac)))
    out = img.astype(np.float32).copy()
    cell = max(2, side // 6)
    yy, xx = np.mgrid[0:side, 0:side]
    checker = ((yy // cell + xx // cell) % 2).astype(np.float32)
    c = checker[..., None]
    out[:side, :side] = c * np.array([230, 60, 40]) + (1 - c) * np.array([40, 40, 200])
    return out


def _shift_rotate(img, dx=6, dy=4, deg=6.0):
    s = img.shape[0]
    c, sn = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    yy, xx = np.mgrid[0:s, 0:s].astype(np.float32)
    cx = cy = (s - 1) / 2
    # inverse map: output pixel -> source pixel (rotate about the centre, then shift)
    x0, y0 = xx - dx - cx, yy - dy - cy
    src_x = np.clip(np.rint(c * x0 + sn * y0 + cx), 0, s - 1).astype(int)
    src_y = np.clip(np.rint(-sn * x0 + c * y0 + cy), 0, s - 1).astype(int)
    return img[src_y, src_x].astype(np.float32)


_Fn = Callable[[np.ndarray], np.ndarray]

#: name -> (agentview transform, wrist transform or None). Images (S, S, 3) uint8 in and out.
CORRUPTIONS: MappingProxyType = MappingProxyType({
    "dark": (lambda x: _gain(x, 0.3),) * 2,
    "bright": (lambda x: _gamma(_gain(x, 2.0), 0.6),) * 2,
    "hue": (lambda x: _hue(x, 0.15),) * 2,
    "tint": (lambda x: _gain(x, (1.35, 1.0, 0.65)),) * 2,
    "blur": (lambda x: _blur(x, 1.6),) * 2,
    "noise": (lambda x: _noise(x, 0.06),) * 2,
    "occlusion": (_occlude, None),
    "shift": (_shift_rotate, None),
})


def corrupt(obs: dict, name: str) -> dict:
    """A copy of ``obs`` whose images carry corruption ``name`` (the dict's other entries shared)."""
    if name not in CORRUPTIONS:
        raise ValueError(f"unknown corruption {name!r}; valid: {', '.join(CORRUPTIONS)}")
    agent, wrist = CORRUPTIONS[name]
    out = dict(obs)
    for key, fn in ((K.IMAGE, agent), (K.WRIST_IMAGE, wrist)):
        if fn is not None and key in obs:
            out[key] = np.clip(np.rint(fn(np.asarray(obs[key]))), 0, 255).astype(np.uint8)
    return out


class CorruptedView:
    """Wraps a policy: it sees every observation through corruption ``name``; the policy interface
    (``infer``, ``reset``) is unchanged."""

    def __init__(self, policy, name: str):
        if name not in CORRUPTIONS:
            raise ValueError(f"unknown corruption {name!r}; valid: {', '.join(CORRUPTIONS)}")
        self.policy, self.name = policy, name
        self.reads_pixels = reads_pixels(policy)

    def infer(self, obs: dict) -> dict:
        return self.policy.infer(corrupt(obs, self.name))

    def reset(self) -> None:
        self.policy.reset()
