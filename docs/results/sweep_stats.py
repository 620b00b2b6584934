"""How a sweep ran, from its records: elapsed time, episodes per hour, memory per worker.

    python docs/results/sweep_stats.py DIR_OR_FILE... [--plot rss.png]

Reads ``records.jsonl`` (or ``.jsonl.gz``) files, or the ``records.jsonl`` of directories. Records
of schema 5 on (``worker_pid``, ``finished_unix_s``) give, per method, the span from the first to
the last episode's end, episodes per hour over it, and the mean episode wall time; and per worker
process its episodes and resident memory (first, median, max, last MiB) over the run, so a
growing worker shows. Older records lack the fields and are counted apart. ``--plot`` draws each
worker's resident memory against the time since the sweep's first record (matplotlib).

The span misses the time before the first episode ended (start-up, the first scene build), and a
sweep that was stopped and resumed counts the pause: read it next to the run's own log.
"""

from __future__ import annotations

import argparse
import gzip
import json
from collections import defaultdict
from pathlib import Path

import numpy as np


def read(paths) -> list[dict]:
    out = []
    for p in map(Path, paths):
        p = p / "records.jsonl" if p.is_dir() else p
        opener = gzip.open if p.suffix == ".gz" else open
        with opener(p, "rt", encoding="utf-8") as fh:
            out += [json.loads(line) for line in fh if line.strip()]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paths", nargs="+")
    ap.add_argument("--plot", help="PNG of resident memory per worker over the run")
    args = ap.parse_args()
    recs = read(args.paths)
    timed = [r for r in recs if r.get("finished_unix_s") is not None and r.get("worker_pid") is not None]
    print(f"{len(recs)} records, {len(timed)} with worker and end time (schema 5 on)")
    if not timed:
        return
    t0 = min(r["finished_unix_s"] for r in timed)
    t1 = max(r["finished_unix_s"] for r in timed)
    workers = sorted({r["worker_pid"] for r in timed})
    print(f"span {(t1 - t0) / 3600:.2f} h over {len(workers)} worker processes; "
          f"{len(timed) / max(t1 - t0, 1e-9) * 3600:.0f} episodes/h in all")
    by_method = defaultdict(list)
    for r in timed:
        by_method[r["method"]].append(r)
    for method, rs in sorted(by_method.items()):
        wall = np.array([r.get("wall_s", 0.0) for r in rs])
        print(f"  {method:<8} {len(rs):5d} episodes, mean wall {wall.mean():.2f} s/episode "
              f"(summed {wall.sum() / 3600:.2f} h of worker time)")
    print(f"{'worker':>8} {'episodes':>8} {'first':>7} {'median':>7} {'max':>7} {'last':>7}  MiB resident")
    series = {}
    for pid in workers:
        rs = sorted((r for r in timed if r["worker_pid"] == pid), key=lambda r: r["finished_unix_s"])
        rss = np.array([r.get("worker_rss_mb") or np.nan for r in rs], dtype=float)
        series[pid] = (np.array([r["finished_unix_s"] - t0 for r in rs]) / 3600, rss)
        print(f"{pid:>8} {len(rs):>8} {rss[0]:7.0f} {np.nanmedian(rss):7.0f} {np.nanmax(rss):7.0f} {rss[-1]:7.0f}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 3.5))
        for pid, (t, rss) in series.items():
            ax.plot(t, rss, ".", ms=2, label=f"worker {pid}")
        ax.set_xlabel("hours since the first record")
        ax.set_ylabel("resident memory (MiB)")
        ax.legend(fontsize=7, markerscale=4)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"plot -> {args.plot}")


if __name__ == "__main__":
    main()
