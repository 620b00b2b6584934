"""Worker resident memory recorded per episode (``worker_rss_mb``) in an evaluation's records.

    PYTHONPATH=src .venv/bin/python docs/results/libero_challenge/worker_rss.py RECORDS.jsonl[.gz] ...
"""

import gzip
import json
import sys

import numpy as np


def main(paths: list[str]) -> None:
    for p in paths:
        opener = gzip.open if p.endswith(".gz") else open
        with opener(p, "rt", encoding="utf-8") as f:
            v = [r["worker_rss_mb"] for r in map(json.loads, f) if r.get("worker_rss_mb")]
        print(f"{p}: {len(v)} episodes with worker RSS: {min(v):.0f}-{max(v):.0f} MB, median {np.median(v):.0f} MB")


if __name__ == "__main__":
    main(sys.argv[1:])
