"""The recipe ablation on the episodes both recipes have: plain vs robust, per method and type.

    python docs/results/libero_challenge/recipe_pairs.py ROBUST_DIR PLAIN_DIR [NAME_A NAME_B]

Any two evaluations of the same episodes pair up the same way: NAME_A and NAME_B (default
``robust`` and ``plain``) label the columns, e.g. ``privileged learned`` for two localizers.

For every (scene, task, init state, method) the plain directory holds, the robust directory's
record of the same episode; prints success per method, overall and per perturbation type, for
the two recipes on exactly those episodes (so a partial ablation compares like with like), then
the episodes whose outcome differs, per method and task (NAME_B's outcome turned to NAME_A's).
Records made under other transport settings that the evaluator would run again are left out.
"""

import sys
from collections import Counter

from glovla.evaluation.protocol import RecordStore, resolved_transport
from glovla.evaluation.reuse import same_under_budgets
from glovla.evaluation.tables import scene_group

DEFAULTS = resolved_transport({})


def current(r: dict) -> bool:
    """Whether a record stands for today's transport settings (the evaluator would not rerun it)."""
    have = {k: (r.get("transport_config") or {}).get(k, v) for k, v in DEFAULTS.items()}
    return have == DEFAULTS or same_under_budgets(r, have, DEFAULTS)


def main(robust: str, plain: str, name_a: str = "robust", name_b: str = "plain") -> int:
    rob = {k[1:5]: v for k, v in RecordStore(robust).latest().items() if current(v)}
    pla = {k[1:5]: v for k, v in RecordStore(plain).latest().items() if current(v)}
    both = sorted(set(rob) & set(pla), key=str)
    n, ok = Counter(), Counter()
    for k in both:
        scene, _, _, method = k
        kind = scene_group(scene)
        for recipe, recs in (("robust", rob), ("plain", pla)):
            for group in ("all", kind):
                n[(method, group, recipe)] += 1
                ok[(method, group, recipe)] += bool(recs[k]["success"]) and not recs[k].get("error")
    groups = sorted({g for _, g, _ in n}, key=lambda g: (g != "all", g))
    print(f"{len(both)} episodes recorded in both")
    print(f"{'method':<8} {'group':<14} {'episodes':>8} {name_b:>10} {name_a:>10}")
    for method in ("fullvla", "glovla"):
        for g in groups:
            e = n[(method, g, "plain")]
            if e:
                print(f"{method:<8} {g:<14} {e:>8} {100 * ok[(method, g, 'plain')] / e:>9.1f}% "
                      f"{100 * ok[(method, g, 'robust')] / e:>9.1f}%")
    turned = Counter()  # (method, task, "to success" / "to failure"): NAME_B's outcome -> NAME_A's
    for k in both:
        a, b = (bool(r[k]["success"]) and not r[k].get("error") for r in (rob, pla))
        if a != b:
            turned[(k[3], k[1], "to success" if a else "to failure")] += 1
    if turned:
        print(f"episodes turned, {name_b} -> {name_a}:")
        for (method, task, way), count in sorted(turned.items()):
            print(f"  {method:<8} {task:<20} {way:<11} {count}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:5]))
