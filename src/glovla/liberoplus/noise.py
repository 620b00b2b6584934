"""The sensor-noise axis: LIBERO-Plus's ImageNet-C-style corruptions of the agentview image.

LIBERO-Plus ("In-depth Robustness Analysis of Vision-Language-Action Models") corrupts the
**agentview image only**, after every ``reset`` and ``step``; the wrist camera
(``robot0_eye_in_hand``) is never touched. A variant names one of 50 noise ids:

| noise id | corruption | severity |
| --- | --- | --- |
| 0 | none (the caller handles it; :func:`noise_kind` rejects it) | - |
| 1-10 | ``motion_blur`` | id |
| 11-20 | ``gaussian_blur`` | id - 10 |
| 21-30 | ``zoom_blur`` | id - 20 |
| 31-40 | ``fog`` | id - 30 |
| 41-50 | ``glass_blur`` | id - 40 |

Source: LIBERO-Plus, ``envs/env_wrapper.py`` (the corruption functions and the id dispatch in
``ControlEnv.step`` / ``reset``). The severity parameters in :data:`SEVERITIES` are that file's
tables; the code here is our own. Upstream renders and corrupts at :data:`UPSTREAM_SIZE` px, and
some constants only make sense there (see fog and glass blur below).

What is exact and what is not, corruption by corruption ("exact" = the same computation, given the
same random numbers). Each result goes back to uint8 the way upstream does: by truncation (so a
blurred constant image can come out 1 grey level lower, as upstream's does), except motion blur,
which is rounded:

* ``gaussian_blur``: exact. Upstream calls ``skimage.filters.gaussian(x / 255, sigma,
  channel_axis=-1)``, which is ``scipy.ndimage.gaussian_filter`` with ``sigma`` on the two spatial
  axes, 0 on the channels, ``mode='nearest'``, ``truncate=4.0``: we call that directly.
* ``zoom_blur``: exact (same float32 arithmetic, same ``scipy.ndimage.zoom(order=1)`` of a centre
  crop). Upstream's crop assumes a square image; ours crops each axis on its own, which is the
  same for square images.
* ``fog``: exact formula and the same diamond-square plasma fractal (map size 256, the table's
  wibble decay), ``x += c0 * plasma``, then ``clip(x * max / (max + c0))``. Upstream slices the
  256 px map to 256 x 256, so it only works at 256 px; we build a map of side ``max(256, next power
  of two >= max(H, W))`` and slice it to ``H x W`` (identical at 256 px).
* ``glass_blur``: exact, including two upstream quirks. (1) Its pixel loop runs over ImageNet's
  224 px square, ``h, w`` from ``224 - d`` down to ``d + 1`` (``d`` = max_delta), so at 256 px
  only that sub-square is shuffled: rows and columns >= ``225 - d`` are never written, and beyond
  another ``int(4 sigma + 0.5)`` px of the second blur the output is the plain double Gaussian
  blur. We keep that (and
  shrink 224 to the image side for images smaller than 224 px, where upstream would index out of
  range). (2) Its "swap" ``x[h, w], x[h', w'] = x[h', w'], x[h, w]`` acts on numpy views, so it
  is a copy: ``x[h, w]`` takes ``x[h', w']`` and ``x[h', w']`` keeps its value. We reproduce that
  copy, in the same sequential order (later pixels read earlier results), but vectorised per row;
  the offsets ``(dx, dy)``, uniform integers in ``[-d, d)``, are drawn for a whole pass at once.
* ``motion_blur``: our reimplementation, not bit-identical. Upstream calls ImageMagick's
  ``MotionBlurImage(radius, sigma, angle)`` (via Wand) with ``angle ~ U(-45, 45)`` deg. We follow
  ImageMagick's algorithm (``MagickCore/effect.c``): ``2 * ceil(radius) + 1`` taps with weights
  ``exp(-i^2 / (2 sigma^2))``, normalised, ``i = 0, 1, ...``; tap ``i`` samples the pixel at the
  integer offset ``(ceil(i cos(angle) - 0.5), ceil(i sin(angle) - 0.5))`` (column, row), i.e. one
  side of the pixel only, with edge clamping (ImageMagick's default virtual pixels). Differences
  left: ImageMagick's 16-bit quantum arithmetic (we round the float sum to the nearest uint8,
  so a value may differ by 1), and upstream's PNG/cv2 round trip, which we skip.

Randomness (the motion-blur angle, the plasma fractal, the glass-blur offsets) comes from the
global numpy RNG upstream; here it comes from the ``rng`` argument, so an episode is reproducible
when the caller seeds it per variant and frame. Same seed, same image -> same output; the random
streams are not those of upstream, so individual frames differ from upstream's.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np
from scipy import ndimage

#: The corruption kinds, in noise-id order (ids 1-10 are the first, 11-20 the second, ...).
NOISE_KINDS: tuple[str, ...] = ("motion_blur", "gaussian_blur", "zoom_blur", "fog", "glass_blur")
#: Side of the image LIBERO-Plus renders and corrupts, px.
UPSTREAM_SIZE = 256
#: Severities per kind (each noise id picks one of them).
SEVERITY_LEVELS = 10
#: The side of ImageNet's images, px: the glass-blur shuffle loop is hard-wired to it upstream.
GLASS_SHUFFLE_SIZE = 224

#: Parameters for severities 1..10 of each kind (LIBERO-Plus, envs/env_wrapper.py):
#:
#: * motion_blur: (radius px, sigma px) of ImageMagick's MotionBlurImage;
#: * gaussian_blur: sigma px;
#: * zoom_blur: (start, stop, step) of ``np.arange``, the zoom factors averaged (kept as upstream's arange
#:   arguments: float steps sometimes reach the stop, e.g. severity 1 is 1.00 .. 1.11, 12 factors);
#: * fog: (strength c0, wibble decay of the plasma fractal);
#: * glass_blur: (sigma px, max_delta px, iterations).
SEVERITIES = MappingProxyType({
    "motion_blur": ((5, 2), (8, 3), (10, 4), (12, 5), (15, 6), (18, 8), (20, 10), (25, 12), (30, 15), (35, 20)),
    "gaussian_blur": (1, 2, 3, 4, 5, 6, 7, 8, 9, 10),
    "zoom_blur": ((1, 1.11, 0.01), (1, 1.16, 0.01), (1, 1.21, 0.02), (1, 1.26, 0.02), (1, 1.31, 0.03),
                  (1, 1.36, 0.01), (1, 1.41, 0.01), (1, 1.46, 0.02), (1, 1.51, 0.02), (1, 1.56, 0.03)),
    "fog": ((0.5, 3), (1.0, 2.8), (1.5, 2.5), (2.0, 2.2), (2.5, 2.0), (3.0, 1.8), (3.5, 1.6), (4.0, 1.5),
            (4.5, 1.4), (5.0, 1.3)),
    "glass_blur": ((0.5, 1, 3), (0.7, 1, 3), (0.9, 2, 3), (1.0, 2, 2), (1.1, 3, 2), (1.3, 3, 2), (1.5, 4, 2),
                   (1.8, 4, 2), (2.2, 5, 1), (2.5, 5, 1)),
})

#: Angle range of the motion blur, deg (uniform).
MOTION_ANGLE_DEG = (-45.0, 45.0)
#: ``truncate`` of skimage's (and so our) Gaussian filter, in sigmas.
GAUSSIAN_TRUNCATE = 4.0
#: Starting amplitude of the plasma fractal's random displacement.
PLASMA_WIBBLE = 100.0


def noise_kind(noise_id: int) -> tuple[str, int]:
    """The corruption and severity of a LIBERO-Plus noise id.

    Args:
        noise_id: 1..50 (0, "no noise", is not a corruption and is rejected too).

    Returns:
        ``(kind, severity)``: kind one of :data:`NOISE_KINDS`, severity 1..10.

    Raises:
        ValueError: ``noise_id`` is not an integer in 1..50.
    """
    top = len(NOISE_KINDS) * SEVERITY_LEVELS
    if isinstance(noise_id, bool) or not isinstance(noise_id, (int, np.integer)) or not 1 <= noise_id <= top:
        raise ValueError(f"noise id must be an integer in 1..{top} (0 means no noise), got {noise_id!r}")
    index, severity = divmod(int(noise_id) - 1, SEVERITY_LEVELS)
    return NOISE_KINDS[index], severity + 1


def corrupt(image: np.ndarray, noise_id: int, rng: np.random.Generator) -> np.ndarray:
    """image: (H, W, 3) uint8 -> (H, W, 3) uint8 corrupted like LIBERO-Plus's noise id.

    Args:
        image: the agentview image, (H, W, 3) uint8 RGB, rows top to bottom; LIBERO-Plus
            corrupts at :data:`UPSTREAM_SIZE` x :data:`UPSTREAM_SIZE`. Not modified.
        noise_id: 1..50 (see the module docstring; 0 is rejected, the caller skips it).
        rng: the source of all randomness (unused by the deterministic Gaussian and zoom blurs).

    Returns:
        A new (H, W, 3) uint8 array.

    Raises:
        ValueError: a bad ``noise_id`` or an image that is not (H, W, 3) uint8.
    """
    kind, severity = noise_kind(noise_id)
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3 or min(image.shape[:2]) < 1:
        raise ValueError(f"image must be (H, W, 3) uint8, got {image.shape} {image.dtype}")
    params = SEVERITIES[kind][severity - 1]
    if kind == "motion_blur":
        radius, sigma = params
        return motion_blur(image, radius, sigma, float(rng.uniform(*MOTION_ANGLE_DEG)))
    if kind == "gaussian_blur":
        return _to_uint8(np.clip(_gaussian(image / 255.0, params), 0, 1) * 255)
    if kind == "zoom_blur":
        return _zoom_blur(image, np.arange(*params))
    if kind == "fog":
        return _fog(image, *params, rng)
    return _glass_blur(image, *params, rng)


# --- motion blur -------------------------------------------------------------------------------


def motion_kernel(radius: float, sigma: float, angle_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """ImageMagick's motion-blur kernel: weights and integer pixel offsets of its taps.

    Args:
        radius: px, > 0; the kernel has ``2 * ceil(radius) + 1`` taps.
        sigma: px, > 0; tap ``i`` weighs ``exp(-i^2 / (2 sigma^2))`` before normalisation.
        angle_deg: direction of the taps, deg, clockwise on screen from +x (columns) toward +y (rows).

    Returns:
        ``(weights, offsets)``: (n,) float64 summing to 1, and (n, 2) int ``(d_row, d_col)``;
        tap 0 is the pixel itself.
    """
    if not radius > 0 or not sigma > 0:
        raise ValueError(f"motion blur needs radius > 0 and sigma > 0, got {radius}, {sigma}")
    n = int(2 * math.ceil(radius) + 1)
    i = np.arange(n, dtype=np.float64)
    weights = np.exp(-(i * i) / (2.0 * sigma * sigma))
    weights /= weights.sum()
    # ImageMagick scales the unit direction by the width and divides it out again; keep its arithmetic.
    along_x = n * math.cos(math.radians(angle_deg))
    along_y = n * math.sin(math.radians(angle_deg))
    norm = math.hypot(along_y, along_x)
    d_col = np.ceil(i * along_x / norm - 0.5).astype(np.int64)
    d_row = np.ceil(i * along_y / norm - 0.5).astype(np.int64)
    return weights, np.stack([d_row, d_col], axis=1)


def motion_blur(image: np.ndarray, radius: float, sigma: float, angle_deg: float) -> np.ndarray:
    """One-sided line blur of an (H, W, C) uint8 image like ImageMagick's MotionBlurImage.

    ``out[r, c] = sum_i w_i * image[clamp(r + d_row_i), clamp(c + d_col_i)]`` with the taps of
    :func:`motion_kernel`, rounded to the nearest uint8. Returns a new (H, W, C) uint8 array.
    """
    weights, offsets = motion_kernel(radius, sigma, angle_deg)
    h, w = image.shape[:2]
    pad = int(np.abs(offsets).max())
    src = np.pad(image.astype(np.float64), ((pad, pad), (pad, pad), (0, 0)), mode="edge")
    out = np.zeros(image.shape, dtype=np.float64)
    for weight, (dr, dc) in zip(weights, offsets):
        out += weight * src[pad + dr:pad + dr + h, pad + dc:pad + dc + w]
    return np.clip(np.floor(out + 0.5), 0, 255).astype(np.uint8)


# --- Gaussian and zoom blur --------------------------------------------------------------------


def _gaussian(x: np.ndarray, sigma: float) -> np.ndarray:
    """skimage.filters.gaussian(x, sigma, channel_axis=-1) on (H, W, C) float64, by scipy."""
    return ndimage.gaussian_filter(x, sigma=(sigma, sigma, 0), mode="nearest", truncate=GAUSSIAN_TRUNCATE)


def _to_uint8(x: np.ndarray) -> np.ndarray:
    """Upstream's final ``astype(np.uint8)`` of a [0, 255] float image: truncation."""
    return x.astype(np.uint8)


def _clipped_zoom(x: np.ndarray, factor: float) -> np.ndarray:
    """Zoom the centre of (H, W, C) ``x`` in by ``factor`` (bilinear) and crop back to (H, W)."""
    h, w = x.shape[:2]
    ch, cw = int(np.ceil(h / float(factor))), int(np.ceil(w / float(factor)))
    top, left = (h - ch) // 2, (w - cw) // 2
    crop = x[top:top + ch, left:left + cw]
    # Channel by channel: the same values as zooming the (h, w, C) crop by (factor, factor, 1) (the
    # channel axis maps onto itself, weight 1), in half the time.
    zoomed = np.stack([ndimage.zoom(crop[..., c], (factor, factor), order=1) for c in range(x.shape[2])], axis=-1)
    top, left = (zoomed.shape[0] - h) // 2, (zoomed.shape[1] - w) // 2
    return zoomed[top:top + h, left:left + w]


def _zoom_blur(image: np.ndarray, factors: np.ndarray) -> np.ndarray:
    """Mean of the image and its centre zooms by each of ``factors``, in float32 as upstream."""
    x = (image / 255.0).astype(np.float32)
    acc = np.zeros_like(x)
    for factor in factors:
        acc += _clipped_zoom(x, factor)
    x = (x + acc) / (len(factors) + 1)
    return _to_uint8(np.clip(x, 0, 1) * 255)


# --- fog ---------------------------------------------------------------------------------------


def plasma_fractal(mapsize: int, wibble_decay: float, rng: np.random.Generator) -> np.ndarray:
    """Diamond-square height map, (mapsize, mapsize) float64 scaled to [0, 1].

    ``mapsize`` must be a power of two. The map wraps around (neighbours are taken modulo the
    side); each new point is the mean of its 4 neighbours plus ``wibble * U(-wibble, wibble)``,
    ``wibble`` starting at :data:`PLASMA_WIBBLE` and divided by ``wibble_decay`` per octave.
    """
    if mapsize < 2 or mapsize & (mapsize - 1):
        raise ValueError(f"plasma map size must be a power of two >= 2, got {mapsize}")
    n = mapsize
    height = np.zeros((n, n), dtype=np.float64)
    wibble = PLASMA_WIBBLE
    step = n
    while step >= 2:
        half = step // 2
        corners = height[0:n:step, 0:n:step]
        # square step: centre of each square of corners
        around = corners + np.roll(corners, -1, axis=0)
        around = around + np.roll(around, -1, axis=1)
        height[half:n:step, half:n:step] = around / 4 + wibble * rng.uniform(-wibble, wibble, around.shape)
        centres = height[half:n:step, half:n:step]
        # diamond step: edge midpoints, from the two centres and the two corners beside them
        on_rows = (centres + np.roll(centres, 1, axis=0)) + (corners + np.roll(corners, -1, axis=1))
        height[0:n:step, half:n:step] = on_rows / 4 + wibble * rng.uniform(-wibble, wibble, on_rows.shape)
        on_cols = (centres + np.roll(centres, 1, axis=1)) + (corners + np.roll(corners, -1, axis=0))
        height[half:n:step, 0:n:step] = on_cols / 4 + wibble * rng.uniform(-wibble, wibble, on_cols.shape)
        step = half
        wibble /= wibble_decay
    height -= height.min()
    return height / height.max()


def _fog(image: np.ndarray, strength: float, wibble_decay: float, rng: np.random.Generator) -> np.ndarray:
    h, w = image.shape[:2]
    mapsize = UPSTREAM_SIZE
    while mapsize < max(h, w):
        mapsize *= 2
    x = image / 255.0
    top = x.max()
    x = x + strength * plasma_fractal(mapsize, wibble_decay, rng)[:h, :w, np.newaxis]
    return _to_uint8(np.clip(x * top / (top + strength), 0, 1) * 255)


# --- glass blur --------------------------------------------------------------------------------


def glass_shuffle_range(size: int, max_delta: int) -> np.ndarray:
    """Indices (rows or columns) the glass-blur shuffle visits, in upstream's (descending) order.

    ``min(224, size) - max_delta`` down to ``max_delta + 1``: only that band is ever written;
    reads reach ``[1, min(224, size) - 1]``.
    """
    return np.arange(min(GLASS_SHUFFLE_SIZE, size) - max_delta, max_delta, -1)


def glass_shuffle_pass(x: np.ndarray, max_delta: int, offsets: np.ndarray) -> None:
    """One pass of upstream's local pixel "swap", in place on (H, W, C) ``x``.

    Sequentially, for ``h`` in ``glass_shuffle_range(H)`` and, inside, ``w`` in
    ``glass_shuffle_range(W)``, with ``(dx, dy) = offsets[i, j]``: ``x[h, w] = x[h + dy, w + dx]``
    (the copy upstream's view "swap" amounts to; see the module docstring).

    Rows are done one at a time (rows above/below are read as they stand at that moment); within
    a row, a pixel that copies from a pixel to its right on the same row, which the loop has just
    rewritten, takes that pixel's new value: those chains are followed by pointer jumping.

    Args:
        x: (H, W, C) array, modified in place.
        max_delta: px, >= 1.
        offsets: (n_rows, n_cols, 2) int ``(dx, dy)`` in ``[-max_delta, max_delta)``, indexed in
            loop order (``offsets[0, 0]`` is for the first pixel visited).
    """
    rows = glass_shuffle_range(x.shape[0], max_delta)
    cols = glass_shuffle_range(x.shape[1], max_delta)
    if offsets.shape != (len(rows), len(cols), 2):
        raise ValueError(f"offsets must be {(len(rows), len(cols), 2)}, got {offsets.shape}")
    if len(rows) == 0 or len(cols) == 0:
        return
    dx, dy = offsets[..., 0], offsets[..., 1]
    position = np.arange(len(cols))
    # Position p holds column cols[p]; column cols[p] + dx sits at position p - dx. It was already
    # rewritten in this row when dx > 0 and it is inside the visited band (p - dx >= 0).
    chained = (dy == 0) & (dx > 0) & (position - dx >= 0)
    source = np.where(chained, position - dx, position)
    while True:  # follow the chains to their first non-chained pixel (at most log2(n_cols) rounds)
        jumped = np.take_along_axis(source, source, axis=1)
        if np.array_equal(jumped, source):
            break
        source = jumped
    src_rows = rows[:, None] + dy
    src_cols = cols[None, :] + dx
    for i, h in enumerate(rows):
        direct = x[src_rows[i], src_cols[i]]  # values as they are before row h is rewritten
        x[h, cols] = direct[source[i]]


def _glass_blur(image: np.ndarray, sigma: float, max_delta: int, iterations: int,
                rng: np.random.Generator) -> np.ndarray:
    x = (_gaussian(image / 255.0, sigma) * 255).astype(np.uint8)
    shape = (len(glass_shuffle_range(x.shape[0], max_delta)), len(glass_shuffle_range(x.shape[1], max_delta)), 2)
    for _ in range(iterations):
        glass_shuffle_pass(x, max_delta, rng.integers(-max_delta, max_delta, size=shape))
    return _to_uint8(np.clip(_gaussian(x / 255.0, sigma), 0, 1) * 255)
