"""LIBERO adapter: the task table and the environment wrapper.

``from glovla.sim import LiberoSim`` is cheap: LIBERO and MuJoCo are imported when the first
simulator is built, not at import time.
"""

from glovla.sim.env import InvalidActionError, LiberoSim, SimConfig, validate_action
from glovla.sim.tasks import TASKS, TaskSpec, get_task, task_names

__all__ = [
    "TASKS",
    "TaskSpec",
    "get_task",
    "task_names",
    "LiberoSim",
    "SimConfig",
    "InvalidActionError",
    "validate_action",
]
