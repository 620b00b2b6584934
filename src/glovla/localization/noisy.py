"""Privileged centers plus a seeded error model, for controlled sweeps of localization error.

Per episode each center gets a fixed bias b ~ N(0, sigma^2 I) (3D, sigma in m), and every
estimate adds a jitter j ~ N(0, (sigma / 4)^2 I): ``c_hat = c + b + j``. The expected error norm
is about 1.6 sigma (the norm of a 3D Gaussian). The generator is seeded by the episode's seed, so
an episode is reproducible and two localizers with different sigma see the same directions.
"""

from __future__ import annotations

import numpy as np

from glovla import constants as K
from glovla.localization.base import Estimate

#: jitter std as a fraction of sigma
JITTER_FRACTION = 0.25


class NoisyLocalizer:
    """``noisy:SIGMA``: see the module docstring. ``sigma_cm`` >= 0 (0 is the privileged localizer)."""

    period = 1

    def __init__(self, sigma_cm: float):
        if not np.isfinite(sigma_cm) or sigma_cm < 0:
            raise ValueError(f"noisy localizer: sigma must be a finite number of cm >= 0, got {sigma_cm}")
        self.sigma = float(sigma_cm) / 100.0
        self.spec = f"noisy:{sigma_cm:g}"
        self._rng = np.random.default_rng(0)
        self._bias = np.zeros((2, 3))

    def reset(self, sim, seed: int) -> None:
        self._rng = np.random.default_rng([int(seed) % (2**32), 0x10C])
        unit = self._rng.normal(size=(2, 3))
        self._bias = self.sigma * unit  # the same directions for every sigma

    def localize(self, obs: dict, sim) -> Estimate:
        jitter = JITTER_FRACTION * self.sigma * self._rng.normal(size=(2, 3))
        c_o = np.asarray(obs.get(K.TRUE_OBJECT_CENTER, obs[K.OBJECT_CENTER]), dtype=np.float64)
        c_b = np.asarray(obs.get(K.TRUE_BASKET_CENTER, obs[K.BASKET_CENTER]), dtype=np.float64)
        return Estimate(c_o + self._bias[0] + jitter[0], c_b + self._bias[1] + jitter[1], 1.0)
