"""Figures from episode records alone (matplotlib, Agg backend): PNG files, written atomically.

- :func:`plot_groups`: grouped bars, FullVLA vs GloVLA, per difficulty and perturbation group
  (Table II), with the standard deviation over scenes as error bars;
- :func:`plot_heatmaps`: task x perturbation-type success heatmaps (Table III), one per method and
  their difference;
- :func:`plot_clean`: per-task bars on clean LIBERO-Object (Table I).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glovla.constants import FULLVLA, GLOVLA
from glovla.evaluation.tables import METHOD_LABEL, METHODS, group_stats, type_task_stats
from glovla.io import atomic_path
from glovla.sim import get_task
from glovla.sim.scene import is_clean

COLORS = {FULLVLA: "#9e9e9e", GLOVLA: "#1f77b4"}


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out) -> Path:
    out = Path(out)
    with atomic_path(out, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    return out


def _finish_bars(fig, ax, title: str, out) -> Path:
    """Shared look of the bar charts: success axis, legend on top, light grid; then save."""
    ax.set_ylabel("success %")
    ax.set_ylim(0, 118)
    ax.set_title(title)
    ax.legend(loc="upper center", ncol=2, frameon=False)
    ax.grid(axis="y", alpha=0.3)
    return save_figure(fig, out)


def plot_groups(records: list[dict], out) -> Path | None:
    stats = group_stats(records)
    if not stats:
        return None
    plt = pyplot()
    x = np.arange(len(stats))
    w = 0.38
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(stats) + 2), 3.4))
    for k, m in enumerate(METHODS):
        means = [np.nan if s[m][0] is None else s[m][0] for s in stats]
        stds = [0.0 if s[m][1] is None else s[m][1] for s in stats]
        ax.bar(x + (k - 0.5) * w, means, w, yerr=stds, capsize=3, color=COLORS[m], label=METHOD_LABEL[m])
    ax.set_xticks(x, [f"{s['label']}\n({len(s['scenes'])})" for s in stats])
    return _finish_bars(fig, ax, "LIBERO-Challenge by group (bars: mean over scenes, whiskers: std)", out)


def heatmap_matrix(records: list[dict]) -> tuple[list[str], list[str], dict[str, np.ndarray]]:
    """Tasks, types and ``{method: (tasks, types) success %}`` (NaN: no records): Table III's means."""
    tasks, types, cells = type_task_stats(records)
    mats = {}
    for m in METHODS:
        a = np.full((len(tasks), len(types)), np.nan)
        for (mm, task, t), (mean, _std) in cells.items():
            if mm == m:
                a[tasks.index(task), types.index(t)] = mean
        mats[m] = a
    return tasks, types, mats


def plot_heatmaps(records: list[dict], out) -> Path | None:
    tasks, types, mats = heatmap_matrix(records)
    if not tasks or not types:
        return None
    plt = pyplot()
    panels = [(METHOD_LABEL[m], mats[m], "viridis", (0, 100)) for m in METHODS]
    panels.append(("GloVLA - FullVLA", mats[GLOVLA] - mats[FULLVLA], "RdBu", (-100, 100)))
    fig, axes = plt.subplots(1, 3, figsize=(4.2 * 3, 0.42 * len(tasks) + 1.8), constrained_layout=True)
    labels = [get_task(t).object_label for t in tasks]
    for ax, (title, a, cmap, (lo, hi)) in zip(axes, panels, strict=True):
        im = ax.imshow(a, cmap=cmap, vmin=lo, vmax=hi, aspect="auto")
        ax.set_xticks(range(len(types)), [t.replace("_", " ") for t in types], rotation=30, ha="right")
        ax.set_yticks(range(len(tasks)), labels if ax is axes[0] else [""] * len(tasks))
        ax.set_title(title)
        for i in range(a.shape[0]):
            for j in range(a.shape[1]):
                if np.isfinite(a[i, j]):
                    ax.text(j, i, f"{a[i, j]:.0f}", ha="center", va="center", fontsize=7,
                            color="white" if cmap == "viridis" and a[i, j] < 60 else "black")
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.suptitle("Success % per task and perturbation type (easy scenes)")
    return save_figure(fig, out)


def plot_clean(records: list[dict], out) -> Path | None:
    acc: dict[tuple, list[bool]] = {}
    for r in records:
        if is_clean(r.get("scene")) and not r.get("error"):
            acc.setdefault((r["method"], r["task"]), []).append(bool(r["success"]))
    if not acc:
        return None
    tasks = sorted({t for _, t in acc}, key=lambda t: get_task(t).index)
    plt = pyplot()
    x = np.arange(len(tasks))
    w = 0.38
    fig, ax = plt.subplots(figsize=(max(5.0, 0.8 * len(tasks) + 2), 3.2))
    for k, m in enumerate(METHODS):
        v = [100 * np.mean(acc[(m, t)]) if (m, t) in acc else np.nan for t in tasks]
        ax.bar(x + (k - 0.5) * w, v, w, color=COLORS[m], label=METHOD_LABEL[m])
    ax.set_xticks(x, [get_task(t).object_label for t in tasks], rotation=30, ha="right")
    return _finish_bars(fig, ax, "Clean LIBERO-Object", out)
