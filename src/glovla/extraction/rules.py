"""The clip rules of Sec. III-B (Eqs. 2-6) as pure functions over one demo's arrays.

A demo of ``T`` steps is given as arrays indexed by the control step ``t = 0 .. T-1``:

- ``eef_pos`` (T, 3), m: end-effector position p^ee_t;
- ``gripper_action`` (T,): the 7th action coordinate in LIBERO's convention (-1 open, +1 close),
  converted to the paper's ``g`` by :func:`glovla.gripper.libero_to_paper` and nowhere else;
- ``finger_qpos`` (T, 2), m: observed finger-joint positions G_t;
- ``object_center``, ``basket_center`` (T, 3) or (3,), m: c_o and c_b.

Clips are half-open index ranges ``[t0, t1)``; ``min`` of an empty set is ``math.inf`` and clip
endpoints are clamped to ``T`` (Sec. III-B).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from glovla.gripper import commanded_open, libero_to_paper, observed_open


@dataclass(frozen=True)
class ExtractionConfig:
    """Extraction radii and the release tail of Sec. III-B.

    Attributes:
        r_o: grasp-region radius around the object center, m (Eq. 2).
        r_b: place-region radius around the basket center, m (Eq. 2).
        place_tail: steps kept after the first release command's step, t_p^1 = t_p^r + place_tail
            (the paper uses 9: the release step and the eight subsequent steps).

    Why 0.20 m / 0.20 m: in the paper's extraction-radius ablation (Fig. 5, ``fig:ablation-radius``)
    success stays >= 80 % over the whole swept range (r_o, r_b) = (10, 10) .. (30, 20) cm, and
    (20, 20) cm sits mid-sweep with 100 % on every condition (clean, clutter, distraction,
    obstruction, illumination, visual shift). Our scripted demos also hover ~6-10 cm above the
    object top before descending, so a radius well above that keeps the pre-grasp hover in the clip.
    """

    r_o: float = 0.20
    r_b: float = 0.20
    place_tail: int = 9

    def __post_init__(self):
        for name in ("r_o", "r_b"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"ExtractionConfig.{name} must be a finite radius > 0 m, got {value!r}")
        if not (isinstance(self.place_tail, int) and self.place_tail >= 1):
            raise ValueError(f"ExtractionConfig.place_tail must be an int >= 1 step, got {self.place_tail!r}")


@dataclass(frozen=True)
class ClipIndices:
    """The clip boundaries of one demo (Eqs. 3-6), as step indices.

    Every index is an ``int``, or ``math.inf`` when its defining set is empty (or depends on an
    index that is). ``t_g1`` and ``t_p1`` are clip endpoints and are clamped to ``T``.

    Attributes:
        t_g0: grasp-clip start, Eq. 3.
        t_gc: first close command at or after t_g0, Eq. 4.
        t_g1: grasp-clip end (exclusive), Eq. 5: first exit from the object region + 1.
        t_p0: place-clip start, Eq. 6.
        t_pr: first release command at or after t_p0.
        t_p1: place-clip end (exclusive), t_pr + place_tail.
        T: demo length in steps.
        retained: True iff t_g0, t_gc, t_p0 and t_pr are all finite.
        reason: why the demo is not retained (None when it is).
    """

    t_g0: float
    t_gc: float
    t_g1: float
    t_p0: float
    t_pr: float
    t_p1: float
    T: int
    retained: bool
    reason: str | None = None

    @staticmethod
    def _slice(start, stop, T: int) -> slice | None:
        if math.isinf(start) or math.isinf(stop):
            return None
        return slice(min(int(start), T), min(int(stop), T))

    @property
    def grasp_slice(self) -> slice | None:
        """``slice(t_g0, t_g1)`` clamped to T, or None when the grasp clip does not exist."""
        return self._slice(self.t_g0, self.t_g1, self.T)

    @property
    def place_slice(self) -> slice | None:
        """``slice(t_p0, t_p1)`` clamped to T, or None when the place clip does not exist."""
        return self._slice(self.t_p0, self.t_p1, self.T)

    def to_dict(self) -> dict:
        """JSON-safe dict of all fields; ``math.inf`` becomes None."""
        out = {}
        for name in ("t_g0", "t_gc", "t_g1", "t_p0", "t_pr", "t_p1"):
            value = getattr(self, name)
            out[name] = None if math.isinf(value) else int(value)
        out.update(T=int(self.T), retained=bool(self.retained), reason=self.reason)
        return out


def distances(eef_pos, center) -> np.ndarray:
    """d_j(t) = ||p^ee_t - c_j||_2 (Sec. III-B). eef_pos (T, 3) m, center (T, 3) or (3,) m -> (T,) m."""
    p = np.asarray(eef_pos, dtype=float)
    c = np.asarray(center, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"eef_pos must have shape (T, 3), got {p.shape}")
    if c.shape not in ((3,), p.shape):
        raise ValueError(f"center must have shape (3,) or {p.shape}, got {c.shape}")
    return np.linalg.norm(p - c, axis=-1)


def _first(mask: np.ndarray, start: float) -> float:
    """min{t >= start : mask[t]}, with min of the empty set = math.inf."""
    if math.isinf(start):
        return math.inf
    hits = np.flatnonzero(mask[int(start):])
    return int(start) + int(hits[0]) if hits.size else math.inf


def _check(name: str, value, shape: tuple) -> np.ndarray:
    """``value`` as a finite float array of ``shape``, where the entry "T" matches any length."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != len(shape) or any(want != "T" and want != n for want, n in zip(shape, arr.shape)):
        want = "(" + ", ".join(map(str, shape)) + ("," if len(shape) == 1 else "") + ")"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values")
    return arr


def extract_clip_indices(
    eef_pos,
    gripper_action,
    finger_qpos,
    object_center,
    basket_center,
    config: ExtractionConfig = ExtractionConfig(),
) -> ClipIndices:
    """Grasp and place clip boundaries of one demo (Eqs. 3-6); see the module docstring for shapes.

    Raises ValueError naming the offending input when a shape, the length T or a value is wrong.
    """
    arrays = {
        "eef_pos": _check("eef_pos", eef_pos, ("T", 3)),
        "gripper_action": _check("gripper_action", gripper_action, ("T",)),
        "finger_qpos": _check("finger_qpos", finger_qpos, ("T", 2)),
    }
    T = arrays["eef_pos"].shape[0]
    if T == 0:
        raise ValueError("eef_pos is empty: a demo needs T >= 1 steps")
    for name, arr in arrays.items():
        if arr.shape[0] != T:
            raise ValueError(f"{name} has {arr.shape[0]} steps but eef_pos has T={T}")
    centers = {}
    for name, value in (("object_center", object_center), ("basket_center", basket_center)):
        centers[name] = _check(name, value, (3,) if np.ndim(value) == 1 else (T, 3))

    r_o, r_b = config.r_o, config.r_b
    # Region membership d_j(t) <= r_j is Eq. 2's R^clip_j.
    d_o = distances(arrays["eef_pos"], centers["object_center"])
    d_b = distances(arrays["eef_pos"], centers["basket_center"])
    cmd_open = commanded_open(libero_to_paper(arrays["gripper_action"]))  # O^cmd_t = 1[g_t > 0.5]
    obs_open = observed_open(arrays["finger_qpos"])  # O^obs_t = 1[max_k |G_t,k| >= 0.02 m]

    t_g0 = _first((d_o <= r_o) & cmd_open & obs_open, 0)  # Eq. 3
    t_gc = _first(~cmd_open, t_g0)  # Eq. 4
    # Eq. 5, clip includes the exit step; never exits -> min(inf + 1, T) = T (covers the remainder).
    t_g1 = math.inf if math.isinf(t_gc) else min(_first(d_o > r_o, t_gc) + 1, T)
    t_p0 = _first((d_b <= r_b) & (~cmd_open | ~obs_open), t_g1)  # Eq. 6
    t_pr = _first(cmd_open, t_p0)  # first release command
    t_p1 = math.inf if math.isinf(t_pr) else min(t_pr + config.place_tail, T)  # t_p^1 = t_p^r + 9

    reason = None
    if math.isinf(t_g0):
        reason = (
            f"no grasp start: end effector never within r_o={r_o:.2f} m of the object "
            "with the gripper open by both signals"
        )
    elif math.isinf(t_gc):
        reason = f"no close command after t_g0={t_g0}"
    elif math.isinf(t_p0):
        reason = (
            f"no place start: end effector never within r_b={r_b:.2f} m of the basket "
            f"while holding (commanded or observed closed) after t_g1={t_g1}"
        )
    elif math.isinf(t_pr):
        reason = f"no release command after t_p0={t_p0}"
    return ClipIndices(t_g0, t_gc, t_g1, t_p0, t_pr, t_p1, T=T, retained=reason is None, reason=reason)
