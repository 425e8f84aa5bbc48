"""Compare remeshing runs of one case (thresholds, sizes): metrics and outlines (issue 17).

    python examples/remeshing/convergence.py REF_DIR OTHER_DIR [...] [--at-time T]

For each run: status, stop time, remeshes, and at the common remodeling time T (default:
the earliest stop time) the calcar and lateral-corner resorption (mm²) and the resorbed
interface length (mm, medial / lateral), interpolated between committed rows
(``hipstab.feedback.outputs.summary.metrics_at``); then, for the outlines at T (interpolated
within the row that spans T), the largest distance (mm) of any node of a run's remodeling
surface from the same surface of the reference run (the polyline through its nodes), and
the surface where it is. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def _outline_at(out: Path, t: float) -> dict[str, np.ndarray]:
    """Every remodeling surface's node positions at remodeling time ``t``: row r starts at
    the time of row r − 1 with ``position[r]`` and moves by ``displacement[r]`` over its Δt
    (linear in between)."""
    from hipstab.feedback.history import History

    h = History.open(out / "history.zarr")
    n = h.n_committed
    time = h.scalar("time")
    start = np.concatenate([[0.0], time[:-1]])
    r = int(min(np.searchsorted(time, t, side="left"), n - 1))
    moved = h.statuses()[r] == "running"
    w = float(np.clip((t - start[r]) / max(time[r] - start[r], 1e-300), 0.0, 1.0)) if moved else 0.0
    return {name: h.surface(name, "position")[r] + w * h.surface(name, "displacement")[r]
            for name in h.attrs["surfaces"]}


def _distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(np.einsum("pij,ij->pi", points[:, None] - a[None], ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None] - closest, axis=2).min(axis=1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--at-time", type=float, default=None)
    a = ap.parse_args(argv)
    from hipstab.feedback.outputs.summary import metrics_at

    runs = [Path(r) for r in a.runs]
    summaries = [json.loads((r / "summary.json").read_text()) for r in runs]
    t = a.at_time if a.at_time is not None else min(s["time"] for s in summaries)
    ref = _outline_at(runs[0], t)
    print(f"common remodeling time {t:g}; outline distances from {runs[0].name}\n")
    print("| run | status | stop time | remeshes | calcar mm² | corner mm² | resorbed mm (med / lat) "
          "| outline: largest distance mm (surface) |")
    print("|---|---|---|---|---|---|---|---|")
    for r, s in zip(runs, summaries):
        m = metrics_at(r, [t])[0]
        outline = _outline_at(r, t)
        dist = {k: float(_distance_to_polyline(v, ref[k]).max()) for k, v in outline.items() if k in ref}
        worst = max(dist, key=dist.get)
        print(f"| {r.name} | {s['status']} | {s['time']:.0f} | {s['metrics'].get('remeshes', 0)} | "
              f"{m.get('calcar_resorption_mm2', float('nan')):.3f} | "
              f"{m.get('lateral_corner_resorption_mm2', float('nan')):.3f} | "
              f"{m.get('interface_resorbed_medial_mm', float('nan')):.1f} / "
              f"{m.get('interface_resorbed_lateral_mm', float('nan')):.1f} | "
              f"{dist[worst]:.3f} ({worst}) |")


if __name__ == "__main__":
    main()
