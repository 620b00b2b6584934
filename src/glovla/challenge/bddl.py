"""A LIBERO-Challenge scene's BDDL: the task's own problem file with the added objects declared.

LIBERO loads the added objects' assets the way it loads any object; the goal, and so LIBERO's
success predicate, is untouched.
"""

from __future__ import annotations

from glovla.challenge.perturbations import SceneBuildError
from glovla.challenge.placement import PLACEMENT, AddedObject


def scene_bddl(source: str, added: tuple[AddedObject, ...]) -> str:
    """``source`` (a LIBERO-Object BDDL text) with ``added`` declared, each parked far away.

    Adds one floor region per object (``glovla_park_i``), the object to ``:objects`` and an
    ``(On obj floor_glovla_park_i)`` to ``:init``. Nothing else changes: same goal, same
    objects of interest, so LIBERO's success predicate is the clean task's.
    """
    if not added:
        return source
    for marker in ("(:regions", "(:objects", "(:init"):
        if source.count(marker) != 1:
            raise SceneBuildError(f"unexpected BDDL layout: {marker!r} appears {source.count(marker)} times")
    x0 = PLACEMENT["park_x"]
    regions = "".join(
        f"\n      (glovla_park_{i}\n          (:target floor)\n          (:ranges (\n"
        f"              ({x0 + 0.3 * i:.3f} 1.000 {x0 + 0.3 * i + 0.01:.3f} 1.010)\n"
        f"            )\n          )\n      )"
        for i in range(len(added))
    )
    objects = "".join(f"\n    {o.name} - {o.category}" for o in added)
    inits = "".join(f"\n    (On {o.name} floor_glovla_park_{i})" for i, o in enumerate(added))
    out = _append_to_block(source, "(:regions", regions)
    out = _append_to_block(out, "(:objects", objects)  # last, so their joints come last
    return _append_to_block(out, "(:init", inits)


def _append_to_block(text: str, head: str, body: str) -> str:
    """Insert ``body`` just before the parenthesis that closes the block opened by ``head``."""
    start = text.index(head)
    depth = 0
    for i in range(start, len(text)):
        if text[i] == "(":
            depth += 1
        elif text[i] == ")":
            depth -= 1
            if depth == 0:
                return text[:i].rstrip() + body + "\n  " + text[i:]
    raise SceneBuildError(f"unbalanced parentheses after {head!r} in the BDDL")
