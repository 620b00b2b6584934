"""GloVLA's failed episodes of an evaluation, as a LIST for ``run.sh`` (one line per episode).

    python docs/results/recovery/failure_list.py DIR [--group G ...] [--phase PHASE] > LIST

DIR: an evaluation directory (``records.jsonl``); the last record of each episode counts. Prints
``task@init scene`` for every GloVLA episode that failed without an error, in the order task,
scene, init state. ``--group``: only scenes of these groups (``glovla.evaluation.tables.scene_group``:
a perturbation type of the easy tier, e.g. ``visual_shift``, or ``easy`` for all five, ``medium``,
``hard``, ``clean``). ``--phase``: only failures of that phase (``glovla.evaluation.tables.failure_phase``'s
keys: ``"grasp budget"`` is the failure-by-phase table's "grasp: no lift"). ``--join``: one line
per (task, init state) with all its failed scenes, ``task@init scene scene ...``, so that
``run.sh`` runs each line's scenes in one evaluation on its workers (one process start per line,
not per episode). A summary goes to stderr.
"""

import argparse
import sys
from collections import Counter

from glovla.evaluation.protocol import RecordStore
from glovla.evaluation.tables import failure_phase, scene_group

EASY = {"clutter", "distraction", "illumination", "obstruction", "visual_shift"}


def lines(got: list[dict], join: bool = False) -> list[str]:
    """``task@init scene`` per failure, or with ``join`` one line per (task, init state) listing
    its scenes in order."""
    if not join:
        return [f"{r['task']}@{r['init_index']} {r.get('scene') or 'clean'}" for r in got]
    by: dict[tuple, list[str]] = {}
    for r in sorted(got, key=lambda r: (r["task"], r["init_index"], r.get("scene") or "")):
        by.setdefault((r["task"], r["init_index"]), []).append(r.get("scene") or "clean")
    return [f"{t}@{i} {' '.join(scenes)}" for (t, i), scenes in by.items()]


def failures(records, groups=(), phase=None) -> list[dict]:
    """GloVLA's failed, error-free records among ``records`` in ``groups`` (all if empty) and
    ``phase`` (any if None), sorted by task, scene and init state."""
    want = set(groups)
    if "easy" in want:
        want |= EASY
    out = []
    for r in records:
        if r["method"] != "glovla" or r.get("success") or r.get("error"):
            continue
        if want and scene_group(r.get("scene")) not in want:
            continue
        if phase is not None and failure_phase(r) != phase:
            continue
        out.append(r)
    return sorted(out, key=lambda r: (r["task"], r.get("scene") or "", r["init_index"]))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--group", nargs="*", default=[])
    ap.add_argument("--phase")
    ap.add_argument("--join", action="store_true")
    a = ap.parse_args()
    got = failures(RecordStore(a.dir).latest().values(), a.group, a.phase)
    for line in lines(got, a.join):
        print(line)
    print(f"{len(got)} GloVLA failures; by phase: {dict(Counter(failure_phase(r) for r in got))}", file=sys.stderr)
