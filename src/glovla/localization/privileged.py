"""The simulator's own centers (the paper's simulated setting)."""

from __future__ import annotations

from glovla import constants as K
from glovla.localization.base import Estimate


class PrivilegedLocalizer:
    """c_hat = c: the centers of the target's and the basket's collision boxes, every step."""

    spec = "privileged"
    period = 1

    def reset(self, sim, seed: int) -> None:
        pass

    def localize(self, obs: dict, sim) -> Estimate:
        return Estimate(obs.get(K.TRUE_OBJECT_CENTER, obs[K.OBJECT_CENTER]),
                        obs.get(K.TRUE_BASKET_CENTER, obs[K.BASKET_CENTER]), 1.0)
