"""Check, on real episodes, that records the budget rule carries over do play out the same.

    python docs/results/libero_challenge/check_reuse.py OLD_DIR NEW_DIR

NEW_DIR holds episodes run afresh under today's transport settings; OLD_DIR the records of the
same episodes made under other step budgets. For every episode of NEW_DIR whose old record
``glovla.evaluation.reuse.same_under_budgets`` carries over, the two records must agree in every
field both have but timings, machine facts and ``transport_config``. Prints the counts (and any
episode that breaks the rule) and exits 1 if one does.

``--tol T`` counts numbers within T as equal and reports, apart, the episodes that differ only
that little: records made on another machine agree only up to floating-point rounding.
"""

import sys

from glovla.evaluation.protocol import RecordStore, resolved_transport
from glovla.evaluation.records import MACHINE_FIELDS
from glovla.evaluation.reuse import same_under_budgets

#: not outcomes: timings, machine facts, the format, and the settings and labels that differ by design
IGNORED = MACHINE_FIELDS | {"render_profile", "traceback", "schema", "transport_config", "transport", "policy_id"}
#: fields later record formats added; an older record reads them as None (not recorded then)
LATER = {"instruction", "target", "localizer", "retries", "corruption", "versions"}


def _differs(x, y, tol: float) -> bool:
    if isinstance(x, dict) and isinstance(y, dict):
        return set(x) != set(y) or any(_differs(x[k], y[k], tol) for k in x)
    if isinstance(x, list) and isinstance(y, list):
        return len(x) != len(y) or any(_differs(a, b, tol) for a, b in zip(x, y))
    if isinstance(x, float | int) and isinstance(y, float | int) and not isinstance(x, bool):
        return abs(x - y) > tol
    return x != y


def main(old: str, new: str, tol: float = 0.0) -> int:
    # episodes matched by (suite, scene, task, init state, method): the two directories may name
    # the same policy under other ids (an explicit --transport override joins the id)
    a = {k[:5]: v for k, v in RecordStore(old).latest().items()}
    b = {k[:5]: v for k, v in RecordStore(new).latest().items()}
    carried = same = close = rerun = changed = 0
    bad = []
    defaults = resolved_transport({})
    for k, rec in sorted(b.items(), key=lambda kv: str(kv[0])):
        if k not in a:
            continue
        prev = a[k]
        have = {f: (prev.get("transport_config") or {}).get(f, defaults[f]) for f in defaults}
        both = (set(prev) & set(rec)) - IGNORED  # fields a later record format added are not compared
        differs = sorted(f for f in both if prev[f] != rec[f] and not (f in LATER and prev[f] is None))
        if same_under_budgets(prev, have, rec["transport_config"]):
            carried += 1
            if not differs:
                same += 1
            elif tol > 0 and not any(_differs(prev[f], rec[f], tol) for f in differs):
                close += 1
            else:
                bad.append((k, differs))
        else:
            rerun += 1
            changed += bool(differs)
    print(f"carried over by the rule: {carried} episodes, {same} identical when run again"
          + (f", {close} equal within {tol:g}" if tol > 0 else ""))
    print(f"not carried over: {rerun} episodes, {changed} of them changed when run again")
    for k, fields in bad:
        print("BREAKS THE RULE:", k, fields)
    return 1 if bad else 0


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--tol", type=float, default=0.0)
    a = ap.parse_args()
    sys.exit(main(a.old, a.new, a.tol))
