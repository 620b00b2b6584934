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
from glovla.studies.plan import OFFSET_LEVELS, Cell, Plan, Step, StudyConfig, offset_prediction, offset_role


def load_plan(study_dir) -> Plan:
    """The plan a study directory was run with (its ``study.json``)."""
    d = json.loads((Path(study_dir) / "study.json").read_text(encoding="utf-8"))
    tup = {k: tuple(v) if isinstance(v, list) else v for k, v in d["config"].items()}  # JSON lists were tuples
    cells = tuple(Cell(c["label"], c["method"], c["policy"],
                       {k: tuple(v) if isinstance(v, list) else v for k, v in c["transport"].items()},
                       c.get("localizer", "privileged"))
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

    conds = _conditions(plan)
    tables = {}
    for param in swept_params(plan):
        lam, levels = OFFSET_LEVELS[param]
        role = offset_role(param)
        rows = []
        for level in levels:
            cell = offset_cell(plan, param, level)
            if cell is None:
                continue
            value = getattr(TransportConfig(**dict(cell.transport)), param)
            pred = offset_prediction(cell, param, study_dir)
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
    if plan.config.study == "localization":
        return {"study_localization": localization_table(plan, records, study_dir)}
    stats = cell_stats(plan, records, study_dir)
    if plan.config.study == "offsets":
        return offsets_tables(plan, stats, study_dir)
    if plan.config.study == "radius":
        return {"study_radius": radius_table(plan, stats)}
    return {"study_data_efficiency": data_efficiency_table(plan, stats)}


# ------------------------------------------------------------------------------ localization
def chi3_cdf(x: float, s: float) -> float:
    """P(||e|| <= x) for e ~ N(0, s^2 I_3) (the chi distribution with 3 degrees of freedom)."""
    from math import erf, exp, pi, sqrt

    if s <= 0:
        return 1.0 if x >= 0 else 0.0
    if x <= 0:
        return 0.0
    u = x / s
    return erf(u / sqrt(2)) - sqrt(2 / pi) * u * exp(-u * u / 2)


def coverage_margins(plan: Plan, study_dir) -> dict[str, float | None]:
    """Eq. 12's room for localization error per role: r_j - (epsilon + ||delta_j||), m (None: r_j unknown)."""
    from glovla.control.transport import TransportConfig
    from glovla.evaluation.coverage import check
    from glovla.policies.factory import parse_spec
    from glovla.studies.run import resolve

    spec = resolve(plan.config.policy, Path(study_dir))
    out = {}
    for c in check(parse_spec(GLOVLA, spec), TransportConfig()):
        out[c.role] = None if c.radius is None else c.radius - c.bound
    return out


def predicted_coverage(sigma_m: float, margins: dict[str, float | None]) -> float | None:
    """The probability that both handoffs lie inside their clips' regions (Eq. 12) under the
    noisy localizer with ``sigma_m``: bias and jitter (sigma / 4) add to a per-axis std of
    sigma * sqrt(1 + 1/16) at the step of the handoff; the two centers' errors are independent."""
    from glovla.localization.noisy import JITTER_FRACTION

    if any(m is None for m in margins.values()):
        return None
    s = sigma_m * float(np.sqrt(1 + JITTER_FRACTION ** 2))
    p = 1.0
    for m in margins.values():
        p *= chi3_cdf(m, s)
    return p


def localization_rows(plan: Plan, records: list[dict], study_dir) -> list[dict]:
    """Per cell (sigma): success over all its episodes, the measured approach / transport
    localization errors (median, 95th percentile, m), the fraction of episodes whose measured
    errors lie inside Eq. 12's margins, and the coverage Eq. 12 predicts."""
    from glovla.studies.run import cells_by_id

    cells = cells_by_id(plan, Path(study_dir))
    margins = coverage_margins(plan, study_dir)
    by: dict[str, list[dict]] = {}
    for r in records:
        cell = cells.get((r["method"], r["policy_id"]))
        if cell is not None and not r.get("error"):
            by.setdefault(cell.key(), []).append(r)
    rows = []
    for cell in plan.cells:
        rs = by.get(cell.key(), [])
        errs = {"app": [], "trans": []}
        inside = []
        for r in rs:
            ok = True
            for h in r.get("handoffs") or []:
                e = h.get("localization_error", 0.0)  # privileged / sigma 0: exact
                errs[h["mode"]].append(e)
                m = margins.get("grasp" if h["mode"] == "app" else "place")
                ok = ok and (m is None or e <= m)
            inside.append(ok)
        sigma = float(cell.label["sigma_cm"]) / 100
        rows.append({
            "sigma_cm": cell.label["sigma_cm"], "episodes": len(rs),
            "success": 100.0 * float(np.mean([r["success"] for r in rs])) if rs else None,
            "error_app_median": float(np.median(errs["app"])) if errs["app"] else None,
            "error_app_p95": float(np.percentile(errs["app"], 95)) if errs["app"] else None,
            "error_trans_median": float(np.median(errs["trans"])) if errs["trans"] else None,
            "inside_measured": 100.0 * float(np.mean(inside)) if inside else None,
            "coverage_predicted": None if (p := predicted_coverage(sigma, margins)) is None else 100.0 * p,
        })
    return rows


def localization_table(plan: Plan, records: list[dict], study_dir) -> dict:
    """Success vs localization error (``glovla study localization``), with Eq. 12's prediction."""
    rows = localization_rows(plan, records, study_dir)
    base = next((r["success"] for r in rows if r["sigma_cm"] == 0 and r["success"] is not None), None)

    def f(v, scale=1.0, nd=1):
        return "-" if v is None else f"{v * scale:.{nd}f}"

    body = []
    for r in rows:
        pred = None if base is None or r["coverage_predicted"] is None else base * r["coverage_predicted"] / 100
        body.append([f"{r['sigma_cm']:g}", str(r["episodes"]), f(r["success"]),
                     f"{f(r['error_app_median'], 100)} / {f(r['error_app_p95'], 100)}", f(r["error_trans_median"], 100),
                     f(r["inside_measured"]), f(r["coverage_predicted"]), f(pred)])
    margins = coverage_margins(plan, study_dir)
    m = ", ".join(f"{k} {v * 100:.1f} cm" if v is not None else f"{k} unknown" for k, v in margins.items())
    tasks = "all ten tasks" if plan.config.task == "all" else plan.config.task
    return {"title": f"Localization error vs GloVLA success ({tasks}, noisy localizer; Eq. 12 margins r - "
                     f"epsilon - |delta|: {m})",
            "header": ["sigma cm", "episodes", "success %", "approach error cm (median / p95)",
                       "transport error cm (median)", "inside Eq. 12, measured %", "coverage predicted %",
                       "success predicted %"],
            "rows": body}
