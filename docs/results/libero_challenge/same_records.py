"""Compare two evaluation directories episode by episode, timings and machine facts left out.

    python docs/results/libero_challenge/same_records.py OLD_DIR NEW_DIR

Prints the episodes whose records differ (and in which fields) and exits 1 if any does: the
check that a code change left the episodes of a fixed revision's policies and scenes unchanged.
"""

import sys

from glovla.evaluation.protocol import RecordStore
from glovla.evaluation.records import MACHINE_FIELDS

# Not outcomes: timings and the worker's memory, the record format, and the rendering profile
# (records made before profiles existed have none; "faithful" and robosuite's renderer draw the
# same pixels, and a "fast" run has its own policy id, so it never pairs with another's episodes).
TIMINGS = MACHINE_FIELDS | {"render_profile", "traceback", "schema"}


def main(old: str, new: str) -> int:
    a, b = RecordStore(old).latest(), RecordStore(new).latest()
    if set(a) != set(b):
        print(f"different episodes: {len(set(a) ^ set(b))} recorded in only one directory")
        return 1
    bad = 0
    for k in sorted(a, key=str):
        fields = sorted(f for f in set(a[k]) | set(b[k]) if f not in TIMINGS and a[k].get(f) != b[k].get(f))
        if fields:
            bad += 1
            print("differs:", k, fields)
    print(f"{len(a)} episodes, {bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
