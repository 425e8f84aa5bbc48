"""``hipstab report DIR --compare DIR2 …``: two or more runs side by side.

The comparisons the dissertation makes — stem material (steel, titanium, iso-elastic
"bone"), full against partial coating — as two figures:

- ``compare_outline.png``: one column per run, the whole bone and close-ups of the calcar and
  the lateral upper corner, every run drawn with the *same* magnification so the sizes of
  the changes compare directly;
- ``compare_metrics.png``: the summary metrics as grouped bars (resorption areas, resorbed
  interface length per side, load capacity initial and last) and the mean ingrowth of the
  coated sites over remodeling time.

Runs are read from their history alone (as ``hipstab report``), labelled by case title.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hipstab.support.errors import InputError
from hipstab.config.units import time_label
from hipstab.feedback.history import months_per_T

from . import plots as P


def _load(out: Path):
    from hipstab.feedback.case_analysis import build_geometry
    from hipstab.config.resolve import resolve

    from hipstab.feedback.rundir import load_run_case
    from .summary import compute_summary

    case, history = load_run_case(out)
    if history.n_committed == 0:
        raise InputError("the run has no committed iteration to compare", file=str(out))
    resolved = resolve(case, str(out))
    geometry0 = build_geometry(resolved)
    a = history.attrs
    summary = compute_summary(history, geometry0, a.get("final_status", "running"),
                              a.get("final_reason", ""), {})
    return {"dir": out, "history": history, "geometry0": geometry0, "summary": summary,
            "label": P._short(P.run_title(history), 48),
            "outline": P.outline_data(history, geometry0)}


def _labels(runs) -> list[str]:
    labels = [r["label"] for r in runs]
    if len(set(labels)) < len(labels):  # same titles: tell them apart by directory
        labels = [f"{r['label']} ({r['dir'].name})" for r in runs]
    return [f"{chr(65 + i)}: {t}" for i, t in enumerate(labels)]


def draw_compare_outline(path: Path, runs) -> None:
    plt = P._pyplot()
    moved = max(r["outline"]["moved"] for r in runs)
    size = max(np.ptp(r["outline"]["n0"], axis=0).max() for r in runs)
    mag = float(max(1.0, np.floor(0.03 * size / moved))) if moved > 0 else 1.0
    n = len(runs)
    fig = plt.figure(figsize=(3.3 * n + 0.5, 10), layout="constrained")
    gs = fig.add_gridspec(3, n, height_ratios=[2.2, 1, 1])
    for k, (run, label) in enumerate(zip(runs, _labels(runs))):
        g0, data = run["geometry0"], run["outline"]
        ax = fig.add_subplot(gs[0, k])
        P._draw_model(ax, g0, data, mag)
        P._gruen(ax, g0, data["n0"])
        ax.autoscale()
        ax.set_aspect("equal")
        ax.set_title(label, fontsize=8)
        ax.tick_params(labelsize=7)
        s = run["summary"]
        ax.set_xlabel(f"{s['status']}, {s['iterations']} it., t = {s['time']:.4g} T", fontsize=8)
        wins = P._windows(g0, data["n0"])[:2]
        for row, (title, (x0, x1, y0, y1)) in enumerate(wins, start=1):
            a = fig.add_subplot(gs[row, k])
            P._draw_model(a, g0, data, mag)
            a.set_xlim(x0, x1)
            a.set_ylim(y0, y1)
            a.set_aspect("equal", adjustable="box")
            a.tick_params(labelsize=7)
            a.set_title(f"{title}\nlargest move {P._largest_move_in(data, (x0, x1, y0, y1)):.2g} mm",
                        fontsize=8)
    fig.suptitle(f"bone outlines compared (every change drawn ×{mag:g})", fontsize=10)
    every = {"surfaces": {(k, name): sf for k, run in enumerate(runs)
                          for name, sf in run["outline"]["surfaces"].items()}}
    fig.legend(handles=P.outline_legend(every, mag), loc="outside lower center", ncol=5, fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


METRICS = (
    ("calcar_resorption_mm2", None, "calcar resorption [mm²]"),
    ("lateral_corner_resorption_mm2", None, "lateral corner resorption [mm²]"),
    ("interface_resorption_area_mm2", "medial", "interface resorption, medial [mm²]"),
    ("interface_resorption_area_mm2", "lateral", "interface resorption, lateral [mm²]"),
    ("load_capacity_N", "initial", "load capacity, initial [kN]"),
    ("load_capacity_N", "last", "load capacity, last [kN]"),
)


def _metric(summary: dict, key: str, sub: str | None) -> float:
    v = summary.get("metrics", {}).get(key, np.nan)
    if sub is not None:
        v = v.get(sub, np.nan) if isinstance(v, dict) else np.nan
    return float(v) / (1000.0 if key == "load_capacity_N" else 1.0)


def draw_compare_metrics(path: Path, runs) -> None:
    plt = P._pyplot()
    labels = _labels(runs)
    fig, axes = plt.subplots(2, 4, figsize=(15, 7.5), layout="constrained")
    colors = plt.get_cmap("tab10").colors
    for ax, (key, sub, title) in zip(axes.ravel(), METRICS):
        vals = [_metric(r["summary"], key, sub) for r in runs]
        bars = ax.bar(range(len(runs)), vals, color=[colors[i % 10] for i in range(len(runs))])
        ax.bar_label(bars, fmt="%.3g", fontsize=7)
        ax.set_xticks(range(len(runs)), [lab.split(":")[0] for lab in labels])
        ax.set_title(title, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    ax = axes[1, 2]
    for i, r in enumerate(runs):
        h = r["history"]
        coated = np.asarray(h.attrs["site_group"]) >= 0
        hh = h.site("h")
        y = P._row_means(hh[:, coated]) if coated.any() else np.full(len(hh), np.nan)
        ax.plot(h.scalar("time"), y, "-", color=colors[i % 10], label=labels[i].split(":")[0])
    ax.set_xlabel(time_label())
    calendars = {months_per_T(r["history"].attrs) for r in runs}
    if len(calendars) == 1 and None not in calendars:  # one calendar for all: a months scale too
        P.months_axis(ax, runs[0]["history"], "x")
    ax.set_ylabel("mean ingrowth, coated sites [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    legend_ax = axes[1, 3]
    legend_ax.axis("off")
    legend_ax.text(0.0, 1.0, "\n".join(labels), va="top", ha="left", fontsize=8, wrap=True)
    fig.suptitle("summary metrics compared (docs/spec.md §8 definitions, docs/feedback.md)", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def compare(dirs: list[str | Path], out: str | Path | None = None) -> dict[str, Path]:
    """Draw compare_outline.png and compare_metrics.png of the runs in ``dirs`` (≥ 2) into
    ``out`` (default: the first run directory); returns their paths."""
    dirs = [Path(d) for d in dirs]
    if len(dirs) < 2:
        raise InputError("needs at least two run directories", field="--compare")
    runs = [_load(d) for d in dirs]
    out = Path(out) if out is not None else dirs[0]
    out.mkdir(parents=True, exist_ok=True)
    paths = {"outline": out / "compare_outline.png", "metrics": out / "compare_metrics.png"}
    draw_compare_outline(paths["outline"], runs)
    draw_compare_metrics(paths["metrics"], runs)
    return paths
