"""``outline.png`` of a 3-D run: the frontal section (the medial–lateral plane y = 0) of the bone
and the stem at the start and after the last accepted move, the change magnified.

The section is cut from the boundary facets (each quadratic facet split into its four
sub-triangles, so curved faces are followed at the edge points) by the plane y = 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hipstab.engines.fem import solid3d as S
from hipstab.config.units import MONTHS, TIME
from hipstab.feedback.history import months_per_T
from hipstab.support.outdir import replacing

from .final import final_nodes as _final_nodes
from .mpl import pyplot as _pyplot

_SUB = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]])
"""tri6 sub-triangles (corners 0-2, edge points 3 = 0-1, 4 = 1-2, 5 = 0-2)."""


def section_segments(points: np.ndarray, tri: np.ndarray, axis: int = 1, value: float = 0.0) -> np.ndarray:
    """(K, 2, 3) segments where the triangles ``tri`` (T, 3) of ``points`` (P, 3) cross the
    plane x[axis] = value (a triangle with a vertex exactly on it counts on the positive side)."""
    v = points[tri]                                            # (T, 3, 3)
    d = v[..., axis] - value
    pos = d >= 0
    cut = pos.any(axis=1) & ~pos.all(axis=1)
    v, d, pos = v[cut], d[cut], pos[cut]
    segs = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        crosses = pos[:, a] != pos[:, b]
        t = d[:, a] / np.where(crosses, d[:, a] - d[:, b], 1.0)
        segs.append((crosses, v[:, a] + t[:, None] * (v[:, b] - v[:, a])))
    out = []
    for i in range(len(v)):
        pts = [p[i] for c, p in segs if c[i]]
        if len(pts) == 2:
            out.append(pts)
    return np.array(out).reshape(-1, 2, 3)


def region_triangles(solid, region: str) -> np.ndarray:
    """(T, 3) sub-triangles of the boundary facets of ``region``'s elements (its surface)."""
    mask = solid.region_mask(region)
    tets = np.flatnonzero(mask)
    f2t = solid.mesh.t2f[:, tets].ravel()
    facets, count = np.unique(f2t, return_counts=True)
    facets = facets[count == 1]                                # faces of one element of the region
    fp = S.facet_points(solid, facets)
    return fp[:, _SUB].reshape(-1, 3)


def draw_outline_3d(path: Path, history, geometry0, title: str = "") -> None:
    """The frontal section y = 0 at the start (grey) and at the end (red, the change drawn
    ×mag), the stem in black; a close-up of the bone top."""

    plt = _pyplot()
    from matplotlib.collections import LineCollection

    n = history.n_committed
    solid = geometry0.mesh
    p0 = history.mesh_nodes(0) if n else solid.points
    p1 = _final_nodes(history, geometry0, n - 1) if n else p0
    moved = float(np.linalg.norm(p1 - p0, axis=1).max(initial=0.0))
    size = float(np.ptp(p0[solid.region_nodes("bone")], axis=0).max())
    mag = float(max(1.0, np.floor(0.03 * size / moved))) if moved > 0 else 1.0   # as in 2-D: ~3 % of the model
    bone = region_triangles(solid, "bone")
    stem = region_triangles(solid, "stem")
    start = section_segments(p0, bone)
    end = section_segments(p0 + mag * (p1 - p0), bone)
    stem_s = section_segments(p0, stem)
    fig, axes = plt.subplots(1, 2, figsize=(11, 8), layout="constrained",
                             gridspec_kw={"width_ratios": [1, 1.3]})
    z_top = float(p0[solid.region_nodes("bone"), 2].max())
    for k, ax in enumerate(axes):
        ax.add_collection(LineCollection(stem_s[..., [0, 2]], colors="k", lw=0.8, label="stem"))
        ax.add_collection(LineCollection(start[..., [0, 2]], colors="0.55", lw=1.0, label="bone, start"))
        ax.add_collection(LineCollection(end[..., [0, 2]], colors="#d62728", lw=1.0,
                                         label=f"bone, iteration {n} (change ×{mag:g})"))
        ax.autoscale()
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]   medial ← → lateral")
        ax.grid(alpha=0.3)
        if k == 1:
            ax.set_ylim(z_top - 35.0, z_top + 5.0)
            ax.set_title("bone top (calcar, lateral corner)", fontsize=9)
        else:
            ax.set_ylabel("z [mm]  (proximal ↑)")
            ax.set_title("frontal section y = 0", fontsize=9)
    axes[0].legend(fontsize=8, loc="lower left")
    t = float(history.scalar("time")[-1]) if n else 0.0
    m = months_per_T(history.attrs)
    when = f"t = {t:.4g} {TIME}" + (f" = {t * m:.3g} {MONTHS}" if m is not None else "")
    fig.suptitle(f"{title}\nfrontal section after {n} iterations, {when}; largest move "
                 f"{moved:.3g} mm, drawn ×{mag:g}", fontsize=10)
    with replacing(path) as tmp:  # a kill never leaves half a PNG
        fig.savefig(tmp, dpi=120)
    plt.close(fig)
