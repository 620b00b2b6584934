"""The FullVLA baseline behind the same stepping interface as :class:`~glovla.control.HybridPolicy`.

One policy controls the whole episode with the original instruction; its chunks are executed the
same way as the local policies' (the first ``n_act`` actions of each chunk, then a re-query).
"""

from __future__ import annotations

import numpy as np

from glovla.constants import PROMPT
from glovla.policies.base import Policy, check_actions


class FullVLAController:
    """pi(A_t | o_t, ell) for every step; ``advance`` / ``needs_pixels`` / ``act`` like HybridPolicy.

    Args:
        policy: the full-trajectory policy (policy interface).
        instruction: the task's original instruction ell.
        n_act: actions executed per chunk before re-querying.
    """

    mode = "full"

    def __init__(self, policy: Policy, instruction: str, n_act: int = 8):
        if not isinstance(policy, Policy):
            raise TypeError(f"policy must implement infer(obs) and reset(), got {type(policy).__name__}")
        if not (isinstance(n_act, int) and n_act >= 1):
            raise ValueError(f"n_act must be an int >= 1, got {n_act!r}")
        self.policy = policy
        self.instruction = instruction
        self.n_act = n_act

    def reset(self, obs: dict) -> None:
        self.policy.reset()
        self._queue: list[np.ndarray] = []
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
        return not self._queue

    def act(self, obs: dict) -> np.ndarray:
        if not self._queue:
            query = dict(obs)
            query[PROMPT] = self.instruction
            chunk = check_actions(self.policy.infer(query)["actions"], who="FullVLA policy")
            self.queries += 1
            self._queue = list(chunk[: self.n_act])
        self.steps_per_mode["full"] += 1
        self.t += 1
        return self._queue.pop(0)
