"""Pictures of LIBERO-Challenge scenes: one scene (agentview | wrist) or a contact sheet (Fig. 3).

Images are shown upright (rotated 180 deg as policies see them, openpi's convention) and written
atomically as PNG.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from glovla import constants as K
from glovla.constants import CLEAN_SCENE
from glovla.io import atomic_path
from glovla.parallel import run_jobs


def render_pair(sim, task, scene: str | None, init_index: int = 0) -> np.ndarray:
    """Agentview and wrist views side by side after reset and warm-up, (S, 2 S, 3) uint8."""
    sim.reset(task, init_index, scene=scene)
    obs = sim.observe(pixels=True)
    return np.concatenate([obs[K.IMAGE], obs[K.WRIST_IMAGE]], axis=1)


def _label(img: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    im = Image.fromarray(img)
    bar = Image.new("RGB", (im.width, 16), (255, 255, 255))
    ImageDraw.Draw(bar).text((3, 2), text, fill=(0, 0, 0))
    out = Image.new("RGB", (im.width, im.height + 16), (255, 255, 255))
    out.paste(bar, (0, 0))
    out.paste(im, (0, 16))
    return np.asarray(out)


def save_png(img: np.ndarray, out) -> Path:
    from PIL import Image

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out, suffix=".png") as tmp:
        Image.fromarray(img).save(tmp, format="PNG")
    return out


def render_scene(task, scene: str | None, out, init_index: int = 0,
                 image_size: int = K.PREVIEW_IMAGE_SIZE) -> Path:
    """Write one scene's agentview | wrist picture with its id as a caption."""
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    with simulator(SimConfig(image_size=image_size)) as sim:
        img = render_pair(sim, task, scene, init_index)
    return save_png(_label(img, f"{scene or 'clean'} | {sim_task_name(task)} | init {init_index}"), out)


def sim_task_name(task) -> str:
    from glovla.sim import get_task

    return get_task(task).short_name


def cell_job(job: dict) -> dict:
    """Worker entry point: render one cell of a contact sheet into ``job["path"]``."""
    from glovla.scenes import worker_simulator

    img = render_pair(worker_simulator(job["image_size"]), job["task"], job["scene"], job["init_index"])
    np.save(job["path"], _label(img, job["caption"]))
    return {"path": job["path"]}


def contact_sheet(task, scenes: list[str | None], out, init_index: int = 0, image_size: int = K.SHEET_IMAGE_SIZE,
                  columns: int = 5, workers: int = 1, progress: bool = True) -> Path:
    """All ``scenes`` (``None`` = clean) for one task and init state, in a grid of pairs.

    Captions name each scene and its perturbations by type letter and severity: C clutter,
    D distraction, I illumination (d dark, b bright), V visual shift, O obstruction.
    """
    from tqdm import tqdm

    from glovla.challenge.registry import get_scene

    with tempfile.TemporaryDirectory(prefix="glovla-sheet-") as tmp:
        jobs = []
        for i, s in enumerate(scenes):
            caption = CLEAN_SCENE if s is None else f"{s}: " + " ".join(p.short for p in get_scene(s).perturbations)
            jobs.append({"task": sim_task_name(task), "scene": s, "init_index": init_index,
                         "image_size": image_size, "caption": caption[:2 * image_size // 6],
                         "path": str(Path(tmp) / f"{i:03d}.npy")})
        for _ in tqdm(run_jobs(cell_job, jobs, workers=workers), total=len(jobs), desc="render",
                      unit="scene", disable=not progress):
            pass
        cells = [np.load(j["path"]) for j in jobs]
    h, w = cells[0].shape[:2]
    rows = math.ceil(len(cells) / columns)
    sheet = np.full((rows * (h + 4), columns * (w + 4), 3), 255, np.uint8)
    for k, c in enumerate(cells):
        r, q = divmod(k, columns)
        sheet[r * (h + 4):r * (h + 4) + h, q * (w + 4):q * (w + 4) + w] = c
    return save_png(sheet, out)
