"""One training recipe for the FullVLA policy and both local policies (so the comparison is fair).

    glovla train --data FILE... --out CKPT [--steps N] [--seed K] [--json]

- L1 loss on normalized action chunks (H = 10), Adam, linear warm-up then cosine decay;
- image augmentation of both cameras, independently per image (:mod:`glovla.policies.vla.augment`):
  the ``robust`` recipe by default (shift, rotation/zoom, textured occluders and overlays, wide
  photometric jitter, blur, noise), ``plain`` for the first recipe (random shift +-4 px only);
- a checkpoint (weights, optimizer, step, loss history) every ``ckpt_every`` steps and at the end,
  written atomically; rerunning the same command resumes from the last checkpoint;
- the loss curve saved as ``loss.png`` beside the checkpoint.
Batches are drawn from a generator seeded by (seed, step), so a resumed run sees the same batches
as an uninterrupted one.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

from glovla.datafile import extraction_of
from glovla.extras import require
from glovla.io import atomic_path, exclusive_lock, output_dir, remove_stale_temporaries, write_json_atomic
from glovla.policies.vla.augment import AugmentConfig, augment_batch
from glovla.policies.vla.checkpoint import CONFIG, WEIGHTS, read_config, save_checkpoint
from glovla.policies.vla.config import ModelConfig, TrainConfig  # noqa: F401 (TrainConfig re-exported)
from glovla.policies.vla.data import Episodes, Normalizer, load_episodes, normalization
from glovla.policies.vla.model import SmallVLA, state_features, tokenize

torch = require("torch")

TRAIN_STATE = "train_state.json"
OPTIMIZER = "optimizer.safetensors"
LOSS_PLOT = "loss.png"


def augment_config_of(ckpt_dir) -> AugmentConfig:
    """The augmentation recipe a checkpoint was trained with. Checkpoints from before the recipe
    had a name read as the first recipe: random shift only, by their ``shift_px``."""
    tc = read_config(ckpt_dir).get("train", {}).get("train_config", {})
    if "augment" in tc:
        return AugmentConfig.from_dict(tc["augment"])
    return AugmentConfig(shift_px=int(tc.get("shift_px", 4)))


def _lr(cfg: TrainConfig, step: int) -> float:
    if step < cfg.warmup:
        return cfg.lr * (step + 1) / cfg.warmup
    p = (step - cfg.warmup) / max(1, cfg.steps - cfg.warmup)
    return cfg.lr * 0.5 * (1.0 + math.cos(math.pi * min(p, 1.0)))


def _fingerprint(paths, ep: Episodes) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(str(Path(p).resolve()).encode())
    h.update(str(len(ep)).encode())
    h.update(ep.actions[:: max(1, len(ep) // 97)].tobytes())
    return h.hexdigest()[:16]


def _save_optimizer(path: Path, opt, model, resume: dict) -> dict:
    """Write what a resume needs in one file, atomically: the optimizer's tensors, the model's
    weights (``model.*``) and ``resume`` (step, losses, elapsed time) as metadata. This file is the
    commit point of a checkpoint: it is written first, so a run killed while the checkpoint's
    other files are written resumes from a consistent step (the public ``model.safetensors`` and
    ``train_state.json`` may lag one checkpoint behind). Returns the optimizer's param groups."""
    st = require("safetensors.torch")
    sd = opt.state_dict()
    tensors = {}
    for idx, state in sd["state"].items():
        for k, v in state.items():
            tensors[f"{idx}.{k}"] = v.detach().clone().contiguous() if torch.is_tensor(v) else torch.tensor(v)
    for name, v in model.state_dict().items():
        tensors[f"model.{name}"] = v.detach().clone().contiguous()
    with atomic_path(path, suffix=".safetensors.tmp") as tmp:
        st.save_file(tensors, str(tmp), metadata={"glovla_resume": json.dumps(resume)})
    return {"param_groups": sd["param_groups"]}


def _load_optimizer(path: Path, opt, groups: dict) -> tuple[dict | None, dict | None]:
    """Load the optimizer state from ``path``; return the model weights and the resume metadata
    it holds (``None, None`` for files written before they held them)."""
    st = require("safetensors.torch")
    from safetensors import safe_open

    try:
        tensors = st.load_file(str(path))
        with safe_open(str(path), framework="pt") as fh:
            meta = fh.metadata() or {}
    except Exception as exc:  # safetensors' own error type for bad headers and short files
        raise ValueError(f"{path}: not a readable safetensors file ({exc}); delete {path.parent} to train "
                         f"from the start") from None
    state: dict = {}
    weights = {}
    for key, v in tensors.items():
        if key.startswith("model."):
            weights[key[len("model."):]] = v
            continue
        idx, k = key.split(".", 1)
        state.setdefault(int(idx), {})[k] = v
    opt.load_state_dict({"state": state, "param_groups": groups["param_groups"]})
    resume = json.loads(meta["glovla_resume"]) if "glovla_resume" in meta else None
    return (weights or None), resume


def _plot_loss(path: Path, losses: list[list[float]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not losses:
        return
    s, v = np.array(losses).T
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(s, v, lw=0.8, alpha=0.5, label="batch loss")
    if len(v) >= 20:
        k = max(5, len(v) // 30)
        ax.plot(s[k - 1:], np.convolve(v, np.ones(k) / k, mode="valid"), lw=2, label=f"mean of {k}")
    ax.set_yscale("log")
    ax.set_xlabel("step")
    ax.set_ylabel("L1 loss (normalized actions)")
    ax.set_title(path.parent.name)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


def train(data_paths, out_dir, cfg: TrainConfig | None = None, progress: bool = True,
          stop_at: int | None = None, hold_out_inits=()) -> dict:
    """Train (or resume) a small VLA on ``data_paths``; returns the training summary.

    ``stop_at`` ends this call after that many total steps (with a checkpoint), as an interruption
    would; calling again resumes. ``hold_out_inits``: official init states whose demos are left
    out (see :func:`~glovla.policies.vla.data.load_episodes`); recorded in the checkpoint.
    """
    cfg = cfg or TrainConfig()
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    out = Path(out_dir)
    t_load = time.perf_counter()
    held_out = sorted({int(i) for i in hold_out_inits})
    # validated before the output exists (masks only for a recipe that replaces backgrounds)
    ep = load_episodes(data_paths, hold_out_inits=held_out, masks=cfg.augment.needs_masks)
    extraction = extraction_of(data_paths)  # the clips' radii, for Eq. 12 at evaluation time
    with output_dir(out), exclusive_lock(out, f"training directory {out}"):
        # a run that fails before its first checkpoint leaves no empty directory; a run killed in
        # the middle of a checkpoint write left that write's temporary file, which is debris
        remove_stale_temporaries(out, (WEIGHTS, CONFIG, TRAIN_STATE, OPTIMIZER, LOSS_PLOT))
        return _train_into(out, ep, extraction, data_paths, cfg, progress, stop_at, held_out, t_load)


def _train_into(out: Path, ep, extraction, data_paths, cfg: TrainConfig, progress: bool, stop_at, held_out,
                t_load: float) -> dict:
    from tqdm import tqdm

    load_s = time.perf_counter() - t_load
    mcfg = ModelConfig(image_size=int(ep.image.shape[1]), horizon=cfg.horizon, state_features=cfg.state_features,
                       image_norm=cfg.image_norm, cameras=tuple(cfg.cameras), encoder=cfg.encoder)
    fp = _fingerprint(data_paths, ep)
    ep.state = state_features(ep.state, mcfg.state_features)  # (N, D): what the network sees
    norm = normalization(ep)
    torch.manual_seed(cfg.seed)
    model = SmallVLA(mcfg)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    start, losses, elapsed = 0, [], 0.0
    state_path = out / TRAIN_STATE
    if state_path.is_file():  # resume
        try:
            st = json.loads(state_path.read_text(encoding="utf-8"))
            st["fingerprint"], st["train_config"], st["optimizer"], st["step"], st["losses"], st["elapsed_s"]
        except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError) as exc:
            raise ValueError(f"{state_path}: cannot resume from it ({type(exc).__name__}: {exc}); the file is "
                             f"truncated or corrupt - delete {out} to train from the start") from None
        # (runs from before the encoder field trained the CNN)
        stored = {"encoder": "cnn", **st["train_config"]}
        if isinstance(stored.get("augment"), dict):  # recipe fields added later take their defaults
            stored["augment"] = AugmentConfig.from_dict(stored["augment"]).to_dict()
        if st["fingerprint"] != fp or stored != cfg.to_dict():
            raise ValueError(f"{out} holds a run with other data or training settings (steps, lr, batch, ...); "
                             f"use a new --out or delete it")
        weights, resume = _load_optimizer(out / OPTIMIZER, opt, st["optimizer"])
        if weights is None:  # written before the optimizer file held the weights
            from glovla.policies.vla.checkpoint import load_checkpoint

            weights = load_checkpoint(out)[0].state_dict()
        model.load_state_dict(weights)
        start, losses, elapsed = int(st["step"]), st["losses"], float(st["elapsed_s"])
        if resume is not None:  # the commit point: newer than train_state.json if a kill came between them
            start, losses, elapsed = int(resume["step"]), resume["losses"], float(resume["elapsed_s"])
    tokens = torch.tensor([tokenize(s, mcfg.lang_buckets, mcfg.max_tokens) for s in ep.instructions])
    normalizer = Normalizer.from_dict(norm)
    n_params = sum(p.numel() for p in model.parameters())

    def checkpoint(step: int) -> None:
        info = {"step": step, "steps": cfg.steps, "data": [str(p) for p in data_paths],
                "extraction": extraction, "held_out_init_states": held_out, "samples": len(ep),
                "instructions": ep.instructions, "train_config": cfg.to_dict(), "params": n_params,
                "final_loss": float(np.mean([v for _, v in losses[-50:]])) if losses else None,
                "elapsed_s": round(elapsed, 1)}
        groups = _save_optimizer(out / OPTIMIZER, opt, model, {"step": step, "losses": losses, "elapsed_s": elapsed})
        save_checkpoint(out, model, norm, info)
        write_json_atomic(state_path, {"step": step, "fingerprint": fp, "train_config": cfg.to_dict(),
                                       "optimizer": groups, "losses": losses, "elapsed_s": elapsed})
        _plot_loss(out / LOSS_PLOT, losses)

    model.train()
    bar = tqdm(total=cfg.steps, initial=start, desc=f"train {out.name}", unit="step", disable=not progress)
    t_last = time.perf_counter()
    for step in range(start, cfg.steps):
        rng = np.random.default_rng([cfg.seed, step])
        idx = rng.integers(0, len(ep), size=cfg.batch_size)
        masks = (ep.image_bg[idx], ep.wrist_bg[idx]) if cfg.augment.needs_masks else None
        img, wri = augment_batch(ep.image[idx], ep.wrist[idx], rng, cfg.augment, masks=masks)
        state = torch.from_numpy(normalizer.state(ep.state[idx]))
        target = torch.from_numpy(normalizer.action(ep.windows(idx, cfg.horizon)))
        for g in opt.param_groups:
            g["lr"] = _lr(cfg, step)
        pred = model(img, wri, state, tokens[torch.from_numpy(ep.instruction_id[idx])])
        loss = (pred - target).abs().mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        now = time.perf_counter()
        elapsed += now - t_last
        t_last = now
        if step % 10 == 0 or step == cfg.steps - 1:
            losses.append([step, float(loss.detach())])
            bar.set_postfix(loss=f"{losses[-1][1]:.4f}")
        bar.update(1)
        if (step + 1) % cfg.ckpt_every == 0 or step + 1 == cfg.steps or step + 1 == stop_at:
            checkpoint(step + 1)
            t_last = time.perf_counter()
        if step + 1 == stop_at:
            break
    bar.close()
    if start >= cfg.steps and not (out / "model.safetensors").is_file():
        checkpoint(cfg.steps)
    done = min(cfg.steps, stop_at or cfg.steps)
    return {"out": str(out), "steps": done, "resumed_from": start, "samples": len(ep),
            "held_out_init_states": held_out, "params": n_params,
            "instructions": ep.instructions, "load_s": round(load_s, 1), "train_s": round(elapsed, 1),
            "s_per_step": round(elapsed / max(1, done), 4),  # elapsed_s counts every run of a resumed one
            "final_loss": float(np.mean([v for _, v in losses[-50:]])) if losses else None,
            "loss_png": str(out / LOSS_PLOT)}


def train_job(job: dict) -> dict:
    """Worker entry point: train one policy on 1 torch thread (so two share 2 cores). ``job``:
    ``data`` (paths), ``out``, ``steps``, ``seed`` and optionally ``augment`` (a recipe preset's
    name, default ``robust``), ``ckpt_every`` (default 500), ``role`` (echoed back)."""
    from glovla.policies.vla.config import get_preset

    cfg = TrainConfig(steps=job["steps"], seed=job["seed"], threads=1, augment=get_preset(job.get("augment", "robust")),
                      ckpt_every=min(job["steps"], job.get("ckpt_every", 500)))
    s = train(job["data"], job["out"], cfg, progress=False)
    return {"role": job.get("role"), "out": s["out"], "final_loss": s["final_loss"], "s_per_step": s["s_per_step"]}

