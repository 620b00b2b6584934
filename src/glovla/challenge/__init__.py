"""LIBERO-Challenge: 50 perturbed evaluation scenes derived from LIBERO-Object (Sec. IV-A, Fig. 3).

- :mod:`glovla.challenge.perturbations` - the five perturbation types, their severity table and
  the scene spec (validated);
- :mod:`glovla.challenge.registry` - the 50 scene specs shipped in ``scenes/`` (by id, difficulty
  or type);
- :mod:`glovla.challenge.assets` - which LIBERO assets each perturbation may add;
- :mod:`glovla.challenge.bddl`, :mod:`glovla.challenge.placement`,
  :mod:`glovla.challenge.appearance` - a scene applied to a task, one concern each: the BDDL
  edit, the added objects' poses, the light, camera and materials;
- :mod:`glovla.challenge.scene` - :class:`ChallengeScene`, the three composed into what the
  simulator builds.

Load a scene with ``glovla.scenes.simulator().reset(task, init_index, scene="clutter-3")``.
"""

from glovla.challenge.perturbations import (
    DIFFICULTIES,
    LEVELS,
    TYPES,
    Perturbation,
    SceneBuildError,
    SceneSpec,
    SceneSpecError,
    parse_scene,
)
from glovla.challenge.placement import plan_objects
from glovla.challenge.registry import CLEAN, all_scenes, get_scene, scene_ids, select
from glovla.challenge.scene import ChallengeScene, ChallengeSceneBuilder

__all__ = [
    "CLEAN", "DIFFICULTIES", "LEVELS", "TYPES", "ChallengeScene", "ChallengeSceneBuilder", "Perturbation",
    "SceneBuildError",
    "SceneSpec", "SceneSpecError", "all_scenes", "get_scene", "parse_scene", "plan_objects",
    "scene_ids", "select",
]
