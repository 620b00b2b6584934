"""A study's plots: Fig. 6's offset heatmaps (red = failure, as in the paper) and Fig. 5's radius
lines, each cell or point from the records alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glovla.evaluation.plots import pyplot, save_figure
from glovla.studies.plan import OFFSET_LEVELS
from glovla.studies.tables import _conditions, cell_stats, load_plan, offset_cell, swept_params


def plot_offsets(plan, stats, out) -> Path:
    """Four heatmaps (rho_o, rho_b, z_g, z_p): rows = levels, columns = conditions, each cell
    annotated with its success rate and episode count."""
    plt = pyplot()
    conds = _conditions(plan)
    params = swept_params(plan)
    fig, axes = plt.subplots(1, len(params), figsize=(4.2 * len(params), 4.6), squeeze=False)
    for ax, param in zip(axes[0], params):
        lam, levels = OFFSET_LEVELS[param]
        cells = [offset_cell(plan, param, lv) for lv in levels]
        m = np.full((len(levels), len(conds)), np.nan)
        n = np.zeros_like(m, dtype=int)
        for i, cell in enumerate(cells):
            for j, k in enumerate(conds):
                s = stats.get((cell.key(), k)) if cell is not None else None
                if s:
                    m[i, j], n[i, j] = s["success"], s["n"]
        ax.imshow(m, cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
        for i in range(len(levels)):
            for j in range(len(conds)):
                text = "-" if np.isnan(m[i, j]) else f"{m[i, j]:.0f}\n({n[i, j]})"
                ax.text(j, i, text, ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(conds)), conds, rotation=45, ha="right", fontsize=8)
        ax.set_yticks(range(len(levels)), [f"{lv:+d}λ" if lv else "base" for lv in levels], fontsize=8)
        ax.set_title(f"{param} (λ = {lam} m)", fontsize=10)
    fig.suptitle(f"GloVLA success % (episodes) over handoff offsets, {plan.config.task}", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out)


def plot_radius(plan, stats, out) -> Path:
    """Success over the radius pairs, one line per condition."""
    plt = pyplot()
    conds = _conditions(plan)
    labels = [f"({c.label['r_o_cm']},{c.label['r_b_cm']})" for c in plan.cells]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for k in conds:
        ys = [(stats.get((c.key(), k)) or {}).get("success", np.nan) for c in plan.cells]
        ax.plot(range(len(labels)), ys, marker="o", label=k)
    ax.set_xticks(range(len(labels)), labels, fontsize=8)
    ax.set_ylim(-5, 105)
    ax.set_xlabel("(r_o, r_b), cm")
    ax.set_ylabel("GloVLA success, %")
    ax.legend(fontsize=8, ncol=3)
    ax.set_title(f"Extraction radii, {plan.config.task}")
    fig.tight_layout()
    return save_figure(fig, out)


def plot_data_efficiency(plan, stats, out) -> Path:
    """Success over the number of source demos: clean and the mean over the perturbed conditions,
    FullVLA (dashed) and GloVLA (solid)."""
    plt = pyplot()
    conds = _conditions(plan)
    counts = sorted({c.label["demos"] for c in plan.cells})
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for method, style in (("fullvla", "--"), ("glovla", "-")):
        cells = {c.label["demos"]: c for c in plan.cells if c.method == method}
        groups = (("clean", [k for k in conds if k == "clean"]), ("perturbed", [k for k in conds if k != "clean"]))
        for name, keys in groups:
            if not keys:
                continue
            ys = []
            for n in counts:
                v = [stats[(cells[n].key(), k)]["success"] for k in keys if (cells[n].key(), k) in stats]
                ys.append(float(np.mean(v)) if v else np.nan)
            ax.plot(counts, ys, style, marker="o", label=f"{'FullVLA' if method == 'fullvla' else 'GloVLA'}, {name}")
    ax.set_xticks(counts)
    ax.set_ylim(-5, 105)
    ax.set_xlabel("source demos")
    ax.set_ylabel("success, %")
    ax.legend(fontsize=8)
    ax.set_title(f"Data efficiency, {plan.config.task}")
    fig.tight_layout()
    return save_figure(fig, out)


def plot_localization(plan, records, study_dir, out) -> Path:
    """GloVLA success vs the measured median approach localization error, with Eq. 12's prediction."""
    from glovla.studies.tables import localization_rows

    plt = pyplot()
    rows = [r for r in localization_rows(plan, records, study_dir) if r["success"] is not None]
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    x = [100 * (r["error_app_median"] or 0.0) for r in rows]
    ax.plot(x, [r["success"] for r in rows], "o-", label="measured success")
    base = next((r["success"] for r in rows if r["sigma_cm"] == 0), None)
    if base is not None and all(r["coverage_predicted"] is not None for r in rows):
        ax.plot(x, [base * r["coverage_predicted"] / 100 for r in rows], "s--",
                label="predicted: success(0) x Eq. 12 coverage")
    for xi, r in zip(x, rows):
        ax.annotate(f"σ={r['sigma_cm']:g}", (xi, r["success"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("median localization error at the approach handoff, cm")
    ax.set_ylabel("success, %")
    ax.set_ylim(-5, 105)
    ax.legend(fontsize=8)
    ax.set_title(f"Localization error, {plan.config.task}")
    fig.tight_layout()
    return save_figure(fig, out)


def study_plots(study_dir, records: list[dict], out_dir) -> list[Path]:
    plan = load_plan(study_dir)
    out_dir = Path(out_dir)
    if plan.config.study == "localization":
        return [plot_localization(plan, records, study_dir, out_dir / "study_localization.png")]
    stats = cell_stats(plan, records, study_dir)
    if plan.config.study == "offsets":
        return [plot_offsets(plan, stats, out_dir / "study_offsets.png")]
    if plan.config.study == "radius":
        return [plot_radius(plan, stats, out_dir / "study_radius.png")]
    return [plot_data_efficiency(plan, stats, out_dir / "study_data_efficiency.png")]
