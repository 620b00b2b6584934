"""``glovla localizer train``: frames, then the localizer's training (both resume on rerun).

1. Frames (:mod:`glovla.localization.frames`): one shard per (task, look), rendered by workers;
   a shard that exists is not rendered again.
2. Training: Adam on the per-class loss

       L = mean over visible classes of  |u_hat - u| + |v_hat - v|  (px)  +  w_z |z_hat - z|  (cm)
                                          +  w_h CE(softmax(heatmap), G(u, v)),

   where G is a Gaussian of one heatmap cell around the true projection (the cross-entropy gives
   the heatmap a gradient everywhere from the first step; the soft-argmax's own is weak while the
   heatmap is flat),

   with the policies' augmentation minus its geometric part (see :mod:`glovla.localization.learned`).
   Batches depend only on (seed, step), and every ``checkpoint_every`` steps the weights, Adam's
   state and the step are written (one safetensors file, then a JSON), so a killed run resumes to
   the same weights as an uninterrupted one. The last step writes the checkpoint the localizer
   loads (``model.safetensors`` + ``config.json``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from glovla.errors import InvalidValueError
from glovla.extras import require
from glovla.io import atomic_path, write_json_atomic
from glovla.localization import frames as fr

STATE = "train_state.safetensors"
STATE_JSON = "train_state.json"


@dataclass(frozen=True)
class LocalizerTrainConfig:
    """The localizer's training.

    Attributes:
        steps: optimizer steps.
        batch: frames per step.
        lr: peak learning rate (cosine decay to lr / 20 after a 50-step warm-up).
        width: the network's base channel count.
        z_weight: weight of the height error (per cm) against the pixel error (per px).
        heatmap_weight: weight of the heatmap's cross-entropy against a Gaussian at the target.
        augment: the policies' augmentation preset the photometric part comes from (``robust``, the
            shipped checkpoint's; ``robust_bg``, the shipped policies' recipe, also replaces the
            arena's pixels, from the frames' ``arena`` masks: its training was 7 of 100 clean
            held-out GloVLA episodes below the shipped checkpoint's, and did not ship).
        threads: torch threads (2: the training runs alone after the frames, on both cores; 0.29 s a
            step against 0.45 s on one, ``benchmarks/localizer_step.py`` on 2 free cores).
        checkpoint_every: steps between resumable checkpoints.
        seed: seeds the batches and the initial weights.
    """

    steps: int = 1500
    batch: int = 32
    lr: float = 2e-3
    width: int = 16
    z_weight: float = 0.5
    heatmap_weight: float = 1.0
    augment: str = "robust"
    threads: int = 2
    checkpoint_every: int = 100
    seed: int = 0

    def __post_init__(self):
        if self.steps < 1 or self.batch < 1 or self.width < 8 or self.width % 8:
            raise ValueError(f"LocalizerTrainConfig: steps >= 1, batch >= 1, width a multiple of 8 >= 8; got {self}")


def augment_recipe(name: str):
    """The preset ``name`` without its geometric part (shift, rotation, zoom)."""
    from glovla.policies.vla.config import get_preset

    return dataclasses.replace(get_preset(name), shift_px=0, rotate_deg=0.0, zoom=(1.0, 1.0))


def _lr(cfg: LocalizerTrainConfig, step: int) -> float:
    if step < 50:
        return cfg.lr * (step + 1) / 50
    t = (step - 50) / max(1, cfg.steps - 50)
    lo = cfg.lr / 20
    return lo + 0.5 * (cfg.lr - lo) * (1 + math.cos(math.pi * min(t, 1.0)))


def targets(data: dict) -> dict[str, np.ndarray]:
    """Per-frame pixel targets ``uv`` (N, C, 2) px from the centers and the calibration."""
    n, c, _ = data["center"].shape
    uv = np.zeros((n, c, 2))
    for i in range(n):
        uv[i] = fr.project(data["center"][i], data["K"][i], data["cam_to_world"][i])
    return {"uv": uv}


def heatmap_ce(logits, uv, size: int):
    """Cross-entropy (B, C) of the heatmaps' softmax against a Gaussian of one cell's sigma
    around the target pixels ``uv`` (B, C, 2) px of an S x S frame."""
    torch = require("torch")
    b, c, h, w = logits.shape
    cy = (torch.arange(h, dtype=logits.dtype) + 0.5) * (size / h)
    cx = (torch.arange(w, dtype=logits.dtype) + 0.5) * (size / w)
    sig = size / w
    gy = torch.exp(-0.5 * ((cy.view(1, 1, h) - uv[..., 1:2]) / sig) ** 2)  # (B, C, h)
    gx = torch.exp(-0.5 * ((cx.view(1, 1, w) - uv[..., 0:1]) / sig) ** 2)  # (B, C, w)
    g = gy[..., :, None] * gx[..., None, :]
    g = g / g.sum((-2, -1), keepdim=True).clamp(min=1e-12)
    logp = torch.log_softmax(logits.reshape(b, c, h * w), -1).reshape(b, c, h, w)
    return -(g * logp).sum((-2, -1))


def _save_state(out: Path, model, opt, step: int, losses: list) -> None:
    st = require("safetensors.torch")
    tensors = {f"model.{k}": v.detach().contiguous() for k, v in model.state_dict().items()}
    for i, p in enumerate(model.parameters()):
        s = opt.state.get(p)
        if s:
            tensors[f"adam.{i}.exp_avg"] = s["exp_avg"].contiguous()
            tensors[f"adam.{i}.exp_avg_sq"] = s["exp_avg_sq"].contiguous()
            tensors[f"adam.{i}.step"] = s["step"].reshape(1).float()
    with atomic_path(out / STATE, suffix=".safetensors.tmp") as tmp:
        st.save_file(tensors, str(tmp))
    write_json_atomic(out / STATE_JSON, {"step": step, "losses": losses})


def _load_state(out: Path, model, opt) -> tuple[int, list]:
    if not (out / STATE_JSON).is_file() or not (out / STATE).is_file():
        return 0, []
    st = require("safetensors.torch")
    info = json.loads((out / STATE_JSON).read_text())
    tensors = st.load_file(str(out / STATE))
    saved_step = int(info["step"])
    model.load_state_dict({k[len("model."):]: v for k, v in tensors.items() if k.startswith("model.")})
    for i, p in enumerate(model.parameters()):
        if f"adam.{i}.exp_avg" in tensors:
            opt.state[p] = {"step": tensors[f"adam.{i}.step"].reshape(()).clone(),
                            "exp_avg": tensors[f"adam.{i}.exp_avg"].clone(),
                            "exp_avg_sq": tensors[f"adam.{i}.exp_avg_sq"].clone()}
    return saved_step, list(info.get("losses", []))


def train_localizer(data: dict, out_dir, cfg: LocalizerTrainConfig | None = None, frame_meta: dict | None = None,
                    progress: bool = True, stop_at: int | None = None) -> dict:
    """Train on frames ``data`` (:func:`glovla.localization.frames.read_shards`) into ``out_dir``.

    ``stop_at`` ends the run after that step (as a kill would, for tests). Returns the summary.
    """
    torch = require("torch")
    from glovla.localization.learned import _lift_torch, build_model, decode, save_checkpoint
    from glovla.policies.vla.augment import augment, to_tensor_images

    cfg = cfg or LocalizerTrainConfig()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(max(1, int(cfg.threads)))
    classes = [str(c) for c in data["classes"]]
    images, vis = data["image"], data["visible"].astype(bool)
    size = int(images.shape[1])
    uv_t = torch.from_numpy(targets(data)["uv"]).float()
    z_all = data["center"][..., 2]
    z_mean, z_std = float(z_all[vis].mean()), float(max(z_all[vis].std(), 1e-3))
    k_t = torch.from_numpy(data["K"]).float()
    c2w_t = torch.from_numpy(data["cam_to_world"]).float()
    ctr_t = torch.from_numpy(data["center"]).float()
    vis_t = torch.from_numpy(vis)
    recipe = augment_recipe(cfg.augment)
    arena = None
    if recipe.needs_masks:
        if "arena" not in data:
            raise InvalidValueError(f"--augment {cfg.augment} replaces backgrounds and these frames have no arena "
                                    f"masks (rendered before they were stored): render them again into a new --out, "
                                    f"or train with --augment robust")
        arena = torch.from_numpy(np.ascontiguousarray(data["arena"]))
    torch.manual_seed(cfg.seed)
    model = build_model(len(classes), cfg.width)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    start, losses = _load_state(out, model, opt)
    n = images.shape[0]
    bar = None
    if progress and start < cfg.steps:
        from tqdm import tqdm

        bar = tqdm(total=cfg.steps, initial=start, desc="localizer train", unit="step")
    t0 = time.perf_counter()
    model.train()
    step = start
    for step in range(start, cfg.steps):
        rng = np.random.default_rng([cfg.seed, step])
        idx = rng.integers(0, n, cfg.batch)
        gen = torch.Generator().manual_seed(int(rng.integers(0, 2**62)))
        mask = None if arena is None else arena[torch.from_numpy(idx)].unsqueeze(1).float()
        x = augment(to_tensor_images(images[idx]), gen, recipe, mask=mask)
        for g in opt.param_groups:
            g["lr"] = _lr(cfg, step)
        logits, heights = model(x)
        uv, z, _ = decode(logits, heights, size, z_mean, z_std)
        m = vis_t[idx].float()
        err_px = (uv - uv_t[idx]).abs().sum(-1)
        err_z = (z - ctr_t[idx][..., 2]).abs() * 100.0
        per = err_px + cfg.z_weight * err_z
        if cfg.heatmap_weight > 0:
            per = per + cfg.heatmap_weight * heatmap_ce(logits, uv_t[idx], size)
        loss = (per * m).sum() / m.sum().clamp(min=1.0)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(round(float(loss.detach()), 5))
        if bar is not None:
            bar.update(1)
            bar.set_postfix(loss=f"{losses[-1]:.2f}")
        done = step + 1
        if done % cfg.checkpoint_every == 0 or done == cfg.steps:
            _save_state(out, model, opt, done, losses)
        if stop_at is not None and done >= stop_at:
            if bar is not None:
                bar.close()
            return {"stopped_at": done}
    if bar is not None:
        bar.close()
    model.eval()
    # 3D error on the training frames (the held-out measurement is `glovla localizer-eval`'s)
    with torch.no_grad():
        errs = []
        for i in range(0, n, 64):
            sl = slice(i, min(n, i + 64))
            lo, he = model(to_tensor_images(images[sl]))
            uv, z, _ = decode(lo, he, size, z_mean, z_std)
            p = _lift_torch(uv, z, k_t[sl], c2w_t[sl])
            e = (p - ctr_t[sl]).norm(dim=-1)[vis_t[sl]]
            errs.append(e.numpy())
        err = np.concatenate(errs) if errs else np.zeros(0)
    summary = {"steps": cfg.steps, "frames": int(n), "final_loss": losses[-1] if losses else None,
               "train_error_cm": {"median": round(float(np.median(err)) * 100, 3) if err.size else None,
                                  "p95": round(float(np.percentile(err, 95)) * 100, 3) if err.size else None},
               "seconds_this_run": round(time.perf_counter() - t0, 1)}
    meta = {"classes": classes, "size": size, "width": cfg.width, "z_mean": z_mean, "z_std": z_std,
            "camera": (frame_meta or {}).get("camera", "agentview"), "frames": frame_meta or {},
            "train": {**dataclasses.asdict(cfg), **summary}}
    save_checkpoint(out, model, meta)
    return summary


#: what frames.json files written before these FrameConfig fields existed were made with
FRAMES_BEFORE_CAMERA_SETTINGS = {"camera_shift_m": 0.02, "camera_turn_deg": 2.0}


def run(out_dir, tasks, frame_config: fr.FrameConfig, train_config: LocalizerTrainConfig, workers: int = 2,
        progress: bool = True) -> dict:
    """The whole command: render the missing shards, then train (resuming), into ``out_dir``."""
    from glovla.parallel import run_jobs
    from glovla.sim import get_task

    out = Path(out_dir)
    shard_dir = out / "frames"
    shard_dir.mkdir(parents=True, exist_ok=True)
    tasks = [get_task(t) for t in tasks]
    classes = fr.suite_classes([t.index for t in tasks])
    meta_path = shard_dir / "frames.json"
    meta = {"config": dataclasses.asdict(frame_config), "classes": classes, "tasks": [t.short_name for t in tasks]}
    if meta_path.is_file():
        old = json.loads(meta_path.read_text())
        # frames made before the camera jitter was a setting used the randomized look's default
        old["config"] = {**FRAMES_BEFORE_CAMERA_SETTINGS, **old.get("config", {})}
        if old != meta:
            raise InvalidValueError(f"{shard_dir} holds frames made with other settings ({old}); use another --out")
    else:
        write_json_atomic(meta_path, meta)
    jobs = [{"path": str(fr.shard_path(shard_dir, t.short_name, look)), "task": t.short_name, "look": look,
             "classes": classes, "size": frame_config.size, "config": dataclasses.asdict(frame_config)}
            for t in tasks for look in ("clean", "randomized")]
    todo = [j for j in jobs if not Path(j["path"]).is_file()]
    if todo:
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc="localizer frames", unit="shard")
        for _ in run_jobs(fr.frames_job, todo, workers=workers):
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
    data = fr.read_shards([j["path"] for j in jobs])
    return train_localizer(data, out, train_config, frame_meta={**meta["config"], "tasks": meta["tasks"]},
                           progress=progress)

