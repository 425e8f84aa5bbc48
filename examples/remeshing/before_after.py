"""Figure: the bone mesh just before and just after a remesh event of a run (issue 17).

    python examples/remeshing/before_after.py RUN_DIR --out FIGURE.png [--event K]

Re-creates the geometry by replaying the run's history (as ``resume`` does) up to the K-th
remesh event (default the last), then draws the moved mesh the remesh replaced and the new
mesh: whole bone, calcar and lateral upper corner (axisymmetric: bone top, wall middle); bone elements black, side plates
(their own geometry) grey, stem light.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def _edges(ax, mesh, region, **kw):
    from matplotlib.collections import LineCollection

    m = mesh.region_mask(region)
    geom = mesh.geom[m] if region == "plate" else mesh.nodes[mesh.elements[m]]
    ring = geom[:, [0, 4, 1, 5, 2, 6, 3, 7, 0]]
    ax.add_collection(LineCollection(list(ring), **kw))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--out", required=True)
    ap.add_argument("--event", type=int, default=-1)
    a = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hipstab.feedback.iteration import moved, remeshed
    from hipstab.feedback.run import _replay, load_run_case, setup
    from hipstab.engines.fem.quality import check_quality
    from hipstab.config.resolve import resolve

    out = Path(a.run)
    case, history = load_run_case(out)
    def no_lookups(*args):  # replaying the geometry needs no ingrowth increments
        raise AssertionError("not called")

    ctx, g0 = setup(resolve(case), history.attrs["local_mode"], quiet=True, increment=no_lookups)
    rows = np.flatnonzero(history.remeshed_rows())
    if not rows.size:
        raise SystemExit("the run has no remesh event")
    i = int(rows[a.event])
    g = _replay(ctx, g0, history, i)
    disp = {s: np.asarray(history.group[f"surfaces/{s}/displacement"][i]) for s in g.surfaces}
    before = moved(ctx, g, disp, history.site("detached", i + 1)[i].astype(bool))
    after, why = remeshed(ctx, before)
    t = float(history.scalar("time")[i])
    fig, axes = plt.subplots(2, 3, figsize=(12, 9), layout="constrained")
    xy = before.mesh.nodes[before.mesh.region_nodes("bone")]
    stem = before.mesh.nodes[before.mesh.region_nodes("stem"), 0]
    top = float(xy[:, 1].max())
    corner = (float(stem.max()) - 1, float(xy[:, 0].max()) + 1, top - 8, top + 1)
    wins = [("whole bone", None),
            ("calcar", (float(xy[:, 0].min()) - 1, float(stem.min()) + 1, top - 8, top + 1)),
            ("lateral upper corner", corner)]
    if before.axisymmetric:  # one wall (r_i..r_o): its bone top, and the wall's middle
        mid = 0.5 * (top + float(xy[:, 1].min()))
        wins = [("whole bone", None), ("bone top", corner),
                ("wall, middle", (corner[0], corner[1], mid - 10, mid + 10))]
    for row, (geo, label) in enumerate(((before, "moved (before remeshing)"), (after, "remeshed"))):
        q = check_quality(geo.mesh, "bone")[1]
        for col, (title, win) in enumerate(wins):
            ax = axes[row, col]
            _edges(ax, geo.mesh, "stem", colors="0.8", linewidths=0.4)
            if "plate" in geo.mesh.region_names:
                _edges(ax, geo.mesh, "plate", colors="0.6", linewidths=0.3, linestyles=":")
            _edges(ax, geo.mesh, "bone", colors="k", linewidths=0.5)
            ax.autoscale()
            if win:
                ax.set_xlim(win[0], win[1])
                ax.set_ylim(win[2], win[3])
            ax.set_aspect("equal")
            ax.set_title(f"{label}: {title}\n{geo.mesh.count('bone')} bone elements, worst scaled "
                         f"Jacobian {q:.2f}", fontsize=8)
            ax.tick_params(labelsize=7)
    fig.suptitle(f"{case.title[:90]}\nremesh event after iteration {i + 1} (t = {t:.0f})", fontsize=9)
    fig.savefig(a.out, dpi=110)
    print(a.out)


if __name__ == "__main__":
    main()
