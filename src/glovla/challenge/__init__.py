"""LIBERO-Challenge: 50 perturbed evaluation scenes derived from LIBERO-Object (Sec. IV-A, Fig. 3).

- :mod:`glovla.challenge.perturbations` - the five perturbation types, their severity table and
  the scene spec (validated);
- :mod:`glovla.challenge.registry` - the 50 scene specs shipped in ``scenes/`` (by id, difficulty
  or type);
- :mod:`glovla.challenge.assets` - which LIBERO assets each perturbation may add;
- :mod:`glovla.challenge.scene` - a scene applied to a task: BDDL, poses, light and camera.

Load a scene with ``LiberoSim().reset(task, init_index, scene="clutter-3")``.
"""

from glovla.challenge.perturbations import (
    DIFFICULTIES,
    LEVELS,
    TYPES,
    Perturbation,
    SceneSpec,
    SceneSpecError,
    parse_scene,
)
from glovla.challenge.registry import CLEAN, all_scenes, get_scene, scene_ids, select
from glovla.challenge.scene import ChallengeScene, SceneBuildError, plan_objects

__all__ = [
    "CLEAN", "DIFFICULTIES", "LEVELS", "TYPES", "ChallengeScene", "Perturbation", "SceneBuildError",
    "SceneSpec", "SceneSpecError", "all_scenes", "get_scene", "parse_scene", "plan_objects",
    "scene_ids", "select",
]
