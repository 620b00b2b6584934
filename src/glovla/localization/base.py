"""The localizer interface, its estimate, and the spec grammar that picks an implementation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from glovla import constants as K
from glovla.errors import UserError

#: The default: the simulator's own centers.
DEFAULT_LOCALIZER = "privileged"


class LocalizerSpecError(UserError, ValueError):
    """A localizer spec that names no localizer or has a bad argument (the message lists the forms)."""


@dataclass(frozen=True)
class Estimate:
    """One localization.

    Attributes:
        object_center: c_hat_o, (3,) m, world frame.
        basket_center: c_hat_b, (3,) m, world frame.
        confidence: in [0, 1]; 0 when the localizer found nothing (its centers are then a guess).
    """

    object_center: np.ndarray
    basket_center: np.ndarray
    confidence: float = 1.0


@runtime_checkable
class Localizer(Protocol):
    """Anything that estimates the two centers from an observation.

    ``period``: how often (control steps) the episode loop asks for a new estimate; between two
    estimates the last one stands (1 = every step). ``reset(sim, seed)`` starts an episode.
    """

    spec: str
    period: int

    def reset(self, sim, seed: int) -> None: ...

    def localize(self, obs: dict, sim) -> Estimate: ...


def apply_estimate(obs: dict, est: Estimate) -> dict:
    """``obs`` with the estimate as the centers the controller reads and the truth kept beside them."""
    out = dict(obs)
    out[K.TRUE_OBJECT_CENTER] = obs.get(K.TRUE_OBJECT_CENTER, obs[K.OBJECT_CENTER])
    out[K.TRUE_BASKET_CENTER] = obs.get(K.TRUE_BASKET_CENTER, obs[K.BASKET_CENTER])
    out[K.OBJECT_CENTER] = np.asarray(est.object_center, dtype=np.float64)
    out[K.BASKET_CENTER] = np.asarray(est.basket_center, dtype=np.float64)
    return out
