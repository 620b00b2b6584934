"""Check our axis of every object-suite variant against LIBERO-Plus's own task_classification.json.

The file is in LIBERO-Plus's GitHub repository (libero/libero/benchmark/task_classification.json),
not in the PyPI wheel; pass its path:

    PYTHONPATH=src .venv/bin/python docs/results/libero_plus/check_classification.py PATH
"""

import json
import sys
from collections import Counter

from glovla.liberoplus import AXES, parse_variant


def main(path: str) -> int:
    category = {axis: cat for axis, (cat, _) in AXES.items()}
    rows = json.load(open(path, encoding="utf-8"))["libero_object"]
    bad = [r["name"] for r in rows if category[parse_variant(r["name"]).axis] != r["category"]]
    print(f"{len(rows)} variants, {len(rows) - len(bad)} agree; per category: "
          f"{dict(Counter(r['category'] for r in rows))}")
    for name in bad[:20]:
        print("  disagrees:", name)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
