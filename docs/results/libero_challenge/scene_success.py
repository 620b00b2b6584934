"""Success per LIBERO-Challenge scene and method, from evaluation records alone.

    python docs/results/libero_challenge/scene_success.py DIR [DIR ...]

DIR: an evaluation directory (``records.jsonl``); the last record of each episode counts, errors
as failures. Prints one line per scene: episodes and success % of each method.
"""

import sys
from collections import defaultdict

from glovla.evaluation.protocol import RecordStore

if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    by = defaultdict(list)
    for d in sys.argv[1:]:
        for r in RecordStore(d).latest().values():
            by[(r.get("scene") or "clean", r["method"])].append(bool(r["success"]) and not r.get("error"))
    methods = sorted({m for _, m in by})
    for scene in sorted({s for s, _ in by}):
        cells = [f"{m} {len(by[scene, m]):3d} ep {100 * sum(by[scene, m]) / len(by[scene, m]):5.1f} %"
                 for m in methods if by[scene, m]]
        print(f"{scene:18s} " + "   ".join(cells))
