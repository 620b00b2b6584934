"""A study's tables, from its ``study.json`` and the evaluation records alone.

Each table is the ``{"title", "header", "rows"}`` dict of :mod:`glovla.evaluation.tables` (so it
renders as Markdown, CSV and LaTeX like the others). A cell reads ``rate % (n)``: the success rate
over its n episodes without error; with several runs, ``mean ± sample std`` over the runs.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from glovla.constants import FULLVLA, GLOVLA
from glovla.sim.scene import is_clean
from glovla.studies.plan import OFFSET_LEVELS, Cell, Plan, Step, StudyConfig


def load_plan(study_dir) -> Plan:
    """The plan a study directory was run with (its ``study.json``)."""
    d = json.loads((Path(study_dir) / "study.json").read_text(encoding="utf-8"))
    tup = {k: tuple(v) if isinstance(v, list) else v for k, v in d["config"].items()}  # JSON lists were tuples
    cells = tuple(Cell(c["label"], c["method"], c["policy"],
                       {k: tuple(v) if isinstance(v, list) else v for k, v in c["transport"].items()})
                  for c in d["cells"])
    return Plan(StudyConfig(**tup), tuple(Step(**s) for s in d["steps"]), cells)


def _condition(scene) -> str:
    return "clean" if is_clean(scene) else str(scene)


def cell_stats(plan: Plan, records: list[dict], study_dir) -> dict[tuple[str, str], dict]:
    """``{(cell key, condition): {"rates": per-run %, "n": episodes, "success": %}}``."""
    from glovla.studies.run import cells_by_id

    cells = cells_by_id(plan, Path(study_dir))
    by: dict[tuple[str, str], dict[int, list[bool]]] = {}
    for r in records:
        if r.get("error"):
            continue
        cell = cells.get((r["method"], r["policy_id"]))
        if cell is None:
            continue
        by.setdefault((cell.key(), _condition(r.get("scene"))), {}).setdefault(int(r.get("run") or 0), []).append(
            bool(r["success"]))
    out = {}
    for k, runs in by.items():
        flat = [x for v in runs.values() for x in v]
        out[k] = {"rates": [100.0 * float(np.mean(v)) for _, v in sorted(runs.items())], "n": len(flat),
                  "success": 100.0 * float(np.mean(flat))}
    return out


def fmt(stat: dict | None) -> str:
    if not stat:
        return "-"
    rates = stat["rates"]
    if len(rates) > 1:
        return f"{np.mean(rates):.1f} ± {np.std(rates, ddof=1):.1f} ({stat['n']})"
    return f"{stat['success']:.0f} % ({stat['n']})"


def _conditions(plan: Plan) -> list[str]:
    return [_condition(None if is_clean(s) else s) for s in plan.config.conditions]


def swept_params(plan: Plan) -> tuple[str, ...]:
    """The handoff parameters an offsets plan sweeps (all four of Fig. 6 unless chosen)."""
    return tuple(p for p in OFFSET_LEVELS if not plan.config.params or p in plan.config.params)


def offset_cell(plan: Plan, param: str, level: int) -> Cell | None:
    """The offsets plan's cell of ``param`` at ``level`` (level 0: the one base cell), or None."""
    want = ("base", 0) if level == 0 else (param, level)
    return next((c for c in plan.cells if (c.label["param"], c.label["level"]) == want), None)


def offsets_tables(plan: Plan, stats: dict, study_dir) -> dict[str, dict]:
    """Fig. 6 as four tables (one per handoff parameter): rows = levels, columns = conditions,
    plus Eq. 12's prediction for the grasp (rho_o, z_g) or place (rho_b, z_p) handoff."""
    from glovla.control.transport import TransportConfig
    from glovla.evaluation.coverage import check
    from glovla.policies.factory import parse_spec
    from glovla.studies.run import resolve

    conds = _conditions(plan)
    tables = {}
    for param in swept_params(plan):
        lam, levels = OFFSET_LEVELS[param]
        role = "grasp" if param in ("rho_o", "z_g") else "place"
        rows = []
        for level in levels:
            cell = offset_cell(plan, param, level)
            if cell is None:
                continue
            cfg = TransportConfig(**dict(cell.transport))
            value = getattr(cfg, param)
            try:
                cov = {c.role: c for c in check(parse_spec(GLOVLA, resolve(cell.policy, Path(study_dir))), cfg)}[role]
                pred = "-" if cov.covered is None else ("covered" if cov.covered else "outside")
            except (ValueError, FileNotFoundError):
                pred = "-"
            shown = ", ".join(f"{v:+.3f}" for v in value) if isinstance(value, tuple) else f"{value:.3f}"
            rows.append([f"{level:+d} λ" if level else "base", shown, pred,
                         *(fmt(stats.get((cell.key(), k))) for k in conds)])
        tables[f"study_offsets_{param}"] = {
            "title": f"Handoff offset {param} (λ = {lam} m; Fig. 6): GloVLA success % (episodes) per condition",
            "header": ["level", f"{param} (m)", f"Eq. 12 ({role})", *conds], "rows": rows}
    return tables


def radius_table(plan: Plan, stats: dict) -> dict:
    """Fig. 5: GloVLA success per extraction-radius pair and condition."""
    conds = _conditions(plan)
    rows = [[f"({c.label['r_o_cm']}, {c.label['r_b_cm']})", *(fmt(stats.get((c.key(), k))) for k in conds)]
            for c in plan.cells]
    return {"title": "Extraction radii (r_o, r_b) in cm (Fig. 5): GloVLA success % (episodes) per condition",
            "header": ["(r_o, r_b) cm", *conds], "rows": rows}


def data_efficiency_table(plan: Plan, stats: dict) -> dict:
    """The paper's data-efficiency table: per demo count, FullVLA, GloVLA and the difference per
    condition, and the mean over the perturbed conditions."""
    conds = _conditions(plan)
    perturbed = [k for k in conds if k != "clean"]
    rows = []
    for n in sorted({c.label["demos"] for c in plan.cells}):
        got = {}
        for method in (FULLVLA, GLOVLA):
            cell = next(c for c in plan.cells if c.label["demos"] == n and c.method == method)
            got[method] = [stats.get((cell.key(), k)) for k in conds]
            vals = [s["success"] for k, s in zip(conds, got[method]) if s and k in perturbed]
            avg = f"{np.mean(vals):.1f}" if vals else "-"
            rows.append([str(n), "FullVLA" if method == FULLVLA else "GloVLA", *(fmt(s) for s in got[method]), avg])
        diffs = [f"{g['success'] - f['success']:+.1f}" if f and g else "-" for f, g in zip(got[FULLVLA], got[GLOVLA])]
        fv = [s["success"] for k, s in zip(conds, got[FULLVLA]) if s and k in perturbed]
        gv = [s["success"] for k, s in zip(conds, got[GLOVLA]) if s and k in perturbed]
        rows.append([str(n), "GloVLA - FullVLA", *diffs, f"{np.mean(gv) - np.mean(fv):+.1f}" if fv and gv else "-"])
    return {"title": f"Data efficiency on {plan.config.task} (success %, episodes): FullVLA vs GloVLA by source demos",
            "header": ["demos", "method", *conds, "perturbed mean"], "rows": rows}


def study_tables(study_dir, records: list[dict]) -> dict[str, dict]:
    """Every table of the study in ``study_dir`` from ``records``."""
    plan = load_plan(study_dir)
    stats = cell_stats(plan, records, study_dir)
    if plan.config.study == "offsets":
        return offsets_tables(plan, stats, study_dir)
    if plan.config.study == "radius":
        return {"study_radius": radius_table(plan, stats)}
    return {"study_data_efficiency": data_efficiency_table(plan, stats)}
