"""Privileged oracle local policies: the scripted expert's grasp and place behaviour.

They stand in for learned local policies where a test or a benchmark needs a local policy that
works without training (an upper bound for the hybrid policy). Each query returns a chunk of
``H = 1`` action computed from the current simulator state, so the hybrid policy re-queries it
every step.
"""

from __future__ import annotations

from glovla.expert.scripted import ExpertConfig, ScriptedExpert
from glovla.policies.base import BasePolicy

_START = {"grasp": "pregrasp", "place": "lower"}


class OracleLocalPolicy(BasePolicy):
    """The scripted expert from its ``pregrasp`` (grasp) or ``lower`` (place) phase on.

    Args:
        sim: the :class:`~glovla.sim.LiberoSim` the episode runs in (privileged state).
        phase: ``"grasp"`` or ``"place"``.
        seed: seed of the expert's variation.
        reads_pixels: as :class:`~glovla.expert.scripted.ScriptedExpert`'s: ``False`` (the oracle
            reads the simulator's state), ``True`` for a stand-in that costs a learned policy's frames.
    """

    def __init__(self, sim, phase: str, seed: int = 0, config: ExpertConfig | None = None,
                 reads_pixels: bool = False):
        if phase not in _START:
            raise ValueError(f"phase must be one of {sorted(_START)}, got {phase!r}")
        self.phase = phase
        self.reads_pixels = bool(reads_pixels)
        self._expert = ScriptedExpert(sim, seed=seed, config=config, start_phase=_START[phase])

    def reset(self) -> None:
        self._expert.reset()

    def infer(self, obs: dict) -> dict:
        return self._expert.infer(obs)
