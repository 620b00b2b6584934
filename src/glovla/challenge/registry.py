"""The LIBERO-Challenge scene registry: the 50 scene specs shipped as JSON in ``scenes/``.

Scenes are looked up by id (``clutter-3``, ``hard-07``), by difficulty (``easy``) or by
perturbation type (``illumination``: every scene that has it)::

    get_scene("hard-07")
    select(["easy"])                  # the 30 single-perturbation scenes
    select(["obstruction", "hard-01"])
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from pathlib import Path

from glovla.challenge.perturbations import (
    DIFFICULTIES,
    TYPES,
    SceneSpec,
    SceneSpecError,
    parse_scene,
)
from glovla.constants import CLEAN_SCENE
from glovla.errors import UnknownNameError

#: The clean scene (no perturbation); accepted wherever a scene id is, so clean LIBERO-Object is
#: one more column of the same tables.
CLEAN = CLEAN_SCENE


def _scene_dir():
    return resources.files("glovla.challenge") / "scenes"


def load_scene_file(path) -> SceneSpec:
    """Read and validate one scene JSON file."""
    path = Path(str(path))
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise SceneSpecError(f"{path}: not valid JSON ({e})") from None
    except UnicodeDecodeError as e:
        raise SceneSpecError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start}); save it as UTF-8") from None
    spec = parse_scene(d, source=str(path.name))
    if path.stem != spec.id:
        raise SceneSpecError(f"{path.name}: file name must be the scene id ({spec.id}.json)")
    return spec


@lru_cache(maxsize=1)
def all_scenes() -> tuple[SceneSpec, ...]:
    """Every registered scene, easy first, then medium, then hard; by id within a difficulty."""
    files = sorted(p for p in _scene_dir().iterdir() if p.name.endswith(".json"))
    specs = [load_scene_file(p) for p in files]
    ids = [s.id for s in specs]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise SceneSpecError(f"duplicate scene ids: {dup}")
    order = {d: i for i, d in enumerate(DIFFICULTIES)}
    return tuple(sorted(specs, key=lambda s: (order[s.difficulty], _id_key(s.id))))


def _id_key(sid: str):
    head, _, tail = sid.rpartition("-")
    return (head, int(tail)) if tail.isdigit() else (sid, 0)


def scene_ids() -> list[str]:
    return [s.id for s in all_scenes()]


def get_scene(scene_id: str | SceneSpec) -> SceneSpec:
    """The scene called ``scene_id``; an unknown id lists the valid ones."""
    if isinstance(scene_id, SceneSpec):
        return scene_id
    for s in all_scenes():
        if s.id == scene_id:
            return s
    raise UnknownNameError(f"unknown scene {scene_id!r}; valid scenes: {scene_ids()} (or {CLEAN!r})")


def select(keys: list[str] | None) -> list[SceneSpec]:
    """Scenes named by ids, difficulties or perturbation types (union, registry order).

    ``None`` or an empty list selects all 50. ``clean`` is not a scene spec; callers that accept
    it handle it before calling this.
    """
    scenes = all_scenes()
    if not keys:
        return list(scenes)
    chosen: set[str] = set()
    for k in keys:
        if k in DIFFICULTIES:
            chosen.update(s.id for s in scenes if s.difficulty == k)
        elif k in TYPES:
            chosen.update(s.id for s in scenes if k in s.types)
        else:
            chosen.add(get_scene(k).id)
    return [s for s in scenes if s.id in chosen]
