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

from glovla.evaluation.tables import (
    METHOD_LABEL,
    METHODS,
    _scene_rates,
    scene_task_rates,
)
from glovla.io import atomic_path
from glovla.sim import get_task

COLORS = {"fullvla": "#9e9e9e", "glovla": "#1f77b4"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out) -> Path:
    out = Path(out)
    with atomic_path(out, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return out


def _finish_bars(fig, ax, title: str, out) -> Path:
    """Shared look of the bar charts: success axis, legend on top, light grid; then save."""
    ax.set_ylabel("success %")
    ax.set_ylim(0, 118)
    ax.set_title(title)
    ax.legend(loc="upper center", ncol=2, frameon=False)
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, out)


def group_stats(records: list[dict]) -> list[dict]:
    """Numbers behind Table II: ``[{group, scenes, fullvla: (mean, std), glovla: (mean, std)}]``."""
    from glovla.challenge import TYPES, get_scene

    rates = scene_task_rates(records)
    per = {m: _scene_rates(rates, m) for m in METHODS}
    scenes = sorted({s for m in METHODS for s in per[m]})
    spec = {s: get_scene(s) for s in scenes}
    groups = [("all", scenes), ("easy", [s for s in scenes if spec[s].difficulty == "easy"])]
    groups += [(t.replace("_", " "), [s for s in scenes if spec[s].difficulty == "easy" and spec[s].types == (t,)])
               for t in TYPES]
    groups += [(d, [s for s in scenes if spec[s].difficulty == d]) for d in ("medium", "hard")]
    out = []
    for name, members in groups:
        if not members:
            continue
        row = {"group": name, "scenes": len(members)}
        for m in METHODS:
            v = [per[m][s] for s in members if s in per[m]]
            row[m] = (float(np.mean(v)) if v else np.nan, float(np.std(v, ddof=1)) if len(v) > 1 else 0.0)
        out.append(row)
    return out


def plot_groups(records: list[dict], out) -> Path | None:
    stats = group_stats(records)
    if not stats:
        return None
    plt = _plt()
    x = np.arange(len(stats))
    w = 0.38
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(stats) + 2), 3.4))
    for k, m in enumerate(METHODS):
        means = [s[m][0] for s in stats]
        stds = [s[m][1] for s in stats]
        ax.bar(x + (k - 0.5) * w, means, w, yerr=stds, capsize=3, color=COLORS[m], label=METHOD_LABEL[m])
    ax.set_xticks(x, [f"{s['group']}\n({s['scenes']})" for s in stats])
    return _finish_bars(fig, ax, "LIBERO-Challenge by group (bars: mean over scenes, whiskers: std)", out)


def heatmap_matrix(records: list[dict]) -> tuple[list[str], list[str], dict[str, np.ndarray]]:
    """Tasks, types and ``{method: (tasks, types) success %}`` over each type's easy scenes."""
    from glovla.challenge import TYPES, all_scenes

    rates = scene_task_rates(records)
    single = {t: [s.id for s in all_scenes() if s.difficulty == "easy" and s.types == (t,)] for t in TYPES}
    tasks = sorted({k[2] for k in rates}, key=lambda t: get_task(t).index)
    types = [t for t in TYPES if any(k[1] in single[t] for k in rates)]
    mats = {}
    for m in METHODS:
        a = np.full((len(tasks), len(types)), np.nan)
        for i, task in enumerate(tasks):
            for j, t in enumerate(types):
                v = [rates[(m, s, task)] for s in single[t] if (m, s, task) in rates]
                if v:
                    a[i, j] = float(np.mean(v))
        mats[m] = a
    return tasks, types, mats


def plot_heatmaps(records: list[dict], out) -> Path | None:
    tasks, types, mats = heatmap_matrix(records)
    if not tasks or not types:
        return None
    plt = _plt()
    panels = [(METHOD_LABEL[m], mats[m], "viridis", (0, 100)) for m in METHODS]
    panels.append(("GloVLA - FullVLA", mats["glovla"] - mats["fullvla"], "RdBu", (-100, 100)))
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
    return _save(fig, out)


def plot_clean(records: list[dict], out) -> Path | None:
    acc: dict[tuple, list[bool]] = {}
    for r in records:
        if r.get("scene") in (None, "clean") and not r.get("error"):
            acc.setdefault((r["method"], r["task"]), []).append(bool(r["success"]))
    if not acc:
        return None
    tasks = sorted({t for _, t in acc}, key=lambda t: get_task(t).index)
    plt = _plt()
    x = np.arange(len(tasks))
    w = 0.38
    fig, ax = plt.subplots(figsize=(max(5.0, 0.8 * len(tasks) + 2), 3.2))
    for k, m in enumerate(METHODS):
        v = [100 * np.mean(acc[(m, t)]) if (m, t) in acc else np.nan for t in tasks]
        ax.bar(x + (k - 0.5) * w, v, w, color=COLORS[m], label=METHOD_LABEL[m])
    ax.set_xticks(x, [get_task(t).object_label for t in tasks], rotation=30, ha="right")
    return _finish_bars(fig, ax, "Clean LIBERO-Object", out)
