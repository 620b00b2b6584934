"""Tables from episode records alone: Tables I-III of the paper and inference cost.

Every number is recomputed from ``records.jsonl`` files; nothing is re-run. Errors (a policy that
failed, a server gone) are counted apart and never as successes or failures.

- Table I (clean LIBERO-Object, per task): success as mean +- sample std over run-level success
  rates (the paper's protocol); a setting with a single run reports aggregate success only.
- Table II (LIBERO-Challenge, per difficulty and perturbation group): a scene's success is the mean
  over its tasks of the per-task success rate; a group reports mean +- sample std over its scenes.
- Table III (LIBERO-Challenge, task x perturbation type, over the 6 easy scenes of each type):
  mean +- sample std over those scenes of the per-(scene, task) success rate.

Output as Markdown, CSV and LaTeX.
"""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import numpy as np

from glovla.constants import FULLVLA, GLOVLA, METHOD_LABEL
from glovla.evaluation.protocol import RecordStore, summarize
from glovla.sim import get_task
from glovla.sim.scene import is_clean


def load_records(dirs) -> list[dict]:
    """Latest record per episode from each ``DIR/records.jsonl``; errors are kept (flagged).

    Lines that are not records are left out with a warning on stderr that names the file, how
    many, and the first reason.
    """
    out = []
    for d in dirs:
        if not (Path(d) / "records.jsonl").is_file():
            raise FileNotFoundError(f"{d}: no records.jsonl (is it a glovla eval output directory?)")
        store = RecordStore(d)
        out.extend(store.latest().values())
        if store.unreadable:
            line, why = store.unreadable[0]
            print(f"glovla: warning: {store.path}: {len(store.unreadable)} lines are not episode records and are "
                  f"left out (line {line}: {why})", file=sys.stderr)
    for (method, pid), n in mixed_weights(out).items():
        print(f"glovla: warning: the {method} records of policy {pid!r} were made with {n} different weights "
              f"(a checkpoint retrained in place?); their episodes are mixed in these tables. Evaluate each "
              f"training into its own --out", file=sys.stderr)
    adopted = sum(1 for r in out if r.get("weights_adopted"))
    if adopted:
        print(f"glovla: note: {adopted} of these {len(out)} records carry a weights fingerprint stamped afterwards "
              f"(glovla eval --adopt-weights), on the word of whoever ran it, not measured when they ran",
              file=sys.stderr)
    return out


def mixed_weights(records: list[dict]) -> dict[tuple[str, str], int]:
    """``{(method, policy id): how many}`` for the policies whose records carry more than one
    weights fingerprint (:mod:`glovla.evaluation.fingerprint`; records without one do not count)."""
    seen: dict[tuple[str, str], set] = {}
    for r in records:
        if r.get("weights") is not None:
            seen.setdefault((r["method"], r["policy_id"]), set()).add(json.dumps(r["weights"], sort_keys=True))
    return {k: len(v) for k, v in seen.items() if len(v) > 1}


def _fmt(mean, std) -> str:
    if mean is None:
        return "-"
    return f"{mean:.1f} ± {std:.1f}" if std is not None else f"{mean:.1f}"


def table1(records: list[dict]) -> dict:
    """Per task: FullVLA and GloVLA success (mean ± std over runs) and the difference in points."""
    rows = {}
    for r in summarize(records)["rows"]:
        if r["scene"] is not None:
            continue
        rows.setdefault(r["task"], {})[r["method"]] = r
    header = ["task", "FullVLA", "GloVLA", "Δ (points)"]
    body = []
    for task in sorted(rows, key=lambda t: get_task(t).index):
        f, g = rows[task].get(FULLVLA), rows[task].get(GLOVLA)
        fm = f["success_mean"] if f else None
        gm = g["success_mean"] if g else None
        diff = f"{gm - fm:+.1f}" if fm is not None and gm is not None else "-"
        body.append([get_task(task).object_label.title(), _fmt(fm, f and f["success_std"]),
                     _fmt(gm, g and g["success_std"]), diff])
    means = {m: [rows[t][m]["success_mean"] for t in rows if m in rows[t] and rows[t][m]["success_mean"] is not None]
             for m in (FULLVLA, GLOVLA)}
    avg = [float(np.mean(v)) if v else None for v in (means[FULLVLA], means[GLOVLA])]
    body.append(["**Average**", _fmt(avg[0], None), _fmt(avg[1], None),
                 f"{avg[1] - avg[0]:+.1f}" if None not in avg else "-"])
    suites = {get_task(t).suite for t in rows}
    names = " and ".join(SUITE_TITLES.get(s, s) for s in sorted(suites)) or SUITE_TITLES["libero_object"]
    return {"title": f"Table I: {names}, FullVLA vs GloVLA (success %, mean ± std over runs)",
            "header": header, "rows": body}


#: how Table I names the suites of its tasks
SUITE_TITLES = {"libero_object": "LIBERO-Object", "libero_object_pairs": "two-object tasks on LIBERO-Object's scenes"}


def cost_table(records: list[dict]) -> dict:
    """Per method: policy queries, policy time, renders, steps, wall time and the collision metric
    (control steps with a new contact between the robot or the target and another object, per
    episode; ``-`` where no record measured it) per episode."""
    header = ["method", "episodes", "errors", "success %", "queries / ep", "policy s / ep", "renders / ep",
              "steps / ep", "wall s / ep", "contact steps / ep"]
    body = []
    # episodes recorded as video also rendered a frame on every step: their wall time is not the
    # method's, so they are left out of the cost averages (but counted in episodes and errors)
    has_plain = any(not r.get("video") for r in records)
    for m in (FULLVLA, GLOVLA):
        rs = [r for r in records if r["method"] == m]
        ok = [r for r in rs if not r.get("error") and not (has_plain and r.get("video"))]
        if not rs:
            continue

        def mean(k, ok=ok):
            return float(np.mean([r[k] for r in ok])) if ok else float("nan")

        errors = sum(1 for r in rs if r.get("error"))
        touched = [r["contacts"]["steps"] for r in rs if not r.get("error") and r.get("contacts")]
        body.append([m, str(len(ok)), str(errors), f"{100 * mean('success'):.1f}",
                     f"{mean('policy_queries'):.1f}", f"{mean('policy_time_s'):.3f}", f"{mean('renders'):.1f}",
                     f"{mean('steps'):.1f}", f"{mean('wall_s'):.2f}",
                     f"{np.mean(touched):.1f}" if touched else "-"])
    title = "Inference cost per episode" + (" (episodes recorded as video left out)" if has_plain and any(
        r.get("video") for r in records) else "")
    return {"title": title, "header": header, "rows": body}


# ------------------------------------------------------------------------------ GloVLA failures
#: where a failed GloVLA episode went wrong -> column of the failure table, in phase order
FAILURE_COLUMNS = {
    "target": "target: not identified",  # target identification found none, or another object
    "app budget": "approach: budget spent",  # never reached H_o
    "grasp budget": "grasp: no lift",  # pi_g never lifted the object by the lift margin
    "trans budget": "transport: budget spent",  # never reached H_b (the object may have dropped)
    "place budget": "place: no success",  # pi_p's budget ran out without the success predicate
    "step limit": "step limit",  # the suite's episode limit came first
    "error": "error",
}


def _exits_from_timeline(record: dict) -> list[dict]:
    """Mode exits of a record written before records had ``exits``: a mode whose stay reached its
    budget N_m counts as a budget exit (a goal guard firing on exactly that step reads as budget)."""
    from glovla.control.transport import TransportConfig

    cfg = TransportConfig(**(record.get("transport") or {}))
    budget = {"app": cfg.N_app, "grasp": cfg.N_grasp, "trans": cfg.N_trans, "place": cfg.N_place}
    # the budgets the episode ran under, where the record keeps them (defaults change)
    ran = record.get("transport_config") or {}
    budget = {m: int(ran.get(f"N_{m}", n)) for m, n in budget.items()}
    tl = record.get("mode_timeline") or []
    return [{"t": t1, "mode": m0, "guard": "budget" if t1 - t0 >= budget[m0] else "goal"}
            for (t0, m0), (t1, _) in zip(tl, tl[1:]) if m0 in budget]


def failure_phase(record: dict) -> str | None:
    """The :data:`FAILURE_COLUMNS` key of a GloVLA episode's failure (None for a success).

    The first mode that ran out of its budget (Eq. 11's B_m fired instead of the mode's goal
    guard) is where the episode went wrong; with no spent budget, the suite's step limit ended it.
    """
    if record.get("error"):
        return "error"
    if record.get("success"):
        return None
    target = record.get("target")
    if target and target.get("object") != get_task(record["task"]).object_name:
        return "target"
    from glovla.control.base import ControllerLog

    log = ControllerLog.of_record(record)
    if "exits" not in record:
        log = ControllerLog(log.steps_per_mode, log.mode_timeline, log.handoffs, tuple(_exits_from_timeline(record)))
    first = log.first_budget_exit()
    return "step limit" if first is None else f"{first['mode']} budget"


def failure_table(records: list[dict]) -> dict:
    """Per task: GloVLA's failed episodes by the phase that failed (:func:`failure_phase`)."""
    phases = [(r["task"], failure_phase(r)) for r in records if r["method"] == GLOVLA]
    keys = list(FAILURE_COLUMNS)
    if not any(phase == "target" for _, phase in phases):
        keys.remove("target")  # only where an identifier other than the privileged one can fail
    counts: dict[str, dict[str, int]] = {}
    for task, phase in phases:
        row = counts.setdefault(task, {"episodes": 0, **{k: 0 for k in keys}})
        row["episodes"] += 1
        if phase is not None:
            row[phase] += 1
    header = ["task", "episodes", "failures", *(FAILURE_COLUMNS[k] for k in keys)]
    body = []
    for task in sorted(counts, key=lambda t: get_task(t).index):
        row = counts[task]
        body.append([get_task(task).object_label.title(), str(row["episodes"]),
                     str(sum(row[k] for k in keys if k != "error")), *(str(row[k]) for k in keys)])
    total = {k: sum(c[k] for c in counts.values()) for k in ["episodes", *keys]}
    body.append(["**All**", str(total["episodes"]), str(sum(total[k] for k in keys if k != "error")),
                 *(str(total[k]) for k in keys)])
    return {"title": "GloVLA failures by phase (episodes; the first mode whose step budget ran out)",
            "header": header, "rows": body}


# ------------------------------------------------------------------------------ LIBERO-Challenge
METHODS = (FULLVLA, GLOVLA)  # display order: the baseline first


def scene_group(scene) -> str:
    """The group an episode's scene is counted in when results are split by kind: ``clean``; a
    LIBERO-Challenge easy scene's perturbation type (``visual_shift``) or a combined scene's
    difficulty (``medium``, ``hard``); ``validation looks``; a LIBERO-Plus variant's axis."""
    from glovla.scenes import spec_of, suite_of

    if is_clean(scene):
        return "clean"
    suite = suite_of(scene)
    if suite == "validation_looks":
        return "validation looks"
    if suite == "libero_plus_object":
        from glovla.liberoplus.variants import parse_variant

        return parse_variant(scene).axis
    spec = spec_of(scene)
    return spec.perturbations[0].type if spec.difficulty == "easy" else spec.difficulty


def _mean_std(v: list[float]) -> tuple[float | None, float | None]:
    if not v:
        return None, None
    return float(np.mean(v)), (float(np.std(v, ddof=1)) if len(v) > 1 else None)


def scene_task_rates(records: list[dict]) -> dict[tuple, float]:
    """``{(method, scene, task): success %}`` over the error-free challenge episodes."""
    acc: dict[tuple, list[bool]] = {}
    for r in records:
        if is_clean(r.get("scene")) or r.get("error"):
            continue
        acc.setdefault((r["method"], r["scene"], r["task"]), []).append(bool(r["success"]))
    return {k: 100.0 * float(np.mean(v)) for k, v in acc.items()}


def _scene_rates(rates: dict[tuple, float], method: str) -> dict[str, float]:
    per: dict[str, list[float]] = {}
    for (m, scene, _task), v in rates.items():
        if m == method:
            per.setdefault(scene, []).append(v)
    return {s: float(np.mean(v)) for s, v in per.items()}


def _diff(a, b) -> str:
    return f"{b - a:+.1f}" if a is not None and b is not None else "-"


def group_stats(records: list[dict]) -> list[dict]:
    """The numbers behind Table II and its bar plot, one dict per non-empty group:
    ``{difficulty, name, label, scenes: [ids], fullvla: (mean, std), glovla: (mean, std)}``.

    A scene's success is the mean over its tasks; a group's is the mean ± sample std over its
    scenes (std ``None`` for one scene). Groups: all scenes, the easy ones, each type's easy ones,
    medium, hard.
    """
    from glovla.challenge import TYPES
    from glovla.scenes import spec_of

    per_method = {m: _scene_rates(scene_task_rates(records), m) for m in METHODS}
    scenes = sorted({s for m in METHODS for s in per_method[m]})
    specs = {s: spec_of(s) for s in scenes}  # shipped ids, or users' scene files
    groups = [("All", "All challenge scenes", "all", scenes),
              ("Easy", "Single perturbations", "easy", [s for s in scenes if specs[s].difficulty == "easy"])]
    groups += [("", t.replace("_", " ").capitalize(), t.replace("_", " "),
                [s for s in scenes if specs[s].difficulty == "easy" and specs[s].types == (t,)]) for t in TYPES]
    groups += [("Medium", "2-3 perturbations", "medium", [s for s in scenes if specs[s].difficulty == "medium"]),
               ("Hard", "4-5 perturbations", "hard", [s for s in scenes if specs[s].difficulty == "hard"])]
    out = []
    for diff, name, label, members in groups:
        if members:
            row = {"difficulty": diff, "name": name, "label": label, "scenes": members}
            for m in METHODS:
                row[m] = _mean_std([per_method[m][s] for s in members if s in per_method[m]])
            out.append(row)
    return out


def table2(records: list[dict]) -> dict:
    """Table II: per difficulty and perturbation group, FullVLA vs GloVLA (see module docstring)."""
    body = [[g["difficulty"], g["name"], str(len(g["scenes"])), *(_fmt(*g[m]) for m in METHODS),
             _diff(*(g[m][0] for m in METHODS))] for g in group_stats(records)]
    return {"title": "Table II: LIBERO-Challenge by difficulty and perturbation group "
                     "(success %, mean ± std over scenes)",
            "header": ["difficulty", "perturbation group", "scenes", "FullVLA", "GloVLA", "Δ (points)"],
            "rows": body}


def type_task_stats(records: list[dict]) -> tuple[list[str], list[str], dict[tuple, tuple]]:
    """The numbers behind Table III and its heatmaps: ``(tasks, types, {(method, task, type): (mean, std)})``,
    each cell over that type's easy scenes (tasks in suite order; only tasks and types with records)."""
    from glovla.challenge import TYPES

    rates = scene_task_rates(records)
    single = {t: [s.id for s in _easy_scenes_of(t)] for t in TYPES}
    tasks = sorted({k[2] for k in rates}, key=lambda t: get_task(t).index)
    types = [t for t in TYPES if any(k[1] in single[t] for k in rates)]
    cells = {}
    for m in METHODS:
        for task in tasks:
            for t in types:
                v = [rates[(m, s, task)] for s in single[t] if (m, s, task) in rates]
                if v:
                    cells[(m, task, t)] = _mean_std(v)
    return tasks, types, cells


def table3(records: list[dict]) -> dict:
    """Table III: task x perturbation type over the easy scenes of each type (see module docstring)."""
    tasks, types, cells = type_task_stats(records)
    header = ["task"] + [f"{t.replace('_', ' ')} {METHOD_LABEL[m]}" for t in types for m in METHODS]
    body = []
    for task in tasks:
        body.append([get_task(task).object_label.title()]
                    + [_fmt(*cells.get((m, task, t), (None, None))) for t in types for m in METHODS])
    avg = ["**Average**"]
    for t in types:
        for m in METHODS:
            avg.append(_fmt(*_mean_std([cells[(m, task, t)][0] for task in tasks if (m, task, t) in cells])))
    body.append(avg)
    return {"title": "Table III: LIBERO-Challenge, task x perturbation type over its 6 easy scenes "
                     "(success %, mean ± std over scenes)", "header": header, "rows": body}


def _easy_scenes_of(type_: str):
    from glovla.challenge import all_scenes

    return [s for s in all_scenes() if s.difficulty == "easy" and s.types == (type_,)]


def to_markdown(t: dict) -> str:
    lines = [f"**{t['title']}**", "", "| " + " | ".join(t["header"]) + " |",
             "|" + "|".join(" --- " for _ in t["header"]) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in t["rows"]]
    return "\n".join(lines) + "\n"


def to_csv(t: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(t["header"])
    for r in t["rows"]:
        w.writerow([c.replace("**", "") for c in r])
    return buf.getvalue()


def to_latex(t: dict) -> str:
    def esc(c):
        c = c.replace("**", "").replace("%", r"\%").replace("±", r"$\pm$")
        return c.replace("Δ", r"$\Delta$").replace("_", r"\_")

    cols = "l" + "c" * (len(t["header"]) - 1)
    lines = [r"\begin{tabular}{" + cols + "}", r"\toprule", " & ".join(esc(h) for h in t["header"]) + r" \\",
             r"\midrule"]
    lines += [" & ".join(esc(c) for c in r) + r" \\" for r in t["rows"]]
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------ LIBERO-Plus
def table4(records: list[dict]) -> dict:
    """Table IV: the LIBERO-Plus object suite per axis, both methods, and the averages weighted by
    episodes per axis (LIBERO-Plus's convention: every variant one episode, all pooled).

    One row per method: success % per axis with its episode count, the weighted average over the
    exactly reproduced variants alone, and over all; a last row is GloVLA - FullVLA in points.
    Axes reproduced only approximately are marked ``≈`` in the header (layout: level files exact,
    added objects approximate; :data:`glovla.liberoplus.AXES`). Error records are left out and counted.
    """
    from glovla.liberoplus import AXES, parse_variant

    acc: dict[tuple, list[bool]] = {}
    exact: dict[str, list[bool]] = {}
    errors = 0
    for r in records:
        if r.get("suite") != "libero_plus_object":
            continue
        if r.get("error"):
            errors += 1
            continue
        v = parse_variant(r["scene"])
        acc.setdefault((r["method"], v.axis), []).append(bool(r["success"]))
        if v.exact:
            exact.setdefault(r["method"], []).append(bool(r["success"]))
    axes = [a for a in AXES if any((m, a) in acc for m in METHODS)]
    header = ["method"] + [f"{a.replace('_', ' ')}{'' if AXES[a][1] == 'exact' else ' ≈'}" for a in axes]
    header += ["avg, exact variants", "avg, all ≈"]

    def pct(v):
        return 100 * float(np.mean(v)) if v else None

    rates: dict[str, list] = {}
    body = []
    for m in METHODS:
        every = [x for a in axes for x in acc.get((m, a), [])]
        rates[m] = [pct(acc.get((m, a), [])) for a in axes] + [pct(exact.get(m, [])), pct(every)]
        counts = [len(acc.get((m, a), [])) for a in axes] + [len(exact.get(m, [])), len(every)]
        body.append([METHOD_LABEL[m], *(f"{p:.1f} ({n})" if p is not None else "-" for p, n in zip(rates[m], counts))])
    body.append(["Δ (points)", *(_diff(f, g) for f, g in zip(rates[FULLVLA], rates[GLOVLA]))])
    title = ("Table IV: LIBERO-Plus object suite, success % (episodes) per axis and weighted by episodes; "
             "≈ marks what is reproduced approximately (layout: level files exact, added objects ≈)")
    if errors:
        title += f"; {errors} error episodes left out"
    return {"title": title, "header": header, "rows": body}
