"""Gymnasium environments: LIBERO-Object tasks in the clean scene or any scene of a suite.

    import gymnasium as gym
    import glovla.envs  # noqa: F401  (registers the id)
    env = gym.make("glovla/LiberoObject-v0", task="alphabet_soup", scene="hard-03", image_size=128)
    obs, info = env.reset(seed=0)                  # an official init state drawn from the seed
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Without the import, ``gym.make("glovla.envs:glovla/LiberoObject-v0", ...)`` imports the module
itself (Gymnasium's ``module:id`` form).
"""

from __future__ import annotations

ENV_ID = "glovla/LiberoObject-v0"


def register_envs() -> None:
    """Register :data:`ENV_ID` with Gymnasium (idempotent); the entry point Gymnasium calls."""
    from glovla.extras import require

    gym = require("gymnasium")
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="glovla.envs.libero:LiberoObjectEnv")


try:  # registering needs gymnasium; without it the package still imports (the error comes on use)
    register_envs()
except ImportError:  # pragma: no cover - gymnasium ships with LIBERO's dependencies
    pass
