"""Small-VLA checkpoints: ``model.safetensors`` (weights) + ``config.json`` (never pickle).

``config.json`` holds the format name and version, the :class:`ModelConfig`, the normalization
statistics and the training record. Loading validates the format version and every tensor's shape
and fails with a message naming the mismatch.
"""

from __future__ import annotations

import json
from pathlib import Path

from glovla.errors import UserError
from glovla.extras import require
from glovla.io import atomic_path, write_json_atomic

FORMAT = "glovla-small-vla"
FORMAT_VERSION = 1
WEIGHTS = "model.safetensors"
CONFIG = "config.json"


class CheckpointError(UserError, ValueError):
    """A checkpoint that cannot be loaded; the message says why."""


def save_checkpoint(out_dir, model, norm: dict, train_info: dict) -> Path:
    """Write weights and config into ``out_dir`` atomically (weights first, config last)."""
    st = require("safetensors.torch")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().contiguous().cpu() for k, v in model.state_dict().items()}
    with atomic_path(out / WEIGHTS, suffix=".safetensors.tmp") as tmp:
        st.save_file(tensors, str(tmp))
    write_json_atomic(out / CONFIG, {"format": FORMAT, "format_version": FORMAT_VERSION,
                                     "model": model.cfg.to_dict(), "norm": norm, "train": train_info})
    return out


def read_config(ckpt_dir) -> dict:
    path = Path(ckpt_dir) / CONFIG
    if not path.is_file():
        raise CheckpointError(f"{ckpt_dir}: no {CONFIG} (not a small-VLA checkpoint directory)")
    try:
        cfg = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{path}: not valid JSON ({exc}); the file is truncated or corrupt - "
                              f"copy or train the checkpoint again") from None
    if not isinstance(cfg, dict):
        raise CheckpointError(f"{path}: expected a JSON object, got {type(cfg).__name__}")
    if cfg.get("format") != FORMAT:
        raise CheckpointError(f"{path}: format {cfg.get('format')!r}, expected {FORMAT!r}")
    if cfg.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"{path}: format_version {cfg.get('format_version')!r}; this glovla reads "
                              f"version {FORMAT_VERSION}")
    for key in ("model", "norm"):
        if key not in cfg:
            raise CheckpointError(f"{path}: missing {key!r}")
    return cfg


def load_checkpoint(ckpt_dir):
    """Return ``(model, config_dict)``; the model is in eval mode on the CPU."""
    st = require("safetensors.torch")
    from glovla.policies.vla.model import STATE_FEATURES, ModelConfig, SmallVLA

    cfg = read_config(ckpt_dir)
    mcfg = ModelConfig.from_dict(cfg["model"])
    dims = {"state": STATE_FEATURES[mcfg.state_features], "action": mcfg.action_dim}
    for part, dim in dims.items():
        for stat in ("mean", "std"):
            n = len(cfg["norm"].get(f"{part}_{stat}", []))
            if n != dim:
                raise CheckpointError(f"{ckpt_dir}: norm {part}_{stat} has {n} entries; the model "
                                      f"({mcfg.state_features} state features) expects {dim}")
    model = SmallVLA(mcfg)
    wpath = Path(ckpt_dir) / WEIGHTS
    if not wpath.is_file():
        raise CheckpointError(f"{ckpt_dir}: no {WEIGHTS}")
    try:
        tensors = st.load_file(str(wpath))
    except Exception as exc:  # safetensors raises its own error type for bad headers and short files
        raise CheckpointError(f"{wpath}: not a readable safetensors file ({exc}); the file is truncated or "
                              f"corrupt - copy or train the checkpoint again") from None
    expected = model.state_dict()
    missing = sorted(set(expected) - set(tensors))
    extra = sorted(set(tensors) - set(expected))
    if missing or extra:
        raise CheckpointError(f"{wpath}: missing tensors {missing[:5]}, unexpected tensors {extra[:5]}")
    for k, v in expected.items():
        if tuple(tensors[k].shape) != tuple(v.shape):
            raise CheckpointError(f"{wpath}: tensor {k!r} has shape {tuple(tensors[k].shape)}, "
                                  f"the config implies {tuple(v.shape)}")
    model.load_state_dict(tensors)
    model.eval()
    return model, cfg
