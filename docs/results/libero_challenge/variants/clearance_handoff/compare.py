"""The clearance handoff against the main result, on the episodes both have.

    python docs/results/libero_challenge/variants/clearance_handoff/compare.py MAIN_DIR VARIANT_DIR [NAME=VALUE ...]

MAIN_DIR holds the main result's records (both methods, the paper's fixed handoff; e.g. the
committed ``records/robust/challenge.jsonl.gz`` unpacked into ``DIR/records.jsonl``), VARIANT_DIR
the variant's GloVLA records (``run.sh``). For every (scene, task, init state) the variant has and
MAIN_DIR has for both methods, prints success per group (all, clean, each easy perturbation type,
medium, hard) and per task: FullVLA and GloVLA from MAIN_DIR, GloVLA from VARIANT_DIR, and the
variant's gap to FullVLA. Main records under transport settings other than today's defaults
(that the evaluator would run again) are left out, and so are the variant's records under
settings other than the defaults plus the overrides given (default ``handoff=clearance``; both
handoffs: ``handoff=clearance place_height=release``).
"""

import sys
from collections import Counter

from glovla.evaluation.protocol import RecordStore, resolved_transport
from glovla.evaluation.reuse import same_under_budgets
from glovla.evaluation.tables import scene_group

MAIN = resolved_transport({})


def under(r: dict, want: dict) -> bool:
    have = {k: (r.get("transport_config") or {}).get(k, v) for k, v in MAIN.items()}
    return have == want or same_under_budgets(r, have, want)


def main(main_dir: str, variant_dir: str, *overrides: str) -> int:
    variant = resolved_transport(dict(o.split("=", 1) for o in (overrides or ("handoff=clearance",))))
    base = {k[1:5]: v for k, v in RecordStore(main_dir).latest().items() if under(v, MAIN)}
    var = {k[1:4]: v for k, v in RecordStore(variant_dir).latest().items()
           if k[4] == "glovla" and under(v, variant)}
    keys = sorted((k for k in var if (*k, "fullvla") in base and (*k, "glovla") in base), key=str)
    n, ok = Counter(), Counter()
    for k in keys:
        scene, task, _ = k
        cols = {"fullvla": base[(*k, "fullvla")], "glovla": base[(*k, "glovla")], "clearance": var[k]}
        for col, r in cols.items():
            for g in ("all", scene_group(scene), f"task {task}"):
                n[(g, col)] += 1
                ok[(g, col)] += bool(r["success"]) and not r.get("error")
    groups = sorted({g for g, _ in n}, key=lambda g: (g != "all", g.startswith("task"), g))
    shifted = {k for k in keys if any(any(abs(x) > 1e-6 for x in h.get("shift") or ())
                                      for h in var[k]["handoffs"] if h["mode"] == "app")}
    flips = Counter(("up" if var[k]["success"] else "down") for k in keys if k not in shifted
                    and bool(var[k]["success"]) != bool(base[(*k, "glovla")]["success"]))
    print(f"{len(keys)} episodes (scene, task, init state) in both; {len(shifted)} shifted by the variant; "
          f"unshifted outcomes that differ from the main GloVLA's: {flips['up']} up, {flips['down']} down; "
          f"queries per episode: variant {sum(var[k]['policy_queries'] for k in keys) / max(1, len(keys)):.1f}")
    print(f"{'group':<26} {'episodes':>8} {'FullVLA':>8} {'GloVLA':>8} {'variant':>8} {'gap':>7}")
    for g in groups:
        e = n[(g, "clearance")]
        rate = {c: 100 * ok[(g, c)] / e for c in ("fullvla", "glovla", "clearance")}
        print(f"{g:<26} {e:>8} {rate['fullvla']:>7.1f}% {rate['glovla']:>7.1f}% {rate['clearance']:>7.1f}% "
              f"{rate['clearance'] - rate['fullvla']:>+7.1f}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
