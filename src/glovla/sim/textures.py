"""A size cap on the textures a model is built with: less memory, frames within two levels.

A LIBERO-Object model holds ~147 MB of decoded textures (the basket's scan alone is 4096 x 4096,
50 MB as RGB), and Mesa's software GL keeps another copy with mipmaps (~1.8x that as RGBA). A
camera of 64 or 128 px never samples the finest level of the basket's texture: its screen
footprint is far smaller than 4096 texels, so the sampler reads mip level 1 or coarser. Building
the model with that texture halved (a 2 x 2 box mean in linear light, as a mip level is) gives
back the same frames to within 2 of 255 levels, and an evaluation worker ~135 MB less resident
memory (1.60 -> 1.46 GB after a clean build, ``benchmarks/worker_memory.py``).

Measured (``benchmarks/texture_cap.py``: 3 tasks x init states 0-1, the first frame and after 40
steps, both cameras, against an uncapped build): cap 2048 px -> max difference 2 levels, mean 0.01
at 64 px (the same at 128 px), 2.1 % of the agentview pixels and 0.6 % of the wrist's differ at
all. A cap of 1024 px also halves the objects' 2048 px textures, which the cameras do see near
their finest level: max 47 levels, 0.2-0.3 % of the pixels by more than 8, so it is not used.

The cap is part of a rendering profile (:attr:`glovla.sim.render.RenderProfile.max_texture_px`;
``reference`` builds the model unchanged). Only ``type="2d"`` textures read from PNG files are
shrunk, by a power-of-two factor that divides both sides; the shrunk copies are cached on disk,
keyed by the source file's path, size and modification time.

Once a model's textures are in its GL context, the model's own copy of their pixels
(``mjModel.tex_data``) is read by nothing in a rollout: :func:`release_pages` hands those pages
back to the OS, and :meth:`glovla.sim.render.FrameRenderer.release_texture_pixels` reads them back
from the GL context whenever a new context would need them.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

import numpy as np

#: levels of 255: the most a frame of a capped build differs from the uncapped build's (measured, see above)
CAP_TOLERANCE_LEVELS = 2

_TEXTURE_TAG = re.compile(r"<texture\b[^>]*>")
_FILE_ATTR = re.compile(r'\bfile="([^"]+\.png)"', re.IGNORECASE)


def shrink_factor(width: int, height: int, max_px: int) -> int:
    """The smallest power of two ``f`` with ``max(width, height) / f <= max_px`` that divides both
    sides; 1 when the texture is within the cap or no such factor divides it."""
    if max_px < 1:
        raise ValueError(f"max_px must be >= 1, got {max_px}")
    f = 1
    while max(width, height) / f > max_px:
        f *= 2
        if width % f or height % f:
            return 1
    return f


def srgb_to_linear(v: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] -> linear light (IEC 61966-2-1)."""
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(v: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] -> sRGB-encoded values in [0, 1]."""
    return np.where(v <= 0.0031308, v * 12.92, 1.055 * np.power(np.clip(v, 0.0, None), 1 / 2.4) - 0.055)


def box_downscale(img: np.ndarray, factor: int) -> np.ndarray:
    """(H, W, C) uint8 -> (H / factor, W / factor, C) uint8: the mean of each factor x factor block
    taken in linear light (how a GL driver builds the mip levels of an sRGB texture)."""
    h, w = img.shape[:2]
    if h % factor or w % factor:
        raise ValueError(f"factor {factor} does not divide the image size {w} x {h}")
    if factor == 1:
        return img.copy()
    lin = srgb_to_linear(img.astype(np.float64) / 255.0)
    lin = lin.reshape(h // factor, factor, w // factor, factor, -1).mean(axis=(1, 3))
    return np.clip(np.rint(linear_to_srgb(lin) * 255.0), 0, 255).astype(np.uint8)


def capped_texture(path: str, max_px: int, cache_dir: str | Path) -> str:
    """The path of ``path``'s PNG within ``max_px`` (a cached, shrunk copy) or ``path`` itself."""
    from PIL import Image

    from glovla.io import atomic_path

    src = Path(path)
    try:
        st = src.stat()
    except OSError:
        return path  # MuJoCo's compiler reports a missing file in its own words
    key = hashlib.sha1(f"{src.resolve()}|{st.st_size}|{st.st_mtime_ns}|{max_px}".encode()).hexdigest()[:16]
    out = Path(cache_dir) / f"{src.stem}-{key}.png"
    if out.is_file():
        return str(out)
    with Image.open(src) as im:
        w, h = im.size
        f = shrink_factor(w, h, max_px)
        if f == 1 or im.mode not in ("RGB", "RGBA", "L"):
            return path
        mode = im.mode
        img = np.asarray(im)
    small = box_downscale(img[..., None] if img.ndim == 2 else img, f)
    small = small[..., 0] if mode == "L" else small
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        Image.fromarray(small, mode=mode).save(tmp, format="PNG")
    return str(out)


def cap_textures_in_xml(xml: str, max_px: int, cache_dir: str | Path) -> str:
    """``xml`` with every 2D PNG texture's ``file`` pointing at its copy within ``max_px``."""

    def tag(m: re.Match) -> str:
        text = m.group(0)
        if 'type="2d"' not in text:
            return text
        return _FILE_ATTR.sub(lambda f: f'file="{capped_texture(f.group(1), max_px, cache_dir)}"', text)

    return _TEXTURE_TAG.sub(tag, xml)


def default_cache_dir() -> str:
    """Where shrunk textures are kept: beside our LIBERO config (see ``glovla.sim.libero_setup``)."""
    from glovla.sim.libero_setup import cache_dir

    return os.path.join(cache_dir(), "textures")


# ------------------------------------------------------------------ the model's copy, once uploaded
#: MuJoCo's ``mjtTexture`` value of a 2D texture: the only kind whose model pixels are released
TEXTURE_2D = 0
_MADV_DONTNEED = 4  # Linux's madvise(2) advice value


def release_pages(arr: np.ndarray) -> int:
    """Give the whole memory pages inside ``arr``'s bytes back to the OS; returns the bytes given.

    ``arr`` must be a C-contiguous view of private anonymous memory (a NumPy or MuJoCo buffer).
    After ``madvise(MADV_DONTNEED)`` those pages read as zeros and are resident again only once
    written; the partial pages at either end keep their bytes. On systems without Linux's madvise
    nothing is released and 0 is returned.
    """
    import ctypes
    import mmap
    import sys

    if not arr.flags.c_contiguous:
        raise ValueError("release_pages needs a C-contiguous array")
    if not sys.platform.startswith("linux") or arr.nbytes == 0:
        return 0
    page = mmap.PAGESIZE
    start = arr.ctypes.data
    lo = -(-start // page) * page
    hi = (start + arr.nbytes) // page * page
    if hi <= lo:
        return 0
    libc = ctypes.CDLL(None, use_errno=True)
    libc.madvise.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
    if libc.madvise(ctypes.c_void_p(lo), ctypes.c_size_t(hi - lo), _MADV_DONTNEED) != 0:
        raise OSError(ctypes.get_errno(), "madvise(MADV_DONTNEED) failed")
    return hi - lo
