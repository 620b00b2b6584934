"""Scene suites: how a scene id becomes something the simulator can build.

The simulator (:mod:`glovla.sim`) knows clean LIBERO tasks and the small
:class:`glovla.sim.scene.SceneBuilder` protocol, nothing more. This module sits above it and
above the suites and maps what a user types to a builder:

- ``None`` or ``"clean"`` -> the clean task (``None``);
- a LIBERO-Challenge scene id (``"clutter-3"``) or :class:`glovla.challenge.SceneSpec`;
- a user's scene file (``my-scene.json``, the LIBERO-Challenge spec format; validated, and its id
  may not be one of the shipped scenes');
- a LIBERO-Plus object-suite variant name (:mod:`glovla.liberoplus`);
- anything that already is a :class:`~glovla.sim.scene.SceneBuilder` (a new suite's scene).

A new suite adds one entry to :data:`SUITES`. Example::

    from glovla.scenes import simulator
    sim = simulator()                         # a LiberoSim that understands scene ids
    sim.reset("ketchup", 0, scene="clutter-3")
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType

from glovla.constants import SIM_IMAGE_SIZE
from glovla.errors import UnknownNameError
from glovla.sim.env import LiberoSim, SimConfig
from glovla.sim.render import DEFAULT_PROFILE
from glovla.sim.scene import SceneBuilder, is_clean


def is_scene_file(scene) -> bool:
    """Whether ``scene`` names a scene file (a string ending in ``.json``) rather than an id."""
    return isinstance(scene, str) and scene.endswith(".json")


def spec_of(scene):
    """The :class:`glovla.challenge.SceneSpec` of a LIBERO-Challenge id or a scene file."""
    from glovla.challenge import SceneSpecError, get_scene, scene_ids
    from glovla.challenge.registry import load_scene_file

    if not is_scene_file(scene):
        return get_scene(scene)  # KeyError names the valid ids
    path = Path(scene)
    if not path.is_file():
        raise UnknownNameError(f"scene file {scene!r} does not exist")
    spec = load_scene_file(path)  # SceneSpecError names the field
    if spec.id in scene_ids():
        raise SceneSpecError(f"{path}: id {spec.id!r} is a shipped LIBERO-Challenge scene; give the file another id")
    return spec


def _challenge(scene) -> SceneBuilder:
    from glovla.challenge import ChallengeSceneBuilder, SceneSpec

    if isinstance(scene, str | SceneSpec):
        return ChallengeSceneBuilder(spec_of(scene))
    raise KeyError(scene)


def _liberoplus(scene) -> SceneBuilder:
    from glovla.liberoplus import PlusSceneBuilder, VariantNameError
    from glovla.liberoplus.variants import Variant

    if isinstance(scene, Variant):
        return PlusSceneBuilder(scene)
    if isinstance(scene, str):
        try:
            return PlusSceneBuilder.of(scene)
        except VariantNameError as e:
            raise KeyError(str(e)) from None
    raise KeyError(scene)


def _validation_looks(scene) -> SceneBuilder:
    from glovla.randomization import look_index, validation_look

    return validation_look(look_index(scene))


#: Suite name -> resolver (scene id or spec -> builder; ``KeyError`` when not one of its scenes).
SUITES: Mapping[str, Callable[[object], SceneBuilder]] = MappingProxyType({
    "libero_challenge": _challenge,
    "libero_plus_object": _liberoplus,
    # held-out looks for choosing a training recipe (glovla.randomization.validation_look)
    "validation_looks": _validation_looks,
})


def _find(scene) -> tuple[str, SceneBuilder]:
    """``(suite name, builder)`` of a (non-clean) scene id or spec; unknown ones raise ``KeyError``.

    The first suite that knows the id wins; an id no suite knows raises one error that holds
    every suite's reason (each lists what it accepts).
    """
    reasons = []
    for name, resolver in SUITES.items():
        try:
            return name, resolver(scene)
        except KeyError as e:
            reasons.append(f"{name}: {e.args[0] if e.args else e}")
    raise UnknownNameError(f"unknown scene {scene!r} ({'; '.join(reasons)})")


def resolve(scene) -> SceneBuilder | None:
    """The builder for ``scene``, or ``None`` for the clean task; unknown ids raise ``KeyError``."""
    if is_clean(scene):
        return None
    if isinstance(scene, SceneBuilder):
        return scene
    return _find(scene)[1]


def suite_of(scene) -> str:
    """The suite ``scene`` belongs to: ``libero_object`` for the clean task, else its :data:`SUITES` name."""
    return "libero_object" if is_clean(scene) else _find(scene)[0]


def episode_suite(task, scene) -> str:
    """The suite an episode's record names: the task's own (``libero_object``,
    ``libero_object_pairs``) in the clean scene, else the scene's (:func:`suite_of`)."""
    from glovla.sim import get_task

    return get_task(task).suite if is_clean(scene) else suite_of(scene)


def simulator(config: SimConfig | None = None) -> LiberoSim:
    """A :class:`~glovla.sim.LiberoSim` whose ``reset(..., scene=...)`` accepts scene ids."""
    return LiberoSim(config, scenes=resolve)


def worker_simulator(image_size: int = SIM_IMAGE_SIZE, render_profile: str | None = None,
                     asset_cache_mb: int | None = None) -> LiberoSim:
    """This process's simulator (one per worker process, rebuilt only for another image size,
    rendering profile or asset cache; ``None``: :class:`~glovla.sim.SimConfig`'s defaults).

    Every job kind (evaluation, expert rollouts, feasibility, previews) shares it, so a worker
    holds one MuJoCo model and one renderer at a time.
    """
    from glovla.parallel import worker_state

    cache = {} if asset_cache_mb is None else {"asset_cache_mb": int(asset_cache_mb)}
    config = SimConfig(image_size=int(image_size), render_profile=render_profile or DEFAULT_PROFILE, **cache)
    st = worker_state()
    sim = st.get("sim")
    if sim is None or sim.config != config:
        if sim is not None:
            sim.close()
        sim = st["sim"] = simulator(config)
    return sim
