"""Long-run metrics against remodeling time, one line per run (issue 17).

    python examples/remeshing/metrics_vs_time.py RUN_DIR[=LABEL] [...] --png OUT.png [--step 250]

Plots, at remodeling times 0, step, 2·step, … up to each run's stop
(``hipstab.feedback.outputs.summary.metrics_at``, interpolated between committed rows): the
calcar and lateral-corner resorption (mm²), the resorbed interface length (mm, medial and
lateral) and the interface shear capacity (kN); a cross marks where each run stopped and
the legend says how. Prints the same series as a Markdown table every 1000 time units.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

PANELS = [("calcar_resorption_mm2", "calcar resorption (mm²)"),
          ("lateral_corner_resorption_mm2", "lateral corner resorption (mm²)"),
          ("interface_resorbed_medial_mm", "interface resorbed, medial (mm)"),
          ("interface_resorbed_lateral_mm", "interface resorbed, lateral (mm)"),
          ("interface_shear_capacity_N", "interface shear capacity (kN)")]


def _series(out: Path, step: float):
    from hipstab.feedback.outputs.summary import metrics_at

    summary = json.loads((out / "summary.json").read_text())
    stop = float(summary["time"])
    times = np.append(np.arange(0.0, stop, step), stop)
    rows = [r for r in metrics_at(out, times) if r["reached"]]
    return summary, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="run directories, each optionally =LABEL")
    ap.add_argument("--png", required=True)
    ap.add_argument("--step", type=float, default=250.0, help="time step of the curves")
    a = ap.parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(PANELS), 1, figsize=(7, 2.1 * len(PANELS)), sharex=True)
    for spec in a.runs:
        path, _, label = spec.partition("=")
        summary, rows = _series(Path(path), a.step)
        t = np.array([r["time"] for r in rows])
        name = f"{label or Path(path).name}: {summary['status']} at t {summary['time']:.0f}"
        for ax, (key, _) in zip(axes, PANELS):
            v = np.array([r[key] for r in rows], float) / (1000.0 if key.endswith("_N") else 1.0)
            line, = ax.plot(t, v, lw=1.2, label=name)
            ax.plot(t[-1:], v[-1:], "x", color=line.get_color())
        print(f"\n{name}\n\n| t | " + " | ".join(k for k, _ in PANELS) + " |")
        print("|---" * (len(PANELS) + 1) + "|")
        for r in rows:
            if r["time"] % 1000.0 == 0.0 or r is rows[-1]:
                print(f"| {r['time']:.0f} | " + " | ".join(f"{r[k]:.2f}" for k, _ in PANELS) + " |")
    for ax, (_, title) in zip(axes, PANELS):
        ax.set_ylabel(title, fontsize=7)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6)
    axes[-1].set_xlabel("remodeling time")
    fig.tight_layout()
    fig.savefig(a.png, dpi=120)


if __name__ == "__main__":
    main()
