"""Executing action chunks: one broker used by both controllers.

A policy answers a query with a chunk of H actions, (H, 7). The broker executes the first
``n_act`` of them, one per control step, and queries again when they run out (the idea of
openpi's ``ActionChunkBroker``). Both :class:`~glovla.control.HybridPolicy` (one broker per local
policy) and :class:`~glovla.control.fullvla.FullVLAController` use it, so chunks are executed the
same way for both methods.
"""

from __future__ import annotations

import numpy as np

from glovla.constants import PROMPT
from glovla.policies.base import Policy, check_actions, reads_pixels


class ChunkBroker:
    """Queue of the first ``n_act`` actions of the latest chunk of ``policy``.

    Args:
        policy: anything with the policy interface (``infer(obs) -> {"actions": (H, 7)}``, ``reset()``).
        n_act: actions executed per chunk before the next query, >= 1.
        who: how error messages name the policy (``"grasp policy"``).
    """

    def __init__(self, policy: Policy, n_act: int, who: str = "policy"):
        if not isinstance(policy, Policy):
            raise TypeError(f"{who} must implement infer(obs) and reset(), got {type(policy).__name__}")
        if not (isinstance(n_act, int) and not isinstance(n_act, bool) and n_act >= 1):
            raise ValueError(f"n_act must be an int >= 1, got {n_act!r}")
        self.policy = policy
        self.n_act = n_act
        self.who = who
        self.reads_pixels = reads_pixels(policy)
        self._queue: list[np.ndarray] = []

    def reset(self) -> None:
        """Start an episode: reset the policy and drop queued actions."""
        self.policy.reset()
        self._queue = []

    def clear(self) -> None:
        """Drop queued actions, so that the next :meth:`next` queries (e.g. on entering a mode)."""
        self._queue = []

    @property
    def empty(self) -> bool:
        """True when the next :meth:`next` queries the policy (and so needs the pixels)."""
        return not self._queue

    @property
    def needs_pixels(self) -> bool:
        """True when the next :meth:`next` queries a policy that reads the camera images."""
        return self.reads_pixels and not self._queue

    def next(self, obs: dict, prompt: str) -> tuple[np.ndarray, bool]:
        """The next action, (7,), and whether the policy was queried for it.

        A query sends ``obs`` with its ``prompt`` replaced; the reply's actions pass
        :func:`glovla.policies.base.check_actions` (shape (H, 7), finite, in [-1, 1]).
        """
        queried = False
        if not self._queue:
            query = dict(obs)
            query[PROMPT] = prompt
            chunk = check_actions(self.policy.infer(query)["actions"], who=self.who)
            self._queue = list(chunk[: self.n_act])
            queried = True
        return self._queue.pop(0), queried
