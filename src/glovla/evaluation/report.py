"""The report of an evaluation: tables (.md, .csv, .tex, .json), plots and one HTML page.

Above :mod:`glovla.evaluation.tables` (the numbers), :mod:`glovla.evaluation.plots` and
:mod:`glovla.evaluation.html` (their rendering): it only puts them together into a directory.
"""

from __future__ import annotations

import json
from pathlib import Path

from glovla.constants import GLOVLA
from glovla.evaluation import plots
from glovla.evaluation.html import video_pairs, write_html
from glovla.evaluation.tables import (
    cost_table,
    failure_table,
    load_records,
    table1,
    table2,
    table3,
    table4,
    to_csv,
    to_latex,
    to_markdown,
)
from glovla.io import atomic_path


def study_dirs(dirs) -> list[Path]:
    """The study directories among ``dirs`` (``glovla study`` writes ``OUT/study.json`` and
    evaluates into ``OUT/eval``): a directory holding ``study.json``, or an ``eval`` directory
    whose parent does."""
    out = []
    for d in map(Path, dirs):
        for cand in (d, d.parent):
            if (cand / "study.json").is_file() and cand not in out:
                out.append(cand)
                break
    return out


def write_report(dirs, out_dir, html: bool = True, max_videos: int = 12) -> dict:
    """Write the tables (.md, .csv, .tex), the plots (.png) and ``report.html`` into ``out_dir``.

    Returns the tables; ``out_dir/report.html`` embeds tables, plots and up to ``max_videos``
    FullVLA | GloVLA video pairs (episodes recorded with ``glovla eval --videos K``).
    """
    roots: dict[int, Path] = {}
    records = []
    for d in dirs:
        rs = load_records([d])
        for r in rs:
            roots[id(r)] = Path(d)
        records.extend(rs)
    if not records:  # an empty or all-unreadable records.jsonl: no report rather than an empty one
        raise ValueError(f"no episode records in {[str(d) for d in dirs]} (nothing to report)")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tables = {"table1": table1(records), "cost": cost_table(records)}
    if any(r["method"] == GLOVLA for r in records):
        tables["failures"] = failure_table(records)
    challenge = [r for r in records if r.get("suite") == "libero_challenge"]
    if challenge:
        tables["table2"] = table2(challenge)
        tables["table3"] = table3(challenge)
    if any(r.get("suite") == "libero_plus_object" for r in records):
        tables["table4"] = table4(records)
    studies = study_dirs(dirs)
    if studies:  # a study's own tables (glovla study): its cells laid out as the paper's figures
        from glovla.studies.tables import study_tables

        for sd in studies:
            tables.update(study_tables(sd, records))
    for name, t in tables.items():
        for ext, fn in (("md", to_markdown), ("csv", to_csv), ("tex", to_latex)):
            with atomic_path(out / f"{name}.{ext}") as tmp:
                tmp.write_text(fn(t))
    with atomic_path(out / "tables.json") as tmp:
        tmp.write_text(json.dumps(tables, indent=2, ensure_ascii=False))
    if html:
        pdir = out / "plots"
        pdir.mkdir(exist_ok=True)
        made = [plots.plot_clean(records, pdir / "clean_per_task.png"),
                plots.plot_groups(challenge, pdir / "challenge_groups.png"),
                plots.plot_heatmaps(challenge, pdir / "challenge_heatmaps.png")]
        if studies:
            from glovla.studies.plots import study_plots

            for sd in studies:
                made += study_plots(sd, records, pdir)
        counts = {"episodes": len(records), "errors": sum(1 for r in records if r.get("error"))}
        write_html(out / "report.html", tables, [p for p in made if p is not None],
                   video_pairs(records, roots, limit=max_videos), [str(d) for d in dirs], counts)
    return tables
