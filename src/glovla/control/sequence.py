"""GloVLA on a multi-object task: the hybrid policy of Eq. 10 once per target, in sequence.

The paper's future work names "longer multi-object tasks in which the controller must sequence
multiple local VLA skills". Here a task with targets o_1 .. o_N (:attr:`glovla.sim.tasks.
TaskSpec.targets`) runs N stages, each a :class:`~glovla.control.switching.HybridPolicy` with the
same local policies and transport settings:

    stage k:  app (kappa_{o_k}) -> grasp (pi_g, "pick up the <o_k>") -> trans (kappa_b) -> place (pi_p)

Stage k reads its target from the observation: ``obs[TARGET_CENTERS][k]`` stands in for c_hat_o
(the one target of the single-object policy), and its place mode ends on LIBERO's predicate for
o_k alone (``obs[PLACED][k]``: o_k in the basket) in place of the task's. When stage k ends - by
that guard, or by its place budget, which as in Eq. 11 passes control on rather than ending the
episode - stage k + 1 starts in app at the same t, from wherever the hand is, its gripper open.
The episode ends when the last stage ends (or at the task's step limit, or on the task's success:
all targets in). Budgets N_m are per stage.

The log attributes (:class:`~glovla.control.base.ControllerLog`) are the stages' logs joined in
order; each handoff and exit also names its ``object``.
"""

from __future__ import annotations

import numpy as np

from glovla.constants import OBJECT_CENTER, PLACED, TARGET_CENTERS
from glovla.control.switching import HybridPolicy, Mode


class SequencedHybrid:
    """Stages of :class:`HybridPolicy`, one per target (see the module docstring).

    Args:
        stages: one hybrid policy per target, in the task's order (each built with its target's
            grasp instruction).
        targets: the targets' MuJoCo names, as many as ``stages``.
    """

    def __init__(self, stages: list[HybridPolicy], targets: tuple[str, ...]):
        if len(stages) != len(targets) or not stages:
            raise ValueError(f"SequencedHybrid needs one stage per target; got {len(stages)} stages "
                             f"for targets {list(targets)}")
        self.stages = list(stages)
        self.targets = tuple(targets)
        self.k: int | None = None  # the current stage, None until reset

    # ------------------------------------------------------------------ the current stage
    def _view(self, obs: dict, k: int) -> dict:
        """``obs`` as stage ``k`` sees it: target k's center as c_hat_o."""
        for key in (TARGET_CENTERS, PLACED):
            if key not in obs:
                raise KeyError(f"a multi-object task's observation needs {key!r}; it has {sorted(obs)}")
        centers = np.asarray(obs[TARGET_CENTERS], dtype=float)
        if centers.shape != (len(self.targets), 3):
            raise ValueError(f"obs[{TARGET_CENTERS!r}] must be ({len(self.targets)}, 3) m, got {centers.shape}")
        out = dict(obs)
        out[OBJECT_CENTER] = centers[k]
        return out

    @property
    def stage(self) -> HybridPolicy:
        self._require_reset()
        return self.stages[self.k]

    @property
    def target(self) -> str:
        """MuJoCo name of the target being taken now."""
        self._require_reset()
        return self.targets[self.k]

    @property
    def mode(self) -> Mode | None:
        return None if self.k is None else self.stage.mode

    @property
    def t(self) -> int:
        return self.stage.t

    @property
    def done(self) -> bool:
        """True once the last stage has ended."""
        return self.k is not None and self.k == len(self.stages) - 1 and self.stage.done

    # ------------------------------------------------------------------ the controller protocol
    def reset(self, obs: dict) -> None:
        """Start the episode with the first target's stage in ``app`` at t = 0."""
        self.k = 0
        self.stages[0].reset(self._view(obs, 0))

    def advance(self, obs: dict, success: bool = False) -> Mode:
        """Apply the current stage's guards, its place mode ending on its own target's predicate
        (``obs[PLACED][k]``); a stage that ends hands over to the next at the same t. ``success``,
        the task's predicate, is not read: the runner ends the episode on it."""
        self._require_reset()
        while True:
            stage = self.stage
            stage.advance(self._view(obs, self.k), bool(np.asarray(obs[PLACED])[self.k]))
            if not stage.done or self.k == len(self.stages) - 1:
                return stage.mode
            self.k += 1
            self.stages[self.k].reset(self._view(obs, self.k), t0=stage.t)

    def needs_pixels(self) -> bool:
        return self.stage.needs_pixels()

    def act(self, obs: dict) -> np.ndarray:
        """The current stage's action a_t, (7,) LIBERO OSC_POSE."""
        return self.stage.act(self._view(obs, self.k))

    # ------------------------------------------------------------------ the log, all stages joined
    def _started(self) -> list[tuple[str, HybridPolicy]]:
        self._require_reset()
        return list(zip(self.targets, self.stages))[: self.k + 1]

    @property
    def queries(self) -> int:
        return sum(s.queries for _, s in self._started())

    @property
    def steps_per_mode(self) -> dict:
        out: dict[str, int] = {}
        for _, s in self._started():
            for m, n in s.steps_per_mode.items():
                out[m] = out.get(m, 0) + n
        return out

    @property
    def mode_timeline(self) -> list:
        return [x for _, s in self._started() for x in s.mode_timeline]

    def _joined(self, name: str) -> list[dict]:
        return [{**d, "object": o} for o, s in self._started() for d in getattr(s, name)]

    @property
    def handoffs(self) -> list[dict]:
        return self._joined("handoffs")

    @property
    def exits(self) -> list[dict]:
        return self._joined("exits")

    @property
    def retries(self) -> list[dict]:
        return self._joined("retries")

    @property
    def paths(self) -> list[dict]:
        return self._joined("paths")

    def _require_reset(self) -> None:
        if self.k is None:
            raise RuntimeError("call reset(obs) before advance() or act()")
