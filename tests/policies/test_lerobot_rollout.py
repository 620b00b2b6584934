"""A real LeRobot policy class (ACT, built from its config, random weights) behind ``lerobot:PATH``
in a GloVLA and a FullVLA episode of ``glovla eval``. Runs where LeRobot is installed
(``make test-lerobot``); skips elsewhere."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.lerobot]
pytest.importorskip("lerobot")
torch = pytest.importorskip("torch")


def save_act(path, size: int, chunk: int = 8) -> None:
    """An ACT checkpoint (config, weights, pre/post-processors) on LeRobot's LIBERO features."""
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    torch.manual_seed(0)
    image = PolicyFeature(type=FeatureType.VISUAL, shape=(3, size, size))
    cfg = ACTConfig(input_features={"observation.images.image": image, "observation.images.image2": image,
                                    "observation.state": PolicyFeature(type=FeatureType.STATE, shape=(8,))},
                    output_features={"action": PolicyFeature(type=FeatureType.ACTION, shape=(7,))},
                    chunk_size=chunk, n_action_steps=chunk, dim_model=64, dim_feedforward=128, n_encoder_layers=1,
                    n_decoder_layers=1, pretrained_backbone_weights=None, device="cpu")
    unit = {"mean": torch.zeros(3, 1, 1), "std": torch.ones(3, 1, 1)}
    stats = {"observation.images.image": unit, "observation.images.image2": unit,
             "observation.state": {"mean": torch.zeros(8), "std": torch.ones(8)},
             "action": {"mean": torch.zeros(7), "std": 0.3 * torch.ones(7)}}
    pre, post = make_pre_post_processors(cfg, dataset_stats=stats)
    ACTPolicy(cfg).save_pretrained(path)
    pre.save_pretrained(path)
    post.save_pretrained(path)


def test_an_act_policy_drives_glovla_and_fullvla_episodes(tmp_path):
    ckpt = tmp_path / "act"
    save_act(ckpt, size=32)
    out = tmp_path / "eval"
    spec = f"lerobot:{ckpt}"
    res = subprocess.run([sys.executable, "-m", "glovla.cli", "eval", "--method", "glovla", "fullvla",
                          "--policy", spec, spec, "--tasks", "ketchup", "--runs", "1", "--episodes", "1",
                          "--image-size", "32", "--workers", "1", "--json", "--out", str(out)],
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-3000:]
    rows = [json.loads(x) for x in (out / "records.jsonl").read_text().splitlines()]
    assert sorted(r["method"] for r in rows) == ["fullvla", "glovla"]
    for r in rows:
        assert r["error"] is None and r["steps"] > 0 and r["policy_queries"] > 0
        # a LeRobot policy is trained on LIBERO's own images: their look (glovla.sim.render)
        assert r["render_profile"] == "upstream" and r["policy_id"] == f"{spec}|render=upstream"
    glovla, = (r for r in rows if r["method"] == "glovla")
    assert glovla["steps_per_mode"]["app"] > 0 and glovla["steps_per_mode"]["grasp"] > 0  # the controller, then ACT
