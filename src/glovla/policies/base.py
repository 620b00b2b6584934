"""The policy interface: ``infer(obs) -> {"actions": (H, 7)}`` plus ``reset()``.

Like openpi-client's ``BasePolicy``: local policies, FullVLA policies, remote clients, the scripted
expert and wrappers all implement it. ``obs`` is the observation dict of :mod:`glovla.constants`.
"""

from __future__ import annotations

import abc
from typing import Any, Protocol, runtime_checkable

import numpy as np

from glovla.constants import ACTION_DIM


@runtime_checkable
class Policy(Protocol):
    """Anything with ``infer`` and ``reset``.

    A policy may also have a ``reads_pixels`` attribute (bool; absent means ``True``): ``False``
    says that ``infer`` never reads the camera images (``obs["image"]``, ``obs["wrist_image"]``),
    as for the privileged scripted expert, which reads the simulator's state. The episode runner
    then queries it without rendering a frame (~65 ms each on a software renderer). Every learned
    policy and remote client reads pixels.
    """

    def infer(self, obs: dict) -> dict[str, Any]:
        """Return ``{"actions": array (H, 7)}`` (plus optional extra keys, e.g. timing)."""

    def reset(self) -> None:
        """Forget per-episode state."""


class BasePolicy(abc.ABC):
    """Convenience base class; subclasses implement :meth:`infer` and, if stateful, :meth:`reset`."""

    reads_pixels: bool = True  #: whether :meth:`infer` reads the camera images (see :class:`Policy`)

    @abc.abstractmethod
    def infer(self, obs: dict) -> dict[str, Any]: ...

    def reset(self) -> None:  # noqa: B027 - stateless policies need no reset
        pass


def reads_pixels(policy) -> bool:
    """Whether ``policy``'s ``infer`` reads the camera images: its ``reads_pixels``, ``True`` if absent."""
    return bool(getattr(policy, "reads_pixels", True))


def check_actions(actions, who: str = "policy") -> np.ndarray:
    """Validate a chunk of actions: (H, 7) float, finite, H >= 1. Returns it as float64.

    Raises ``ValueError`` naming ``who`` so that a bad remote reply is easy to trace.
    """
    a = np.asarray(actions, dtype=np.float64)
    if a.ndim == 1 and a.shape[0] == ACTION_DIM:
        a = a[None]
    if a.ndim != 2 or a.shape[1] != ACTION_DIM or a.shape[0] < 1:
        raise ValueError(f"{who} returned actions of shape {a.shape}; expected (H, {ACTION_DIM}) with H >= 1")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{who} returned non-finite actions")
    return a


def clip_to_action_range(actions: np.ndarray) -> np.ndarray:
    """(H, 7) actions clipped to LIBERO's [-1, 1], as robosuite treats any action it is given.

    The public LIBERO evaluations (openpi's LIBERO example, LeRobot's LIBERO env) pass a
    policy's actions to ``env.step`` unchanged, and robosuite then clips the six arm deltas to
    the OSC controller's input range [-1, 1] and uses only the sign of the gripper's. Policies
    that regress normalized actions back to LIBERO's units (LeRobot's ACT, pi0) routinely return
    a gripper of -1.02 or a delta of 1.05; :func:`glovla.sim.validate_action` refuses those, so
    the clients for such policies clip first: the simulator then moves exactly as robosuite
    would have moved it with the unclipped action.
    """
    return np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)
