"""Learned-localizer GloVLA vs privileged GloVLA on the same episodes (by default the committed
Table I records, run 4 = init states 40-49; or PRIVILEGED, records of a privileged run under the
same transport settings as NEW).

    PYTHONPATH=src python docs/results/localization/learned/compare.py NEW [PRIVILEGED]
    PYTHONPATH=src python docs/results/localization/learned/compare.py OUT/eval/clean/records.jsonl
    PYTHONPATH=src python docs/results/localization/learned/compare.py \
        docs/results/localization/learned/records/clean_learned_release.jsonl.gz \
        docs/results/localization/learned/records/clean_privileged_release.jsonl.gz
"""

import collections
import gzip
import json
import sys

import numpy as np

PRIVILEGED = "docs/results/libero_challenge/records/robust/clean.jsonl.gz"


def _errors(records, mode: str) -> list[float]:
    """Localization errors (cm) at the handoffs of ``mode`` (app: the target, trans: the basket)."""
    return [h["localization_error"] * 100 for r in records for h in r["handoffs"]
            if h["mode"] == mode and "localization_error" in h]


def _read(path: str) -> list[dict]:
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as f:
        return [json.loads(line) for line in f]


def main(path: str, privileged: str = PRIVILEGED) -> None:
    new = _read(path)
    priv = {}
    for r in _read(privileged):
        if r["method"] == "glovla" and r["init_index"] >= 40:
            priv[(r["task"], r["init_index"])] = r  # the last record of an episode is the current one
    by = collections.defaultdict(list)
    for r in new:
        by[r["task"]].append(r)
    print("| task | episodes | learned | privileged (same episodes) | approach error median cm "
          "| basket error median cm | grasp by budget |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    n_all = s_all = p_all = 0
    for task in sorted(by):
        rs = by[task]
        s = sum(r["success"] for r in rs)
        p = sum(bool(priv.get((task, r["init_index"]), {}).get("success")) for r in rs)
        err = _errors(rs, "app")
        basket = _errors(rs, "trans")
        budget = sum(any(x["mode"] == "grasp" and x["guard"] == "budget" for x in r["exits"]) for r in rs)
        print(f"| {task} | {len(rs)} | {s} | {p} | {np.median(err):.2f} | {np.median(basket):.2f} | {budget} |")
        n_all, s_all, p_all = n_all + len(rs), s_all + s, p_all + p
    print(f"| all | {n_all} | {s_all} ({100 * s_all / n_all:.1f} %) | {p_all} ({100 * p_all / n_all:.1f} %) | | | |")
    app, trans = _errors(new, "app"), _errors(new, "trans")
    print(f"\napproach error median {np.median(app):.2f} cm (p95 {np.percentile(app, 95):.2f}), basket at the "
          f"transport handoff {np.median(trans):.2f} cm (p95 {np.percentile(trans, 95):.2f}); "
          f"{np.mean([r['policy_queries'] for r in new]):.1f} policy queries / episode; "
          f"{sum(bool(r['error']) for r in new)} errors")


if __name__ == "__main__":
    main(*sys.argv[1:3])
