"""Held-out image corruptions (the recipe validation set): literal images in, values checked."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.evaluation.corruptions import CORRUPTIONS, CorruptedView, corrupt
from glovla.evaluation.protocol import plan


def _obs():
    rng = np.random.default_rng(0)
    img = rng.integers(60, 200, (64, 64, 3), dtype=np.uint8)
    return {K.IMAGE: img, K.WRIST_IMAGE: img[::-1].copy(), K.STATE: np.zeros(8), K.PROMPT: "pick up the milk"}


@pytest.mark.parametrize("name", list(CORRUPTIONS))
def test_every_corruption_changes_the_agentview_deterministically(name):
    obs = _obs()
    a, b = corrupt(obs, name), corrupt(obs, name)
    assert a[K.IMAGE].dtype == np.uint8 and a[K.IMAGE].shape == (64, 64, 3)
    assert np.array_equal(a[K.IMAGE], b[K.IMAGE]) and np.array_equal(a[K.WRIST_IMAGE], b[K.WRIST_IMAGE])
    assert np.abs(a[K.IMAGE].astype(int) - obs[K.IMAGE]).mean() > 3
    assert a[K.STATE] is obs[K.STATE] and a[K.PROMPT] == obs[K.PROMPT]
    wrist_changed = not np.array_equal(a[K.WRIST_IMAGE], obs[K.WRIST_IMAGE])
    assert wrist_changed == (name not in ("occlusion", "shift"))  # geometric ones: agentview only


def test_dark_is_a_gain_and_the_input_is_not_modified():
    obs = _obs()
    before = obs[K.IMAGE].copy()
    out = corrupt(obs, "dark")[K.IMAGE].astype(float)
    np.testing.assert_allclose(out, np.rint(before * 0.3), atol=1)
    assert np.array_equal(obs[K.IMAGE], before)


def test_occlusion_covers_a_fifth_of_the_image_top_left():
    out = corrupt(_obs(), "occlusion")[K.IMAGE]
    changed = np.any(out != _obs()[K.IMAGE], axis=2)
    assert changed[:28, :28].mean() > 0.9 and not changed[30:, :].any() and not changed[:, 30:].any()


def test_the_wrapper_shows_the_policy_corrupted_images():
    seen = []

    class Spy:
        def infer(self, obs):
            seen.append(obs[K.IMAGE])
            return {"actions": np.zeros((1, 7))}

        def reset(self):
            seen.append("reset")

    view = CorruptedView(Spy(), "dark")
    obs = _obs()
    view.infer(obs)
    view.reset()
    assert seen[0].mean() < 0.35 * obs[K.IMAGE].mean() and seen[1] == "reset"


def test_plan_names_the_corruption_and_unknown_names_fail():
    jobs = plan(["milk"], 1, 2, "glovla", "oracle", 0, 64, corruption="blur")
    assert all(j["corruption"] == "blur" and j["policy_id"] == "oracle|corruption=blur" for j in jobs)
    assert all(j["corruption"] is None for j in plan(["milk"], 1, 2, "glovla", "oracle", 0, 64))
    with pytest.raises(ValueError, match="unknown corruption"):
        plan(["milk"], 1, 2, "glovla", "oracle", 0, 64, corruption="fog")
    with pytest.raises(ValueError, match="unknown corruption"):
        CorruptedView(None, "fog")


@pytest.mark.sim
def test_eval_with_a_corruption_records_it(tmp_path, capsys):
    import json

    from glovla.cli import main

    assert main(["eval", "--method", "glovla", "--policy", "oracle", "--tasks", "butter", "--runs", "1",
                 "--episodes", "1", "--corruption", "dark", "--out", str(tmp_path), "--json"]) == 0
    (rec,) = [json.loads(x) for x in (tmp_path / "records.jsonl").read_text().splitlines()]
    assert rec["corruption"] == "dark" and rec["policy_id"] == "oracle|corruption=dark" and rec["success"]
    assert rec["render_profile"] == "faithful" and rec["worker_rss_mb"] > 100
    import os
    import time

    assert rec["worker_pid"] == os.getpid()  # --workers 1: this process ran it
    assert 0 < time.time() - rec["finished_unix_s"] < 600
    assert rec["texture_cap_px"] == 2048  # the faithful profile's texture cap (glovla.sim.textures)
