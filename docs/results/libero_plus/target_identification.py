"""How often the `language` target identifier finds the right object in LIBERO-Plus's rewritten instructions.

    PYTHONPATH=src .venv/bin/python docs/results/libero_plus/target_identification.py

For each of the object suite's language variants: the rewritten instruction (its BDDL's
``:language``) against the objects its BDDL declares. No simulator; the identifier's rule was
written before this was run, and is not tuned on it.
"""

import re
from collections import Counter

from glovla.grounding import LanguageTarget
from glovla.liberoplus import select
from glovla.liberoplus.data import default_data
from glovla.liberoplus.scene import bddl_instruction, task_of


def main() -> None:
    data, ident = default_data(), LanguageTarget()
    outcome, per_task, reasons = Counter(), Counter(), Counter()
    variants = select(["language"])
    for v in variants:
        text = data.bddl("libero_object", v.bddl_stem)
        block = re.search(r"\(:objects(.*?)\)", text, re.S).group(1)
        objects = [line.split("-")[0].strip() for line in block.strip().splitlines() if "-" in line]
        task = task_of(v)
        t = ident.identify(bddl_instruction(text), task, objects)
        kind = "right" if t.object_name == task.object_name else ("none" if t.object_name is None else "wrong")
        outcome[kind] += 1
        per_task[(task.short_name, kind)] += 1
        if t.reason:
            reasons[t.reason.split(":")[0]] += 1
    n = len(variants)
    print(f"{n} language variants: right {outcome['right']} ({100 * outcome['right'] / n:.1f} %), "
          f"wrong {outcome['wrong']}, none {outcome['none']}")
    for task in dict.fromkeys(t for t, _ in per_task):
        tot = sum(per_task[(task, k)] for k in ("right", "wrong", "none"))
        print(f"  {task:<18} {per_task[(task, 'right')]:>3}/{tot}")
    for r, c in reasons.most_common():
        print(f"  none: {r} ({c})")


if __name__ == "__main__":
    main()
