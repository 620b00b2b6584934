"""Policy wrappers that keep the policy interface."""

from __future__ import annotations

import time

from glovla.policies.base import BasePolicy, Policy, reads_pixels


class TimedPolicy(BasePolicy):
    """Counts queries and the wall time spent inside ``infer`` (s)."""

    def __init__(self, policy: Policy):
        self.policy = policy
        self.reads_pixels = reads_pixels(policy)
        self.queries = 0
        self.seconds = 0.0

    def infer(self, obs: dict) -> dict:
        t = time.perf_counter()
        try:
            return self.policy.infer(obs)
        finally:
            self.seconds += time.perf_counter() - t
            self.queries += 1

    def reset(self) -> None:
        self.policy.reset()
