"""Tables from episode records alone: Table I (per task, FullVLA vs GloVLA) and inference cost.

Every number is recomputed from ``records.jsonl`` files; nothing is re-run. Success is reported as
mean +- sample std over run-level success rates (the paper's protocol); a setting with a single run
reports aggregate success only. Output as Markdown, CSV and LaTeX.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from glovla.evaluation.protocol import RecordStore, summarize
from glovla.sim import get_task


def load_records(dirs) -> list[dict]:
    """Latest record per episode from each ``DIR/records.jsonl``; errors are kept (flagged)."""
    out = []
    for d in dirs:
        store = RecordStore(d)
        if not store.path.is_file():
            raise FileNotFoundError(f"{d}: no records.jsonl (is it a glovla eval output directory?)")
        out.extend(store.latest().values())
    return out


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
        f, g = rows[task].get("fullvla"), rows[task].get("glovla")
        fm = f["success_mean"] if f else None
        gm = g["success_mean"] if g else None
        diff = f"{gm - fm:+.1f}" if fm is not None and gm is not None else "-"
        body.append([get_task(task).object_label.title(), _fmt(fm, f and f["success_std"]),
                     _fmt(gm, g and g["success_std"]), diff])
    means = {m: [rows[t][m]["success_mean"] for t in rows if m in rows[t] and rows[t][m]["success_mean"] is not None]
             for m in ("fullvla", "glovla")}
    avg = [float(np.mean(v)) if v else None for v in (means["fullvla"], means["glovla"])]
    body.append(["**Average**", _fmt(avg[0], None), _fmt(avg[1], None),
                 f"{avg[1] - avg[0]:+.1f}" if None not in avg else "-"])
    return {"title": "Table I: LIBERO-Object, FullVLA vs GloVLA (success %, mean ± std over runs)",
            "header": header, "rows": body}


def cost_table(records: list[dict]) -> dict:
    """Per method: policy queries, policy time, renders, steps and wall time per episode."""
    header = ["method", "episodes", "errors", "success %", "queries / ep", "policy s / ep", "renders / ep",
              "steps / ep", "wall s / ep"]
    body = []
    for m in ("fullvla", "glovla"):
        rs = [r for r in records if r["method"] == m]
        ok = [r for r in rs if not r.get("error")]
        if not rs:
            continue

        def mean(k):
            return float(np.mean([r[k] for r in ok])) if ok else float("nan")

        body.append([m, str(len(ok)), str(len(rs) - len(ok)), f"{100 * mean('success'):.1f}",
                     f"{mean('policy_queries'):.1f}", f"{mean('policy_time_s'):.3f}", f"{mean('renders'):.1f}",
                     f"{mean('steps'):.1f}", f"{mean('wall_s'):.2f}"])
    return {"title": "Inference cost per episode", "header": header, "rows": body}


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
        return c.replace("**", "").replace("%", r"\%").replace("±", r"$\pm$").replace("Δ", r"$\Delta$").replace("_", r"\_")

    cols = "l" + "c" * (len(t["header"]) - 1)
    lines = [r"\begin{tabular}{" + cols + "}", r"\toprule", " & ".join(esc(h) for h in t["header"]) + r" \\",
             r"\midrule"]
    lines += [" & ".join(esc(c) for c in r) + r" \\" for r in t["rows"]]
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def write_report(dirs, out_dir) -> dict:
    """Write Table I and the cost table as .md, .csv and .tex into ``out_dir``; returns the tables."""
    from glovla.io import atomic_path

    records = load_records(dirs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tables = {"table1": table1(records), "cost": cost_table(records)}
    for name, t in tables.items():
        for ext, fn in (("md", to_markdown), ("csv", to_csv), ("tex", to_latex)):
            with atomic_path(out / f"{name}.{ext}") as tmp:
                tmp.write_text(fn(t))
    with atomic_path(out / "tables.json") as tmp:
        tmp.write_text(json.dumps(tables, indent=2, ensure_ascii=False))
    return tables
