"""Check, on real episodes, that records the budget rule carries over do play out the same.

    python docs/results/libero_challenge/check_reuse.py OLD_DIR NEW_DIR

NEW_DIR holds episodes run afresh under today's transport settings; OLD_DIR the records of the
same episodes made under other step budgets. For every episode of NEW_DIR whose old record
``glovla.evaluation.reuse.same_under_budgets`` carries over, the two records must agree in every
field but timings, machine facts and ``transport_config``. Prints the counts (and any episode
that breaks the rule) and exits 1 if one does.
"""

import sys

from glovla.evaluation.protocol import RecordStore, resolved_transport
from glovla.evaluation.records import MACHINE_FIELDS
from glovla.evaluation.reuse import same_under_budgets

IGNORED = MACHINE_FIELDS | {"render_profile", "traceback", "schema", "transport_config"}


def main(old: str, new: str) -> int:
    # episodes matched by (suite, scene, task, init state, method): the two directories may name
    # the same policy under other ids (an explicit --transport override joins the id)
    a = {k[:5]: v for k, v in RecordStore(old).latest().items()}
    b = {k[:5]: v for k, v in RecordStore(new).latest().items()}
    carried = same = rerun = changed = 0
    bad = []
    defaults = resolved_transport({})
    for k, rec in sorted(b.items(), key=lambda kv: str(kv[0])):
        if k not in a:
            continue
        prev = a[k]
        have = {f: (prev.get("transport_config") or {}).get(f, defaults[f]) for f in defaults}
        differs = sorted(f for f in set(prev) | set(rec) if f not in IGNORED and prev.get(f) != rec.get(f))
        if same_under_budgets(prev, have, rec["transport_config"]):
            carried += 1
            if differs:
                bad.append((k, differs))
            else:
                same += 1
        else:
            rerun += 1
            changed += bool(differs)
    print(f"carried over by the rule: {carried} episodes, {same} identical when run again")
    print(f"not carried over: {rerun} episodes, {changed} of them changed when run again")
    for k, fields in bad:
        print("BREAKS THE RULE:", k, fields)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
