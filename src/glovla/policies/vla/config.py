"""Configs of our small VLA: the network's hyper-parameters and the training recipe.

Plain dataclasses (no torch), so that the command line can build its flags from them and a
checkpoint's config can be read without loading the network.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from types import MappingProxyType

from glovla.constants import POLICY_IMAGE_SIZE


@dataclass(frozen=True)
class AugmentConfig:
    """One augmentation recipe. Ranges ``(low, high)`` are sampled per image; probabilities are per
    image; a range of ``(1.0, 1.0)`` or a probability of 0 turns that part off.

    Units: ``shift_px`` pixels (of the training image size), ``rotate_deg`` degrees, ``hue`` a
    fraction of the hue circle, ``cutout_size`` and ``blur_sigma_px`` relative to / in pixels.
    Brightness, gamma and zoom are sampled log-uniformly (a factor 2 darker is as likely as a
    factor 2 brighter).
    """

    shift_px: int = 4  #: random shift: edge-pad by this many pixels and crop back
    rotate_deg: float = 0.0  #: largest rotation, degrees (uniform in +-)
    zoom: tuple[float, float] = (1.0, 1.0)  #: zoom factor range (> 1 magnifies)
    p_cutout: float = 0.0  #: probability of each of ``cutout_max`` textured occluder slots
    cutout_max: int = 2
    cutout_size: tuple[float, float] = (0.1, 0.3)  #: occluder side / image side
    p_overlay: float = 0.0  #: probability of a texture overlay
    overlay_alpha: tuple[float, float] = (0.1, 0.4)  #: overlay weight x' = (1 - a) x + a tex
    p_photometric: float = 0.0  #: probability that the photometric jitter below applies at all
    brightness: tuple[float, float] = (1.0, 1.0)  #: multiplicative gain
    contrast: tuple[float, float] = (1.0, 1.0)  #: around the image's mean gray
    saturation: tuple[float, float] = (1.0, 1.0)  #: 0 = gray, 1 = unchanged
    hue: float = 0.0  #: largest hue rotation, fraction of the circle (uniform in +-)
    gamma: tuple[float, float] = (1.0, 1.0)  #: x' = x ** gamma
    tint: float = 0.0  #: largest per-channel gain deviation (gain in 1 +- tint)
    p_blur: float = 0.0
    blur_sigma_px: tuple[float, float] = (0.4, 1.2)
    noise_std: float = 0.0  #: largest std of additive Gaussian noise (uniform in [0, noise_std])
    #: probability that an image's arena (floor, walls, sky; the file's background masks) is
    #: replaced by a procedural texture, shaded by the image's own light (needs ``glovla demos masks``)
    p_background: float = 0.0
    background_alpha: tuple[float, float] = (0.7, 1.0)  #: texture weight over the arena x' = (1 - a) x + a tex

    def __post_init__(self):
        if self.shift_px < 0 or self.cutout_max < 0:
            raise ValueError(f"shift_px and cutout_max must be >= 0, got {self.shift_px}, {self.cutout_max}")
        for name in ("p_cutout", "p_overlay", "p_photometric", "p_blur", "p_background"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"AugmentConfig.{name} must be a probability in [0, 1], got {p}")
        for name in ("zoom", "cutout_size", "overlay_alpha", "brightness", "contrast", "saturation",
                     "gamma", "blur_sigma_px", "background_alpha"):
            lo, hi = getattr(self, name)
            if not (0.0 <= lo <= hi):
                raise ValueError(f"AugmentConfig.{name} must be a range 0 <= low <= high, got {(lo, hi)}")
        for name in ("zoom", "brightness", "gamma"):
            if getattr(self, name)[0] <= 0.0:
                raise ValueError(f"AugmentConfig.{name} is sampled log-uniformly: its low end must be > 0")
        if self.overlay_alpha[1] > 1.0 or self.cutout_size[1] > 1.0 or self.background_alpha[1] > 1.0:
            raise ValueError("AugmentConfig.overlay_alpha, background_alpha and cutout_size must lie in [0, 1]")
        for name in ("rotate_deg", "hue", "tint", "noise_std"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"AugmentConfig.{name} must be >= 0, got {getattr(self, name)}")

    @property
    def needs_masks(self) -> bool:
        """True when the recipe replaces backgrounds, so its training data must carry masks."""
        return self.p_background > 0.0

    @property
    def shift_only(self) -> bool:
        """True when nothing but the random shift is on (the first recipe)."""
        return self == AugmentConfig(shift_px=self.shift_px)

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> "AugmentConfig":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown augmentation settings {unknown}; valid: {sorted(known)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})

    def with_overrides(self, pairs) -> "AugmentConfig":
        """``["brightness=0.5,2", "p_blur=0"]`` -> a copy with those fields replaced."""
        types = {f.name: f.type for f in fields(self)}
        changes = {}
        for pair in pairs:
            name, sep, value = pair.partition("=")
            if not sep or name not in types:
                raise ValueError(f"augmentation override {pair!r}: expected NAME=VALUE "
                                 f"with NAME one of {sorted(types)}")
            cur = getattr(self, name)
            try:
                if isinstance(cur, tuple):
                    parts = [float(v) for v in value.split(",")]
                    if len(parts) != 2:
                        raise ValueError
                    changes[name] = tuple(parts)
                else:
                    changes[name] = type(cur)(value)
            except ValueError:
                want = "two numbers LOW,HIGH" if isinstance(cur, tuple) else type(cur).__name__
                raise ValueError(f"augmentation override {pair!r}: {name} takes {want}") from None
        return replace(self, **changes)


#: The named recipes. ``plain`` is the first recipe (random shift only). ``robust`` adds the rest;
#: its ranges start from the field's recipes (LIBERO's BC color jitter 0.3, openpi's crop + 5 deg
#: rotation + brightness 0.3 / contrast 0.4 / saturation 0.5, random erasing, SODA overlays) and
#: widen the photometric ones to a factor 2.5 in brightness either way and a 2x gamma.
#: ``robust_bg`` is ``robust`` plus background replacement on half the images (green-screen-style
#: scene augmentation, with procedural textures and the demos' own segmentation masks).
_ROBUST = dict(
    shift_px=4, rotate_deg=5.0, zoom=(0.92, 1.1),
    p_cutout=0.35, cutout_max=2, cutout_size=(0.1, 0.3),
    p_overlay=0.25, overlay_alpha=(0.1, 0.35),
    p_photometric=0.9, brightness=(0.4, 2.5), contrast=(0.6, 1.5), saturation=(0.3, 1.7),
    hue=0.08, gamma=(0.6, 1.7), tint=0.25,
    p_blur=0.2, blur_sigma_px=(0.4, 1.2), noise_std=0.03,
)
PRESETS = MappingProxyType({
    "plain": AugmentConfig(),
    "robust": AugmentConfig(**_ROBUST),
    "robust_bg": AugmentConfig(**_ROBUST, p_background=0.5, background_alpha=(0.7, 1.0)),
})


def get_preset(name: str) -> AugmentConfig:
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown augmentation recipe {name!r}; valid: {sorted(PRESETS)}") from None


# ------------------------------------------------------------------------------ numpy: the shift

#: How the 8D state (eef position 3 m, axis-angle 3 rad, fingers 2 m) enters the network, and the
#: feature size D of each.
STATE_FEATURES = {"axis_angle": 8, "rot6d": 11}


#: Input normalizations of the camera images (see :attr:`ModelConfig.image_norm`).
IMAGE_NORMS = ("affine", "instance")
#: The two cameras, in the order of the network's feature vector.
CAMERAS = ("agentview", "wrist")
#: Image encoders of a camera branch (see :attr:`ModelConfig.encoder`).
ENCODERS = ("cnn", "efficientnet_lite0")


@dataclass(frozen=True)
class ModelConfig:
    """Hyper-parameters of :class:`SmallVLA` (they travel with the checkpoint)."""

    image_size: int = POLICY_IMAGE_SIZE  #: side of the square input images, pixels
    horizon: int = 10  #: H, actions per chunk
    state_dim: int = 8  #: the raw state the policy receives
    #: a :data:`STATE_FEATURES` key; checkpoints written before this field read as ``axis_angle``
    state_features: str = "rot6d"
    action_dim: int = 7
    channels: tuple[int, ...] = (32, 64, 64, 64)
    feat_dim: int = 256  #: per-camera feature size
    lang_buckets: int = 1024  #: hashed vocabulary size
    lang_dim: int = 64
    max_tokens: int = 16
    hidden: int = 512
    #: how each image enters its CNN: ``affine`` maps [0, 1] to [-1, 1] (all checkpoints before
    #: this field); ``instance`` standardizes each image per channel (mean 0, std 1), which makes
    #: the network blind to a global per-channel gain and offset (brightness, tint, contrast)
    image_norm: str = "affine"
    #: cameras the network looks at, a subset of ``("agentview", "wrist")``; ``("wrist",)`` is the
    #: wrist-only variant for local policies (the wrist camera moves with the hand, not with a
    #: shifted scene camera). The policy interface still carries both images.
    cameras: tuple[str, ...] = ("agentview", "wrist")
    #: each camera branch's image encoder: ``cnn``, our 4-layer CNN learned from the demos (all
    #: checkpoints before this field); ``efficientnet_lite0``, a frozen ImageNet-pretrained trunk
    #: (:mod:`glovla.policies.vla.encoders`, extra ``encoder``) with a learned layer on top
    encoder: str = "cnn"

    def __post_init__(self):
        if self.image_size % 16 != 0 or self.image_size < 32:
            raise ValueError(f"image_size must be a multiple of 16 and >= 32, got {self.image_size}")
        if self.horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {self.horizon}")
        if len(self.channels) != 4:
            raise ValueError(f"channels must list 4 conv widths, got {self.channels}")
        if self.state_features not in STATE_FEATURES:
            raise ValueError(f"state_features must be one of {sorted(STATE_FEATURES)}, got {self.state_features!r}")
        if not self.cameras or len(set(self.cameras)) != len(self.cameras) or not set(self.cameras) <= set(CAMERAS):
            raise ValueError(f"cameras must be a non-empty subset of {list(CAMERAS)}, got {self.cameras!r}")
        if self.image_norm not in IMAGE_NORMS:
            raise ValueError(f"image_norm must be one of {list(IMAGE_NORMS)}, got {self.image_norm!r}")
        if self.encoder not in ENCODERS:
            raise ValueError(f"encoder must be one of {list(ENCODERS)}, got {self.encoder!r}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["channels"] = list(self.channels)
        d["cameras"] = list(self.cameras)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ModelConfig":
        d = dict(d)
        d["channels"] = tuple(d["channels"])
        d["cameras"] = tuple(d.get("cameras", CAMERAS))
        d.setdefault("state_features", "axis_angle")  # written before the field existed
        return cls(**d)



@dataclass(frozen=True)
class TrainConfig:
    """The recipe. Units: steps are optimizer steps; lr per step."""

    steps: int = 3000
    batch_size: int = 64
    lr: float = 3e-4
    warmup: int = 100
    weight_decay: float = 0.0
    #: the image augmentation recipe (stored in the checkpoint's ``train.train_config.augment``)
    augment: AugmentConfig = field(default_factory=lambda: PRESETS["robust"])
    horizon: int = 10
    ckpt_every: int = 500
    seed: int = 0
    threads: int = 0  #: torch threads (0 = leave torch's default)
    #: how the state enters the network (:data:`STATE_FEATURES`);
    #: ``axis_angle`` reproduces checkpoints trained before ``rot6d`` existed
    state_features: str = "rot6d"
    #: :attr:`ModelConfig.image_norm` of the trained network
    image_norm: str = "affine"
    #: :attr:`ModelConfig.cameras` of the trained network
    cameras: tuple[str, ...] = ("agentview", "wrist")
    #: :attr:`ModelConfig.encoder` of the trained network
    encoder: str = "cnn"

    def __post_init__(self):
        for name in ("steps", "batch_size", "horizon", "ckpt_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"TrainConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.state_features not in STATE_FEATURES:
            raise ValueError(f"TrainConfig.state_features must be one of {sorted(STATE_FEATURES)}, "
                             f"got {self.state_features!r}")
        if not isinstance(self.augment, AugmentConfig):
            raise TypeError(f"TrainConfig.augment must be an AugmentConfig, got {type(self.augment).__name__}")

    def to_dict(self) -> dict:
        """JSON-ready (tuples as lists), as stored in checkpoints and compared on resume."""
        d = asdict(self)
        d["augment"] = self.augment.to_dict()
        d["cameras"] = list(self.cameras)
        return d
