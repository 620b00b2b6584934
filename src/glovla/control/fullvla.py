"""The FullVLA baseline behind the same stepping interface as :class:`~glovla.control.HybridPolicy`.

One policy controls the whole episode with the original instruction; its chunks are executed the
same way as the local policies' (the first ``n_act`` actions of each chunk, then a re-query).
"""

from __future__ import annotations

import numpy as np

from glovla.control.chunking import ChunkBroker
from glovla.policies.base import Policy


class FullVLAController:
    """pi(A_t | o_t, ell) for every step; ``advance`` / ``needs_pixels`` / ``act`` like HybridPolicy.

    Args:
        policy: the full-trajectory policy (policy interface).
        instruction: the task's original instruction ell.
        n_act: actions executed per chunk before re-querying.
    """

    mode = "full"

    def __init__(self, policy: Policy, instruction: str, n_act: int = 8):
        self._broker = ChunkBroker(policy, n_act, who="FullVLA policy")
        self.policy = policy
        self.instruction = instruction
        self.n_act = n_act

    def reset(self, obs: dict) -> None:
        self._broker.reset()
        self.t = 0
        self.queries = 0
        self.steps_per_mode = {"full": 0}
        self.mode_timeline = [(0, "full")]
        self.handoffs: list[dict] = []
        self.exits: list[dict] = []  # one mode, never left

    @property
    def done(self) -> bool:
        return False  # the episode ends on success or at the suite's step limit

    def advance(self, obs: dict, success: bool = False) -> str:
        return self.mode

    def needs_pixels(self) -> bool:
        return self._broker.needs_pixels

    def act(self, obs: dict) -> np.ndarray:
        action, queried = self._broker.next(obs, self.instruction)
        self.queries += int(queried)
        self.steps_per_mode["full"] += 1
        self.t += 1
        return action
