"""``learned`` / ``learned:PATH``: a small model we train ourselves finds the two centers in the agentview.

The paper reads c_hat from the simulator in simulation and from SAM 3 masks on the robot; its
future work names learned online localization. This localizer needs neither the simulator's state
nor a segmenter: a small fully convolutional network looks at the agentview RGB frame and, for
every object category it knows (the ten LIBERO-Object products and the basket), predicts

- a heatmap over the frame whose soft-argmax is the pixel (u, v) where the object's 3D center
  projects (sub-pixel: the expectation of the softmax over the heatmap's cells), and
- the center's height z (m), read from a per-pixel height map weighted by the same softmax.

The target's category comes from the instruction's object (the task's object name), the basket's
is ``basket``. Each center is then lifted to 3D with the camera's calibration, as a calibrated
robot camera would give it (:func:`lift`): the point on the pixel's viewing ray at height z,

    d = R K^-1 [u, v, 1]^T,    c_hat = o + ((z - o_z) / d_z) d,

with o the camera center and R its orientation (OpenCV convention, pixel (j, i) spanning
[j, j+1) x [i, i+1)). Because the ray comes from the calibration of the camera as it is, a moved
camera (LIBERO-Challenge's visual shift, LIBERO-Plus's camera axis) changes the pixels but not
the geometry. The confidence is the softmax mass within one heatmap cell of its peak (lower of
the two centers).

**Depth check** (the target's center only): the heatmap says
*which* pixel, the height head *how high*; the height head does not follow an object into the hand (a carried object at
z = 0.27 m was estimated at 0.08-0.10 m, the point on the ray then lies 27-48 cm beyond it). The
depth map at that pixel (median of its 3 x 3 neighbourhood) gives the visible surface along the
same ray; if the height-lifted point lies more than :data:`DEPTH_GAP_M` behind that surface - no
object here is that deep - the height is wrong, and the center is taken on the ray
:data:`BEHIND_SURFACE_M` behind the surface instead. One more render (the depth) per estimate.

**When it localizes**: every 8 control steps (one policy chunk), like the ``depth`` localizer,
and for the same reason: the grasp guard ("object lifted", Eq. 11) and the transport's drop check
read the object's center, so the estimate must follow the object into the hand. Its training
frames therefore show the arm everywhere an episode takes it (see
:mod:`glovla.localization.frames`). The basket is estimated as often, though the carrying arm
hides part of it: it does not stay put (a carried bottle pushes it, 5-27 cm in ketchup and salad
dressing episodes), and an estimate kept from the episode's start did no better
(``docs/results/localization/learned/``). One extra agentview render per estimate.

Trained by ``glovla localizer train`` (:mod:`glovla.localization.train`) on frames of clean
LIBERO-Object scenes with perturbed layouts and the randomized look (:mod:`glovla.localization.frames`),
with the policies' augmentation recipe without its geometric part (a shifted or turned frame
would no longer match its calibration): ``robust`` by default, the shipped checkpoint's
(photometry, occluders, overlays, blur, noise); ``--augment robust_bg`` also replaces the arena's
pixels on the frames' arena masks. Checkpoints are
``model.safetensors`` + ``config.json`` (never pickle).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from glovla.errors import UserError
from glovla.extras import inference_threads, require
from glovla.io import atomic_path, write_json_atomic
from glovla.localization.base import Estimate, LocalizerSpecError

FORMAT = "glovla-localizer"
FORMAT_VERSION = 1
WEIGHTS = "model.safetensors"
CONFIG = "config.json"
#: a height-lifted center this far (m, along the optical axis) behind the visible surface at its pixel
#: is not believed (no LIBERO-Object product is that deep): the center is put behind the surface
DEPTH_GAP_M = 0.08
#: how far behind the visible surface that center is put, m (about half a product's depth)
BEHIND_SURFACE_M = 0.02
#: the shipped localizer, trained on clean LIBERO-Object frames (``learned`` without a path)
SHIPPED = Path(__file__).resolve().parents[1] / "assets" / "localizer" / "libero_object"


class LocalizerCheckpointError(UserError, ValueError):
    """A localizer checkpoint that cannot be loaded; the message says why."""


# ------------------------------------------------------------------------------------ geometry
def category(object_name: str) -> str:
    """LIBERO's object category of an instance name: ``alphabet_soup_1`` -> ``alphabet_soup``."""
    return re.sub(r"_\d+$", "", str(object_name))


def opencv_frame(sim, camera: str, size: int) -> np.ndarray:
    """The camera's RGB frame (S, S, 3) uint8 in OpenCV's orientation, through the scene's render path."""
    return np.ascontiguousarray(sim.render(camera, size)[:, ::-1])


def lift(uv: np.ndarray, z: np.ndarray, k: np.ndarray, cam_to_world: np.ndarray) -> np.ndarray:
    """World points (..., 3) m on the viewing rays of pixels ``uv`` (..., 2) at heights ``z`` (...) m.

    ``k`` (3, 3) and ``cam_to_world`` (4, 4) in OpenCV's convention (see the module docstring).
    A ray parallel to the floor has no such point; its result is not finite.
    """
    uv = np.asarray(uv, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    pix = np.concatenate([uv, np.ones(uv.shape[:-1] + (1,))], axis=-1)
    d = pix @ (cam_to_world[:3, :3] @ np.linalg.inv(k)).T
    o = cam_to_world[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (z - o[2]) / d[..., 2]
        return o + s[..., None] * d


def _lift_torch(uv, z, k, cam_to_world):
    """:func:`lift` batched in torch: uv (B, C, 2), z (B, C), k (B, 3, 3), cam_to_world (B, 4, 4)."""
    torch = require("torch")
    pix = torch.cat([uv, torch.ones_like(uv[..., :1])], dim=-1)
    m = cam_to_world[:, :3, :3] @ torch.linalg.inv(k)
    d = torch.einsum("bij,bcj->bci", m, pix)
    o = cam_to_world[:, None, :3, 3]
    s = (z - o[..., 2]) / d[..., 2]
    return o + s[..., None] * d


def depth_checked(center: np.ndarray, uv: np.ndarray, depth: np.ndarray, k: np.ndarray,
                  cam_to_world: np.ndarray) -> np.ndarray:
    """``center`` (3,) m, lifted at pixel ``uv`` (2,), checked against the z-depth map (S, S) m
    (OpenCV orientation) at that pixel: if it lies more than :data:`DEPTH_GAP_M` behind the visible
    surface, the point :data:`BEHIND_SURFACE_M` behind the surface on the same ray instead."""
    h, w = depth.shape
    j = int(np.clip(np.floor(uv[0]), 0, w - 1))
    i = int(np.clip(np.floor(uv[1]), 0, h - 1))
    surface = float(np.median(depth[max(0, i - 1):i + 2, max(0, j - 1):j + 2]))
    world_to_cam = np.linalg.inv(cam_to_world)
    z_cam = float((world_to_cam[:3, :3] @ center + world_to_cam[:3, 3])[2])
    if not np.isfinite(z_cam) or z_cam - surface <= DEPTH_GAP_M:
        return center
    ray = np.linalg.inv(k) @ np.array([uv[0], uv[1], 1.0])  # camera frame, z = 1
    p_cam = ray * (surface + BEHIND_SURFACE_M)
    return cam_to_world[:3, :3] @ p_cam + cam_to_world[:3, 3]


# ------------------------------------------------------------------------------------ the model
def build_model(n_classes: int, width: int = 32):
    """The network: (B, 3, S, S) float in [0, 1] -> heatmap logits and heights, each (B, C, S/4, S/4)."""
    torch = require("torch")
    nn = torch.nn

    def block(cin, cout, k, stride=1, dilation=1):
        return nn.Sequential(nn.Conv2d(cin, cout, k, stride, padding=dilation * (k // 2), dilation=dilation),
                             nn.GroupNorm(8, cout), nn.ReLU(inplace=True))

    w1, w2, w3 = width, 2 * width, 3 * width

    class KeypointNet(nn.Module):
        def __init__(self):
            super().__init__()
            self.n_classes = n_classes
            self.width = width
            self.enc1 = block(5, w1, 5, 2)  # S/2; two coordinate channels are added to RGB
            self.enc2 = block(w1, w2, 3, 2)  # S/4
            self.enc3 = block(w2, w2, 3)
            self.enc4 = block(w2, w3, 3, 2)  # S/8
            self.enc5 = block(w3, w3, 3, dilation=2)
            self.dec = block(w3 + w2, w2, 3)  # S/4
            self.head = nn.Conv2d(w2, 2 * n_classes, 1)

        def forward(self, x):
            b, _, h, w = x.shape
            ys = torch.linspace(-1, 1, h).view(1, 1, h, 1).expand(b, 1, h, w)
            xs = torch.linspace(-1, 1, w).view(1, 1, 1, w).expand(b, 1, h, w)
            f = self.enc3(self.enc2(self.enc1(torch.cat([x, xs, ys], dim=1))))
            g = self.enc5(self.enc4(f))
            g = nn.functional.interpolate(g, size=f.shape[-2:], mode="bilinear", align_corners=False)
            out = self.head(self.dec(torch.cat([g, f], dim=1)))
            return out[:, :n_classes], out[:, n_classes:]

    return KeypointNet()


def decode(logits, heights, size: int, z_mean: float, z_std: float):
    """Heatmap logits and heights (B, C, h, w) -> ``uv`` (B, C, 2) px of an S x S frame, ``z``
    (B, C) m and ``confidence`` (B, C): the softmax mass within one cell of its peak."""
    torch = require("torch")
    b, c, h, w = logits.shape
    p = torch.softmax(logits.reshape(b, c, h * w), dim=-1).reshape(b, c, h, w)
    sy, sx = size / h, size / w
    cy = (torch.arange(h, dtype=p.dtype) + 0.5) * sy
    cx = (torch.arange(w, dtype=p.dtype) + 0.5) * sx
    u = (p.sum(2) * cx).sum(-1)
    v = (p.sum(3) * cy).sum(-1)
    z = z_mean + z_std * (p * heights).sum((2, 3))
    pooled = torch.nn.functional.max_pool2d(p.reshape(b * c, 1, h, w), 3, 1, 1)  # peak's 3x3 box
    conf = torch.nn.functional.avg_pool2d(p.reshape(b * c, 1, h, w), 3, 1, 1, divisor_override=1)
    peak = (pooled == p.reshape(b * c, 1, h, w)).float() * conf
    return torch.stack([u, v], -1), z, peak.reshape(b, c, -1).max(-1).values.clamp(0.0, 1.0)


# ------------------------------------------------------------------------------------ checkpoints
def save_checkpoint(out_dir, model, meta: dict) -> Path:
    """Weights then config, each atomic (config last: a directory with a config is complete)."""
    st = require("safetensors.torch")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().contiguous().cpu() for k, v in model.state_dict().items()}
    with atomic_path(out / WEIGHTS, suffix=".safetensors.tmp") as tmp:
        st.save_file(tensors, str(tmp))
    write_json_atomic(out / CONFIG, {"format": FORMAT, "format_version": FORMAT_VERSION, **meta})
    return out


def load_checkpoint(ckpt_dir):
    """``(model in eval mode, config dict)``; :class:`LocalizerCheckpointError` names what is wrong."""
    path = Path(ckpt_dir)
    cfg_path = path / CONFIG
    if not cfg_path.is_file():
        raise LocalizerCheckpointError(f"{ckpt_dir}: no {CONFIG} (not a localizer checkpoint; "
                                       f"train one with `glovla localizer train --out DIR`)")
    try:
        cfg = json.loads(cfg_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise LocalizerCheckpointError(f"{cfg_path}: not valid JSON ({exc})") from None
    if not isinstance(cfg, dict) or cfg.get("format") != FORMAT:
        raise LocalizerCheckpointError(f"{cfg_path}: format {cfg.get('format') if isinstance(cfg, dict) else None!r}, "
                                       f"expected {FORMAT!r}")
    if cfg.get("format_version") != FORMAT_VERSION:
        raise LocalizerCheckpointError(f"{cfg_path}: format_version {cfg.get('format_version')!r}; this glovla "
                                       f"reads {FORMAT_VERSION}")
    for key in ("classes", "size", "width", "z_mean", "z_std", "camera"):
        if key not in cfg:
            raise LocalizerCheckpointError(f"{cfg_path}: missing {key!r}")
    st = require("safetensors.torch")
    model = build_model(len(cfg["classes"]), int(cfg["width"]))
    try:
        state = st.load_file(str(path / WEIGHTS))
        model.load_state_dict(state)
    except (OSError, RuntimeError, ValueError) as exc:
        raise LocalizerCheckpointError(f"{path / WEIGHTS}: cannot load the weights ({exc})") from None
    model.eval()
    return model, cfg


def predict(model, cfg: dict, images: np.ndarray):
    """Frames (B, S, S, 3) uint8 (OpenCV orientation) -> ``uv`` (B, C, 2) px, ``z`` (B, C) m,
    ``confidence`` (B, C), numpy."""
    torch = require("torch")
    x = torch.from_numpy(np.ascontiguousarray(images)).permute(0, 3, 1, 2).float().div_(255.0)
    with inference_threads(), torch.no_grad():  # one small frame: a second thread costs more than it gives
        logits, heights = model(x)
        uv, z, conf = decode(logits, heights, int(cfg["size"]), float(cfg["z_mean"]), float(cfg["z_std"]))
    return uv.numpy().astype(np.float64), z.numpy().astype(np.float64), conf.numpy().astype(np.float64)


# ------------------------------------------------------------------------------------ the localizer
class LearnedLocalizer:
    """``learned`` (the shipped checkpoint) or ``learned:PATH``; see the module docstring."""

    period = 8  #: control steps between estimates (one policy chunk)

    def __init__(self, path=None):
        self.path = Path(path) if path else SHIPPED
        self.spec = "learned" if path is None else f"learned:{path}"
        self.model, self.cfg = load_checkpoint(self.path)
        self.classes = [str(c) for c in self.cfg["classes"]]

    @classmethod
    def from_spec(cls, spec: str) -> "LearnedLocalizer":
        path = spec.split(":", 1)[1] if ":" in spec else None
        if path is not None and not path:
            raise LocalizerSpecError("localizer 'learned:' needs a checkpoint directory, e.g. learned:runs/localizer")
        return cls(path)

    def reset(self, sim, seed: int) -> None:
        pass

    def class_index(self, object_name: str) -> int:
        cat = category(object_name)
        if cat not in self.classes:
            raise LocalizerSpecError(f"learned localizer {self.path}: knows {self.classes}, not {cat!r} "
                                     f"(train one on frames that show it: glovla localizer train)")
        return self.classes.index(cat)

    def estimate(self, sim) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(centers (2, 3) m: target, basket; confidences (2,); uv (2, 2) px)`` in the current state."""
        size, camera = int(self.cfg["size"]), str(self.cfg["camera"])
        idx = [self.class_index(sim.task.object_name), self.class_index(sim.task.basket_name)]
        uv, z, conf = predict(self.model, self.cfg, opencv_frame(sim, camera, size)[None])
        k, cam_to_world = sim.camera_calibration(camera, size)
        centers = lift(uv[0, idx], z[0, idx], k, cam_to_world)
        # the target only: it is the one that can be carried; the basket never leaves the floor, and
        # the arm carrying the object over it hides it from the camera (its pixel's depth is the arm's)
        centers[0] = depth_checked(centers[0], uv[0, idx[0]], sim.render_depth(camera, size), k, cam_to_world)
        return centers, conf[0, idx], uv[0, idx]

    def localize(self, obs: dict, sim) -> Estimate:
        centers, conf, _ = self.estimate(sim)
        if not np.all(np.isfinite(centers)):
            raise LocalizerCheckpointError(f"learned localizer {self.path}: a viewing ray parallel to the floor "
                                           f"(camera {self.cfg['camera']!r} cannot see the floor?)")
        return Estimate(centers[0], centers[1], float(conf.min()))
