"""LIBERO adapter: the task table and the environment wrapper.

``from glovla.sim import LiberoSim`` is cheap: LIBERO and MuJoCo are imported when the first
simulator is built, not at import time.
"""

from glovla.sim.tasks import TASKS, TaskSpec, get_task, task_names
from glovla.sim.env import LiberoSim, SimConfig, InvalidActionError, validate_action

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
