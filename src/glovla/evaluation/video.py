"""Episode videos: agentview frames to an animated GIF (Pillow only; no ffmpeg needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glovla.io import atomic_path


def write_gif(frames, out, fps: int = 20, every: int = 1) -> Path:
    """Write ``frames`` ((T, H, W, 3) uint8) as a looping GIF at ``fps`` (keeping every ``every``-th)."""
    from PIL import Image

    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or len(frames) == 0:
        raise ValueError(f"frames must have shape (T, H, W, 3) with T > 0, got {frames.shape}")
    if not 1 <= fps <= 100:
        raise ValueError(f"fps must be in [1, 100], got {fps}")
    images = [Image.fromarray(f.astype(np.uint8)) for f in frames[::max(1, every)]]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out, suffix=".gif") as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(10, round(1000 / fps * max(1, every))), loop=0)
    return out
