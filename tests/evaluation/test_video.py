"""Episode videos: MP4 (H.264, even sides, frame count and rate kept) and GIF by suffix."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from glovla.evaluation.video import write_video


def _frames(t=12, h=33, w=31):
    f = np.zeros((t, h, w, 3), np.uint8)
    f[..., 0] = (np.arange(t) * 20)[:, None, None]
    return f


def test_mp4_keeps_frames_and_rate_and_pads_odd_sides(tmp_path):
    ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = write_video(_frames(), tmp_path / "ep.mp4", fps=20, every=2)
    probe = subprocess.run([ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(out), "-f", "null", "-"],
                           capture_output=True, text=True).stderr
    assert "h264" in probe and "yuv420p" in probe and "32x34" in probe  # 31 x 33 padded to even sides
    assert "frame=    6" in probe  # every second frame of 12
    assert "10 fps" in probe  # 20 fps / every 2: real time kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ep.mp4"]  # no temporary left


def test_gif_by_suffix_and_a_clear_error_for_others(tmp_path):
    from PIL import Image

    out = write_video(_frames(), tmp_path / "ep.gif", fps=20)
    assert Image.open(out).n_frames == 12
    with pytest.raises(ValueError, match="must end in .mp4 or .gif"):
        write_video(_frames(), tmp_path / "ep.avi")
    with pytest.raises(ValueError, match=r"shape \(T, H, W, 3\)"):
        write_video(np.zeros((0, 8, 8, 3), np.uint8), tmp_path / "none.mp4")
