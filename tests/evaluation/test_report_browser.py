"""The HTML report in a real headless browser: tables, plots and video pairs all decode.

Needs Chromium (Debian's ``chromium`` package; ``.ci/run`` installs it); the ``chromium_page``
fixture skips, saying so, on a machine without it.
"""

import re

import numpy as np
import pytest

from glovla.evaluation.protocol import RecordStore
from glovla.evaluation.report import write_report
from glovla.evaluation.video import write_video


def _records(tmp_path, fmt="gif"):
    d = tmp_path / "eval"
    store = RecordStore(d)
    rng = np.random.default_rng(0)
    for scene in (None, "clutter-1", "illumination-2", "hard-03"):
        for method, p in (("fullvla", 0.3), ("glovla", 0.9)):
            for init in range(4):
                rec = {"suite": "libero_object" if scene is None else "libero_challenge", "scene": scene,
                       "task": "ketchup", "init_index": init, "run": 0, "method": method, "policy_id": method,
                       "success": bool(rng.random() < p), "error": None, "policy_queries": 9,
                       "policy_time_s": 0.05, "renders": 18, "steps": 120, "wall_s": 1.5}
                if init == 0:
                    frames = np.zeros((4, 32, 32, 3), np.uint8)
                    frames[:, :, :, 2 if method == "glovla" else 0] = np.arange(4)[:, None, None] * 60
                    rec["video"] = f"videos/{method}/{scene or 'clean'}/ketchup_00.{fmt}"
                    write_video(frames, d / rec["video"])
                store.append(rec)
    return d


def test_report_html_without_a_browser(tmp_path):
    d = _records(tmp_path)
    write_report([d], tmp_path / "rep")
    page = (tmp_path / "rep" / "report.html").read_text()
    assert page.count("<table>") == 5  # Tables I-III, cost, GloVLA failures
    assert page.count("data:image/png;base64,") == 3
    assert page.count("data:image/gif;base64,") == 8  # 4 scenes x (FullVLA | GloVLA)
    assert "Table II" in page and "Table III" in page


def test_report_opens_in_headless_chromium(tmp_path, chromium_page):
    d = _records(tmp_path)
    write_report([d], tmp_path / "rep")
    loaded, page = chromium_page(tmp_path / "rep" / "report.html")
    m = re.fullmatch(r"tables=(\d+) images=(\d+) videos=\d+ broken=(\d+)", loaded)
    assert m, f"the report's load script did not run (mark: {loaded!r})"
    tables, images, broken = map(int, m.groups())
    assert (tables, images, broken) == (5, 3 + 8, 0)
    assert "FullVLA" in page and "GloVLA" in page


def test_mp4_episode_videos_play_in_headless_chromium(tmp_path, chromium_page):
    """MP4 (H.264) pairs embed as <video> and decode in the browser; the GIF path stays as it was."""
    pytest.importorskip("imageio_ffmpeg")
    d = _records(tmp_path, fmt="mp4")
    write_report([d], tmp_path / "rep")
    page = (tmp_path / "rep" / "report.html").read_text()
    assert page.count("data:video/mp4;base64,") == 8 and "data:image/gif" not in page
    loaded, _ = chromium_page(tmp_path / "rep" / "report.html")
    m = re.fullmatch(r"tables=(\d+) images=(\d+) videos=(\d+) broken=(\d+)", loaded)
    assert m, f"the report's load script did not run, or a video never loaded (mark: {loaded!r})"
    assert tuple(map(int, m.groups())) == (5, 3, 8, 0)
