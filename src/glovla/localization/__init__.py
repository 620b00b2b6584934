"""Object localization: where the transport controller thinks the target and the basket are (c_hat).

In simulation the paper reads the centers from the simulator; on a robot they come from a
perception stack. A :class:`~glovla.localization.base.Localizer` turns an observation into an
:class:`~glovla.localization.base.Estimate` (both centers and a confidence); the episode loop
writes the estimates into the observation the controller reads and keeps the true centers beside
them, so every record holds the localization error at each handoff (Eq. 12's ||c_hat - c||).

Localizers, by spec (:func:`make_localizer`):

- ``privileged`` - the simulator's centers (default; the paper's simulated numbers);
- ``noisy:SIGMA`` - privileged plus a seeded error: a fixed bias per episode (each axis
  N(0, SIGMA^2), SIGMA in cm) and a per-step jitter of SIGMA / 4;
- ``depth`` - an RGB-D back-projection of a segmentation mask with the camera's intrinsics and
  extrinsics (the simulator's segmentation render stands in for a segmenter);
- ``learned`` / ``learned:CKPT_DIR`` - a small network we train ourselves (``glovla localizer
  train``) finds both centers in the agentview frame, lifted to 3D with the camera's
  calibration; ``learned`` is the shipped checkpoint;
- ``segmenter://HOST:PORT`` - masks from an external segmentation server (e.g. a SAM-family
  model on a GPU machine); the same depth back-projection does the rest.
"""

from glovla.localization.base import Estimate, Localizer, LocalizerSpecError
from glovla.localization.registry import localizer_names, make_localizer

__all__ = ["Estimate", "Localizer", "LocalizerSpecError", "localizer_names", "make_localizer"]
