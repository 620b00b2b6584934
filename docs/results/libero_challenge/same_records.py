"""Compare two evaluation directories episode by episode, timings and machine facts left out.

    python docs/results/libero_challenge/same_records.py OLD_DIR NEW_DIR [--ignore FIELD ...] [--only-new]

Prints the episodes whose records differ (and in which fields) and exits 1 if any does: the
check that a code change left the episodes of a fixed revision's policies and scenes unchanged.
``--ignore transport_config`` leaves out a field that differs by design (a changed default);
``--only-new`` compares just the episodes NEW_DIR holds (OLD_DIR may hold more).
"""

import sys

from glovla.evaluation.protocol import RecordStore
from glovla.evaluation.records import MACHINE_FIELDS

# Not outcomes: timings and the worker's memory, the record format, and the rendering profile
# (records made before profiles existed have none; "faithful" and robosuite's renderer draw the
# same pixels, and a "fast" run has its own policy id, so it never pairs with another's episodes).
TIMINGS = MACHINE_FIELDS | {"render_profile", "traceback", "schema"}


def main(old: str, new: str, ignore=(), only_new: bool = False) -> int:
    a, b = RecordStore(old).latest(), RecordStore(new).latest()
    if only_new:
        a = {k: v for k, v in a.items() if k in b}
    if set(a) != set(b):
        print(f"different episodes: {len(set(a) ^ set(b))} recorded in only one directory")
        return 1
    bad = 0
    for k in sorted(a, key=str):
        fields = sorted(f for f in set(a[k]) | set(b[k])
                        if f not in TIMINGS and f not in ignore and a[k].get(f) != b[k].get(f))
        if fields:
            bad += 1
            print("differs:", k, fields)
    print(f"{len(a)} episodes, {bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--ignore", nargs="*", default=())
    ap.add_argument("--only-new", action="store_true")
    a = ap.parse_args()
    sys.exit(main(a.old, a.new, set(a.ignore), a.only_new))
