"""How a scene suite plugs into the simulator: two small protocols.

The simulator knows clean LIBERO tasks only. A perturbed scene (a LIBERO-Challenge scene, a
user's scene file, a future suite) is handed to :meth:`glovla.sim.LiberoSim.reset` as a
:class:`SceneBuilder`; the simulator builds it for the task and then calls the
:class:`BuiltScene` at the points of its life cycle below. The simulator never imports a suite;
``glovla.scenes`` maps scene ids to builders.

Life cycle, per task build:

1. ``builder.build(task)`` -> a :class:`BuiltScene`;
2. ``scene.bddl(source)``: the task's BDDL text with the scene's changes (LIBERO loads it);
3. ``scene.bind(inner_env)``: once the environment is built and reset, learn what the scene
   needs from the model (joint addresses, rest poses, original light and camera values);
4. ``scene.reset(sim, state)``: per episode, write ``state`` (an official init state, in the
   clean task's layout or the scene's full layout) into the simulator, scene changes included.

Optional members (a scene without them gets the clean behaviour):

- ``init_states(official) -> (N, D) array``: the states ``reset(task, i)`` picks from, in place
  of the task's official ones (a LIBERO-Plus layout variant starts from a state of its own);
- ``instruction``: the episode's instruction, in place of the task's (a rewritten one);
- ``render_size(camera, size) -> int``: the size to render ``camera`` at (the frame is then
  resized to ``size`` by area averaging);
- ``postprocess(camera, image) -> image``: change a frame as rendered (before the 180 deg
  turn), e.g. sensor noise on one camera.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from glovla.constants import CLEAN_SCENE


@runtime_checkable
class BuiltScene(Protocol):
    """A scene built for one task (see the module docstring for when each method is called)."""

    @property
    def id(self) -> str: ...

    @property
    def bddl_name(self) -> str:
        """File name for the scene's BDDL, unique per (scene, task)."""
        ...

    def bddl(self, source: str) -> str: ...

    def bind(self, inner_env) -> None: ...

    def reset(self, sim, state) -> None: ...


@runtime_checkable
class SceneBuilder(Protocol):
    """Something the simulator can build for a task: a scene id and ``build(task)``."""

    @property
    def id(self) -> str: ...

    def build(self, task) -> BuiltScene: ...


def is_clean(scene) -> bool:
    """Whether ``scene`` names the clean task (``None`` or :data:`glovla.constants.CLEAN_SCENE`)."""
    return scene is None or (isinstance(scene, str) and scene == CLEAN_SCENE)
