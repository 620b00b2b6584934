"""Straight law vs clearance planner: success and contacts per planner, from the records.

    PYTHONPATH=src python docs/results/planner/summary.py OUT      # OUT of run.sh
    PYTHONPATH=src python docs/results/planner/summary.py docs/results/planner/records   # the committed ones

Prints a Markdown table: episodes, successes, contact steps per episode, episodes with any
contact, and which objects were touched (the scene's added obstacle carries a LIBERO-Challenge
name such as ``black_book_100``; the rest are the clean layout's neighbours).
"""

import gzip
import json
import sys
from pathlib import Path

from glovla.evaluation.records import read_record


def records_of(out: Path, planner: str) -> list[dict] | None:
    for path, opener in ((out / planner / "records.jsonl", open), (out / f"{planner}.jsonl.gz", gzip.open)):
        if path.is_file():
            with opener(path, "rt") as f:
                return [read_record(json.loads(line)) for line in f if line.strip()]
    return None


def main(out: str) -> None:
    rows = ["| transport | episodes | success | contact steps / ep | episodes with a contact | objects touched |",
            "| --- | --- | --- | --- | --- | --- |"]
    for planner in ("straight", "clearance"):
        rs = records_of(Path(out), planner)
        if rs is None:
            continue
        rs = [r for r in rs if not r.get("error")]
        steps = [r["contacts"]["steps"] for r in rs if r.get("contacts")]
        objects = sorted({o for r in rs if r.get("contacts") for o in r["contacts"]["objects"]})
        rows.append(f"| {planner} | {len(rs)} | {sum(r['success'] for r in rs)} | "
                    f"{sum(steps) / max(1, len(steps)):.2f} | {sum(s > 0 for s in steps)} | {', '.join(objects)} |")
    print("\n".join(rows))


if __name__ == "__main__":
    main(sys.argv[1])
