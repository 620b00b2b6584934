"""Gripper conventions: LIBERO's action sign versus the paper's g, and the observed-open test.

LIBERO (robosuite) commands the gripper with the 7th action coordinate ``a`` in [-1, 1], where
-1 opens and +1 closes. The paper (Eq. 1) writes the gripper as ``g`` in [0, 1] with 1 = open.
The two are related by ``g = (1 - a) / 2`` and ``a = 1 - 2 g``; this module is the only place
that converts, and every rule of the paper that reads ``g`` goes through :func:`libero_to_paper`.
"""

from __future__ import annotations

import numpy as np

#: Sec. III-B: the gripper is observed open when max_k |G_t,k| >= 0.02 m.
OBSERVED_OPEN_APERTURE_M = 0.02
#: Sec. III-B: commanded open when g_t > 0.5 (paper convention).
COMMANDED_OPEN_THRESHOLD = 0.5

LIBERO_OPEN = -1.0
LIBERO_CLOSE = 1.0


def libero_to_paper(a):
    """LIBERO gripper action ``a`` (-1 open, +1 close) -> paper ``g = (1 - a) / 2`` (1 open).

    Accepts a scalar or an array; returns the same shape (float).
    """
    return (1.0 - np.asarray(a, dtype=float)) / 2.0


def paper_to_libero(g):
    """Paper gripper ``g`` in [0, 1] (1 open) -> LIBERO action ``a = 1 - 2 g`` (-1 open)."""
    return 1.0 - 2.0 * np.asarray(g, dtype=float)


def commanded_open(g):
    """O^cmd_t = 1[g_t > 0.5] on the paper's g (Sec. III-B). Returns bool (array)."""
    return np.asarray(g, dtype=float) > COMMANDED_OPEN_THRESHOLD


def aperture(finger_qpos):
    """Aperture proxy G_bar_t = max_k |G_t,k| over the two finger joints; (..., 2) -> (...), m."""
    q = np.asarray(finger_qpos, dtype=float)
    if q.shape[-1] != 2:
        raise ValueError(f"finger positions must have a trailing axis of 2, got shape {q.shape}")
    return np.max(np.abs(q), axis=-1)


def observed_open(finger_qpos):
    """O^obs_t = 1[max_k |G_t,k| >= 0.02 m] (Sec. III-B); (..., 2) -> bool (...)."""
    return aperture(finger_qpos) >= OBSERVED_OPEN_APERTURE_M
