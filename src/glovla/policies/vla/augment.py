"""Training-time image augmentation for the small VLA: one recipe for FullVLA, grasp and place.

The paper's local policies (pi0, pi0.5, GR00T) bring their visual robustness from large-scale
pretraining; ours are trained from scratch on a few hundred scripted demos, so what robustness they
have comes from here. The recipe randomizes, independently per image and per camera:

- **background** (``robust_bg`` only): the arena's pixels - floor, walls, sky, as the demo file's
  segmentation masks mark them (``glovla demos masks``) - replaced by a procedural texture shaded
  by the image's own smoothed light, so shadows stay (green-screen-style scene augmentation);
- **geometry**: a random shift (edge-pad and crop, DrQ), then a small rotation and zoom;
- **occluders**: rectangles filled with procedural textures (cut-outs, as in random erasing, but
  textured so that they look like unknown objects rather than black holes);
- **overlay**: a procedural texture blended over the whole image (SODA/SVEA-style random overlay,
  with generated textures instead of a downloaded image set);
- **photometry**: brightness, contrast, saturation, hue, gamma and a per-channel gain (tint), wide
  enough to cover a much darker or brighter scene than LeRobot's or openpi's jitter does;
- **sensor**: Gaussian blur and additive noise.

Textures are generated from the same seeded generator (smooth value noise, stripes, checkers);
nothing is read from disk. The simulator scenes used for evaluation (LIBERO-Challenge) play no
part in these ranges.

Images are (B, 3, S, S) float tensors in [0, 1]; every function returns a new tensor in [0, 1].
The random shift stays the numpy code of the first recipe (:func:`shift`), so the ``plain`` preset
reproduces checkpoints trained before this module existed batch for batch.
"""

from __future__ import annotations

import math

import numpy as np

from glovla.extras import require
from glovla.policies.vla.config import PRESETS, AugmentConfig, get_preset  # noqa: F401 (re-exported)

torch = require("torch")
F = torch.nn.functional


def shift(imgs: np.ndarray, rng: np.random.Generator, pad: int) -> np.ndarray:
    """Random-shift augmentation: edge-pad by ``pad`` and crop back, per image. (B, S, S, 3) uint8."""
    if pad <= 0:
        return imgs
    b, s = imgs.shape[0], imgs.shape[1]
    padded = np.pad(imgs, ((0, 0), (pad, pad), (pad, pad), (0, 0)), mode="edge")
    ox, oy = rng.integers(0, 2 * pad + 1, size=(2, b))
    return np.stack([padded[i, oy[i]:oy[i] + s, ox[i]:ox[i] + s] for i in range(b)])


# ------------------------------------------------------------------------------ torch: the rest
def _uniform(gen, n, lo, hi):
    return lo + (hi - lo) * torch.rand(n, generator=gen)


def _log_uniform(gen, n, lo, hi):
    return torch.exp(_uniform(gen, n, math.log(lo), math.log(hi)))


def procedural_textures(n: int, size: int, gen) -> "torch.Tensor":
    """``n`` random textures (n, 3, size, size) in [0, 1]: smooth value noise, stripes or checkers
    (a third each on average), with random colours, frequencies and orientations.

    Every random number is drawn for every texture, in one fixed order, before any is drawn; each
    texture's pixels are then computed for its own kind only (the same values as computing all
    three kinds and picking one, at ~2.4x less cost)."""
    ys, xs = torch.meshgrid(torch.linspace(0, 1, size), torch.linspace(0, 1, size), indexing="ij")
    # value noise: a random 2..8 cell grid per texture, bilinearly upsampled
    cells = int(torch.randint(2, 9, (1,), generator=gen))
    grid = torch.rand(n, 3, cells, cells, generator=gen)
    # stripes and checkers between two random colours
    theta = _uniform(gen, n, 0.0, math.pi)[:, None, None]
    freq = _uniform(gen, n, 2.0, 12.0)[:, None, None]
    phase = _uniform(gen, n, 0.0, 2 * math.pi)[:, None, None]
    c0, c1 = torch.rand(n, 3, 1, 1, generator=gen), torch.rand(n, 3, 1, 1, generator=gen)
    kind = torch.randint(0, 3, (n,), generator=gen)  # 0 noise, 1 stripes, 2 checkers
    tex = torch.empty(n, 3, size, size)
    noise = torch.nonzero(kind == 0).flatten()
    if len(noise):
        tex[noise] = F.interpolate(grid[noise], size=(size, size), mode="bilinear", align_corners=True)
    for k in (1, 2):
        idx = torch.nonzero(kind == k).flatten()
        if len(idx) == 0:
            continue
        th, fr, ph = theta[idx], freq[idx], phase[idx]
        u = xs[None] * torch.cos(th) + ys[None] * torch.sin(th)
        if k == 1:
            two_tone = 0.5 + 0.5 * torch.sin(2 * math.pi * fr * u + ph)
        else:
            v = -xs[None] * torch.sin(th) + ys[None] * torch.cos(th)
            two_tone = (torch.sign(torch.sin(2 * math.pi * fr * u + ph) * torch.sin(2 * math.pi * fr * v)) + 1) / 2
        tex[idx] = c0[idx] + (c1[idx] - c0[idx]) * two_tone[:, None]
    return tex.clamp(0.0, 1.0)


def _affine(x, gen, rotate_deg: float, zoom):
    b = x.shape[0]
    ang = _uniform(gen, b, -rotate_deg, rotate_deg) * (math.pi / 180.0)
    z = _log_uniform(gen, b, *zoom)
    cos, sin = torch.cos(ang) / z, torch.sin(ang) / z
    theta = torch.stack([torch.stack([cos, -sin, torch.zeros(b)], 1), torch.stack([sin, cos, torch.zeros(b)], 1)], 1)
    grid = F.affine_grid(theta, list(x.shape), align_corners=False)
    return F.grid_sample(x, grid, mode="bilinear", padding_mode="border", align_corners=False)


def _cutout(x, gen, p: float, slots: int, side):
    b, _, s, _ = x.shape
    ys = torch.arange(s).view(1, s, 1)
    xs = torch.arange(s).view(1, 1, s)
    x = x.clone()
    for _ in range(slots):
        idx = torch.nonzero(torch.rand(b, generator=gen) < p).flatten()
        n = len(idx)
        if n == 0:
            continue
        h = (_uniform(gen, n, *side) * s).round().clamp(min=1)
        w = (_uniform(gen, n, *side) * s).round().clamp(min=1)
        y0 = (torch.rand(n, generator=gen) * (s - h + 1)).floor()
        x0 = (torch.rand(n, generator=gen) * (s - w + 1)).floor()
        m = ((ys >= y0.view(n, 1, 1)) & (ys < (y0 + h).view(n, 1, 1))
             & (xs >= x0.view(n, 1, 1)) & (xs < (x0 + w).view(n, 1, 1)))
        x[idx] = torch.where(m[:, None], procedural_textures(n, s, gen), x[idx])
    return x


def _overlay(x, gen, p: float, alpha):
    b = x.shape[0]
    idx = torch.nonzero(torch.rand(b, generator=gen) < p).flatten()
    if len(idx) == 0:
        return x
    a = _uniform(gen, len(idx), *alpha).view(-1, 1, 1, 1)
    x = x.clone()
    x[idx] = (1.0 - a) * x[idx] + a * procedural_textures(len(idx), x.shape[-1], gen)
    return x


_GRAY = (0.299, 0.587, 0.114)  # ITU-R BT.601 luma weights
_RGB2YIQ = ((0.299, 0.587, 0.114), (0.596, -0.274, -0.322), (0.211, -0.523, 0.312))


def gray(x):
    """(B, 3, S, S) -> (B, 1, S, S) luma."""
    w = torch.tensor(_GRAY).view(1, 3, 1, 1)
    return (x * w).sum(1, keepdim=True)


def rotate_hue(x, turns):
    """Rotate the hue of each image by ``turns`` (B,) of the circle, in YIQ space (luma kept)."""
    t = torch.tensor(_RGB2YIQ)
    ang = 2 * math.pi * turns
    c, s = torch.cos(ang), torch.sin(ang)
    rot = torch.zeros(len(turns), 3, 3)
    rot[:, 0, 0] = 1.0
    rot[:, 1, 1], rot[:, 1, 2], rot[:, 2, 1], rot[:, 2, 2] = c, -s, s, c
    m = torch.linalg.inv(t) @ rot @ t  # (B, 3, 3)
    return torch.einsum("bij,bjhw->bihw", m, x)


def _background(x, mask, gen, p: float, alpha):
    """Replace the arena of each image (``mask`` (B, 1, S, S) float, 1 = arena) by a procedural
    texture with probability ``p``: x' = (1 - a) x + a * tex * shade on the arena, the rest kept.
    ``shade`` is the image's luma, box-blurred over 7 px and divided by its mean over the arena
    (clamped to [0, 2]), so the robot's shadow and the light's falloff carry over to the texture."""
    b, _, s, _ = x.shape
    idx = torch.nonzero(torch.rand(b, generator=gen) < p).flatten()
    n = len(idx)
    if n == 0:
        return x
    m = mask[idx]
    lum = F.avg_pool2d(gray(x[idx]), 7, stride=1, padding=3, count_include_pad=False)
    ref = (lum * m).sum(dim=(2, 3), keepdim=True) / m.sum(dim=(2, 3), keepdim=True).clamp(min=1.0)
    shade = (lum / ref.clamp(min=1e-3)).clamp(0.0, 2.0)
    a = _uniform(gen, n, *alpha).view(n, 1, 1, 1)
    tex = (procedural_textures(n, s, gen) * shade).clamp(0.0, 1.0)
    x = x.clone()
    x[idx] = torch.where(m > 0.5, (1.0 - a) * x[idx] + a * tex, x[idx])
    return x


def _photometric(x, gen, c: AugmentConfig):
    b = x.shape[0]
    on = torch.rand(b, generator=gen) < c.p_photometric
    view = lambda v: torch.where(on, v, torch.ones_like(v)).view(b, 1, 1, 1)  # noqa: E731
    y = x * view(_log_uniform(gen, b, *c.brightness))
    mean = gray(y).mean(dim=(2, 3), keepdim=True)
    y = (y - mean) * view(_uniform(gen, b, *c.contrast)) + mean
    g = gray(y)
    y = (g + (y - g) * view(_uniform(gen, b, *c.saturation))).clamp(0.0, 1.0)
    if c.hue > 0:
        y = rotate_hue(y, torch.where(on, _uniform(gen, b, -c.hue, c.hue), torch.zeros(b)))
    y = y.clamp(1e-6, 1.0) ** view(_log_uniform(gen, b, *c.gamma))
    gains = 1.0 + _uniform(gen, 3 * b, -c.tint, c.tint).view(b, 3, 1, 1)
    y = y * torch.where(on.view(b, 1, 1, 1), gains, torch.ones_like(gains))
    return y.clamp(0.0, 1.0)


def _blur(x, gen, p: float, sigma):
    b, ch, s, _ = x.shape
    idx = torch.nonzero(torch.rand(b, generator=gen) < p).flatten()
    n = len(idx)
    if n == 0:
        return x
    sig = _uniform(gen, n, *sigma)
    r = max(1, math.ceil(2 * sigma[1]))
    k = torch.exp(-0.5 * (torch.arange(-r, r + 1).float()[None] / sig[:, None]) ** 2)
    k = k / k.sum(1, keepdim=True)  # (n, 2r+1) separable Gaussian
    k = k.repeat_interleave(ch, 0)  # one kernel per (image, channel)
    y = F.pad(x[idx].reshape(1, n * ch, s, s), (r, r, r, r), mode="replicate")
    y = F.conv2d(y, k.view(n * ch, 1, 1, -1), groups=n * ch)
    y = F.conv2d(y, k.view(n * ch, 1, -1, 1), groups=n * ch).view(n, ch, s, s)
    x = x.clone()
    x[idx] = y
    return x


def augment(x, gen, c: AugmentConfig, mask=None):
    """Everything but the shift, in the order background, geometry, occluders, overlay,
    photometry, blur, noise.

    Args:
        x: (B, 3, S, S) float in [0, 1] (not modified).
        gen: a seeded ``torch.Generator``; the same seed gives the same batch.
        c: the recipe.
        mask: (B, 1, S, S) float, 1 on the arena; needed when ``c.p_background > 0``.
    Returns:
        (B, 3, S, S) float in [0, 1].
    """
    if c.p_background > 0:
        if mask is None:
            raise ValueError("this recipe replaces backgrounds (p_background > 0): pass the images' masks")
        x = _background(x, mask, gen, c.p_background, c.background_alpha)
    if c.rotate_deg > 0 or c.zoom != (1.0, 1.0):
        x = _affine(x, gen, c.rotate_deg, c.zoom)
    if c.p_cutout > 0 and c.cutout_max > 0:
        x = _cutout(x, gen, c.p_cutout, c.cutout_max, c.cutout_size)
    if c.p_overlay > 0:
        x = _overlay(x, gen, c.p_overlay, c.overlay_alpha)
    if c.p_photometric > 0:
        x = _photometric(x, gen, c)
    if c.p_blur > 0:
        x = _blur(x, gen, c.p_blur, c.blur_sigma_px)
    if c.noise_std > 0:
        std = _uniform(gen, x.shape[0], 0.0, c.noise_std).view(-1, 1, 1, 1)
        x = x + std * torch.randn(x.shape, generator=gen)
    return x.clamp(0.0, 1.0)


def to_tensor_images(imgs: np.ndarray):
    """(B, S, S, 3) uint8 -> (B, 3, S, S) float32 in [0, 1]."""
    return torch.from_numpy(np.ascontiguousarray(imgs)).permute(0, 3, 1, 2).float().div_(255.0)


def augment_batch(image: np.ndarray, wrist: np.ndarray, rng: np.random.Generator, recipe: AugmentConfig,
                  masks: tuple[np.ndarray, np.ndarray] | None = None):
    """Both cameras' (B, S, S, 3) uint8 images -> augmented (B, 3, S, S) float tensors in [0, 1].

    The shift draws from ``rng`` first (so the ``plain`` recipe sees the batches of the first
    recipe); the rest of the recipe draws from a torch generator seeded by ``rng``, per camera.
    ``masks``: the two cameras' (B, S, S) background masks (1 = arena), shifted with their images;
    needed by a recipe that replaces backgrounds, ignored otherwise (the draws do not change).
    """
    bg = [None, None]
    if recipe.needs_masks:
        if masks is None:
            raise ValueError("this recipe replaces backgrounds (p_background > 0): pass the images' masks "
                             "(demo files get them from `glovla demos masks`)")
        both = []
        for imgs, m in zip((image, wrist), masks, strict=True):
            if m.shape != imgs.shape[:3]:
                raise ValueError(f"masks of shape {m.shape} do not match images of shape {imgs.shape}")
            both.append(shift(np.concatenate([imgs, m[..., None].astype(np.uint8)], axis=3), rng, recipe.shift_px))
        image, wrist = both[0][..., :3], both[1][..., :3]
        bg = [torch.from_numpy(np.ascontiguousarray(a[..., 3])).float()[:, None] for a in both]
    else:
        image, wrist = shift(image, rng, recipe.shift_px), shift(wrist, rng, recipe.shift_px)
    img, wri = to_tensor_images(image), to_tensor_images(wrist)
    if not recipe.shift_only:
        gen = torch.Generator().manual_seed(int(rng.integers(0, 2**62)))
        img, wri = augment(img, gen, recipe, bg[0]), augment(wri, gen, recipe, bg[1])
    return img, wri


def preview(image: np.ndarray, wrist: np.ndarray, recipe: AugmentConfig, out_png, samples: int = 7,
            seed: int = 0, masks: tuple[np.ndarray, np.ndarray] | None = None) -> str:
    """Write a PNG grid: per row one frame, first column as recorded, then ``samples`` augmented
    draws, agentview and wrist side by side. ``image``, ``wrist``: (N, S, S, 3) uint8; ``masks``:
    their (N, S, S) background masks (for a recipe that replaces backgrounds)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from glovla.io import atomic_path

    n = len(image)
    rng = np.random.default_rng(seed)
    draws = [augment_batch(image, wrist, rng, recipe, masks=masks) for _ in range(samples)]
    fig, axes = plt.subplots(n, 2 * (samples + 1), figsize=(1.1 * 2 * (samples + 1), 1.15 * n), squeeze=False)
    for r in range(n):
        cols = [(image[r], wrist[r])] + [tuple((d[k][r].permute(1, 2, 0).numpy() * 255).astype(np.uint8)
                                                for k in (0, 1)) for d in draws]
        for c, (a, w) in enumerate(cols):
            for j, im in enumerate((a, w)):
                ax = axes[r, 2 * c + j]
                ax.imshow(im)
                ax.set_xticks([])
                ax.set_yticks([])
                if r == 0:
                    ax.set_title(("recorded" if c == 0 else f"draw {c}") + (" (wrist)" if j else ""), fontsize=6)
    fig.tight_layout(pad=0.2)
    with atomic_path(out_png, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return str(out_png)
