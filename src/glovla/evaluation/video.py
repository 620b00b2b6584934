"""Episode videos: agentview frames to an MP4 (H.264, the format the field shares; extra ``video``,
imageio-ffmpeg's own ffmpeg) or an animated GIF (Pillow only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glovla.io import atomic_path

#: Video formats by file suffix.
FORMATS = ("gif", "mp4")


def _frames(frames, fps: int) -> np.ndarray:
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or len(frames) == 0:
        raise ValueError(f"frames must have shape (T, H, W, 3) with T > 0, got {frames.shape}")
    if not 1 <= fps <= 100:
        raise ValueError(f"fps must be in [1, 100], got {fps}")
    return frames.astype(np.uint8, copy=False)


def write_gif(frames, out, fps: int = 20, every: int = 1) -> Path:
    """Write ``frames`` ((T, H, W, 3) uint8) as a looping GIF at ``fps`` (keeping every ``every``-th)."""
    from PIL import Image

    frames = _frames(frames, fps)
    images = [Image.fromarray(f) for f in frames[::max(1, every)]]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out, suffix=".gif") as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(10, round(1000 / fps * max(1, every))), loop=0)
    return out


def write_mp4(frames, out, fps: int = 20, every: int = 1) -> Path:
    """Write ``frames`` ((T, H, W, 3) uint8) as an H.264 MP4 (yuv420p, playable in browsers) at
    ``fps / every`` frames per second of real time. Frame sides are padded to even numbers."""
    from glovla.extras import require

    ffmpeg = require("imageio_ffmpeg")
    frames = _frames(frames, fps)[::max(1, every)]
    t, h, w, _ = frames.shape
    ph, pw = h + h % 2, w + w % 2  # yuv420p needs even sides
    if (ph, pw) != (h, w):
        frames = np.pad(frames, ((0, 0), (0, ph - h), (0, pw - w), (0, 0)), mode="edge")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out, suffix=".mp4") as tmp:
        writer = ffmpeg.write_frames(str(tmp), (pw, ph), fps=fps / max(1, every), codec="libx264",
                                     pix_fmt_in="rgb24", pix_fmt_out="yuv420p", macro_block_size=1,
                                     quality=None, output_params=["-crf", "23", "-movflags", "+faststart"])
        writer.send(None)
        try:
            for f in frames:
                writer.send(np.ascontiguousarray(f).tobytes())
        finally:
            writer.close()
    return out


def write_video(frames, out, fps: int = 20, every: int = 1) -> Path:
    """``write_mp4`` or ``write_gif`` by the suffix of ``out``."""
    suffix = Path(out).suffix.lower().lstrip(".")
    if suffix == "mp4":
        return write_mp4(frames, out, fps=fps, every=every)
    if suffix == "gif":
        return write_gif(frames, out, fps=fps, every=every)
    raise ValueError(f"{out}: a video file must end in .mp4 or .gif")
