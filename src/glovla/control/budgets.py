"""Step budgets of the local modes from the demos the local policies learn from (Eq. 11).

The budget N_m bounds a mode that is failing (B_m = 1[t - t_m >= N_m] passes control on); it
must not cut short a mode that is doing what the demos do. So the budgets of the two learned
modes are set from how long the expert itself took in them, in the demos the clips are cut from:

| mode | the expert's duration in one demo (steps) | the event, as the switching policy sees it |
| --- | --- | --- |
| grasp | from t_g^0 (Eq. 3) to the first step with z_o >= z_o(0) + lift_margin | the lift guard |
| place | from t_p^0 (Eq. 6) to the demo's end | success (demos end a few settle steps after it) |

and N_m = ceil(BUDGET_FACTOR x the longest such duration over the demos): a learned policy may
take up to twice the slowest demonstration. The place duration runs to the demo's end, not to
the place clip's end (t_p^r + 9, Sec. III-B): an object can stay caught in the open fingers
after the release (LIBERO-Object's orange juice carton hangs on a finger pad for up to ~60 steps
in our demos) and the episode succeeds only once it falls.
"""

from __future__ import annotations

import math

import numpy as np

#: N_m = ceil(BUDGET_FACTOR x the slowest demo's duration of mode m)
BUDGET_FACTOR = 2.0


def grasp_duration(object_z, t_g0, lift_margin: float) -> int | None:
    """Steps from the grasp clip's start t_g^0 to the first step whose object height is at least
    ``lift_margin`` (m) above the height at t = 0 (the lift guard of Eq. 11); None when the demo
    has no grasp clip or never lifts. ``object_z`` (T,) m."""
    z = np.asarray(object_z, dtype=float)
    if z.ndim != 1 or len(z) == 0:
        raise ValueError(f"object_z must be a non-empty (T,) array of heights in m, got shape {z.shape}")
    if t_g0 is None or (isinstance(t_g0, float) and math.isinf(t_g0)):
        return None
    t_g0 = int(t_g0)
    lifted = np.flatnonzero(z[t_g0:] >= z[0] + lift_margin)
    return int(lifted[0]) if len(lifted) else None


def place_duration(T: int, t_p0) -> int | None:
    """Steps from the place clip's start t_p^0 to the demo's end (T steps); None without a place clip."""
    if t_p0 is None or (isinstance(t_p0, float) and math.isinf(t_p0)):
        return None
    if not 0 <= int(t_p0) <= int(T):
        raise ValueError(f"t_p0 = {t_p0} lies outside the demo's {T} steps")
    return int(T) - int(t_p0)


def budget_of(durations, factor: float = BUDGET_FACTOR) -> int | None:
    """ceil(factor x max(durations)) steps; None when no duration is known."""
    known = [int(d) for d in durations if d is not None]
    if not known:
        return None
    if not (math.isfinite(factor) and factor >= 1):
        raise ValueError(f"factor must be finite and >= 1, got {factor!r}")
    return max(1, math.ceil(factor * max(known)))


def budgets_from_durations(grasp, place, factor: float = BUDGET_FACTOR) -> dict[str, int | None]:
    """``{"N_grasp": ..., "N_place": ...}`` from the demos' grasp and place durations (steps)."""
    return {"N_grasp": budget_of(grasp, factor), "N_place": budget_of(place, factor)}
