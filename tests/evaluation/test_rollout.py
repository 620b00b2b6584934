"""`glovla rollout` (one episode with any spec) and the GIF writer."""

import json

import numpy as np
import pytest

from glovla.cli import main
from glovla.evaluation.video import write_gif


def test_write_gif_round_trip(tmp_path):
    from PIL import Image

    frames = np.zeros((6, 8, 10, 3), np.uint8)
    frames[:, :, :5, 0] = 255
    frames[:, 7, 9, 2] = np.arange(6) * 40  # every frame differs (Pillow merges identical ones)
    out = write_gif(frames, tmp_path / "a.gif", fps=10, every=2)
    im = Image.open(out)
    assert im.n_frames == 3 and im.size == (10, 8)
    assert np.asarray(im.convert("RGB"))[0, 0, 0] > 200 and np.asarray(im.convert("RGB"))[0, 9, 0] < 50
    with pytest.raises(ValueError, match="shape"):
        write_gif(np.zeros((3, 8, 8)), tmp_path / "b.gif")
    assert not (tmp_path / "b.gif").exists()


def test_rollout_rejects_bad_specs_and_scenes(capsys):
    assert main(["rollout", "--method", "fullvla", "--policy", "pi0://x", "--task", "butter"]) == 2
    assert "unknown policy spec 'pi0://x'" in capsys.readouterr().err
    assert main(["rollout", "--method", "glovla", "--policy", "oracle", "--task", "butter", "--scene", "fog-2"]) == 2
    assert "unknown scene 'fog-2'" in capsys.readouterr().err


@pytest.mark.sim
def test_rollout_oracle_episode_json_and_video(capsys, tmp_path):
    gif = tmp_path / "ep.gif"
    assert main(["rollout", "--method", "glovla", "--policy", "oracle", "--task", "tomato_sauce", "--init", "2",
                 "--image-size", "64", "--video", str(gif), "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["success"] is True and rec["error"] is None and rec["init_index"] == 2
    assert set(rec["steps_per_mode"]) == {"app", "grasp", "trans", "place"}
    from PIL import Image

    assert Image.open(gif).n_frames == rec["steps"]


@pytest.mark.sim
def test_rollout_against_a_dead_server_is_an_error_not_a_hang(capsys):
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rc = main(["rollout", "--method", "fullvla", "--policy", f"openpi://127.0.0.1:{port}", "--task", "butter",
               "--image-size", "64", "--json"])
    rec = json.loads(capsys.readouterr().out)
    assert rc == 1 and rec["success"] is False
    assert "PolicyConnectionError" in rec["error"]
    assert rec["render_profile"] == "upstream"  # an openpi policy gets LIBERO's reference look
    assert rec["texture_cap_px"] == 2048


@pytest.mark.sim
def test_eval_records_mp4_videos_when_asked(tmp_path, capsys):
    pytest.importorskip("imageio_ffmpeg")
    assert main(["eval", "--method", "glovla", "--policy", "oracle", "--tasks", "ketchup", "--runs", "1",
                 "--episodes", "1", "--image-size", "64", "--videos", "1", "--video-format", "mp4",
                 "--out", str(tmp_path), "--json"]) == 0
    rec = json.loads((tmp_path / "records.jsonl").read_text().splitlines()[0])
    assert rec["video"] == "videos/glovla/clean/ketchup_00.mp4"
    assert (tmp_path / rec["video"]).read_bytes()[4:8] == b"ftyp"  # an MP4 container
