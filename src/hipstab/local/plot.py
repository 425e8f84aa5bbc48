"""Front-shape plots like the dissertation's Figs. 9–12 (matplotlib imported lazily)."""

from __future__ import annotations

import numpy as np

from hipstab.protocols import local_member


def implant_polyline(model, result) -> np.ndarray:
    """The implant wall the bone sits on: the model's ``wall_point`` from the tip line down to
    its ``wall_depth``, or, for a model without ``wall_point``, the positions B took."""
    wall_point = local_member(model, "wall_point")
    if wall_point is None:
        return np.array([f[-1] for f in result.fronts])
    depth = local_member(model, "wall_depth")
    return np.array([wall_point(h) for h in np.linspace(0.0, depth, 60)])


def plot_shapes(model, result, path, title: str = "", n_intermediate: int = 6) -> None:
    """Write the initial ("i"), intermediate and final ("f") front shapes over the cell."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    fronts = result.fronts
    pick = np.unique(np.linspace(0, len(fronts) - 1, n_intermediate + 2).round().astype(int))
    for k in pick:
        f = fronts[k]
        first, last = k == pick[0], k == pick[-1]
        style = dict(color="k", lw=1.6) if first or last else dict(color="0.55", lw=0.8)
        ax.plot(f[:, 0], f[:, 1], **style)
        if result.surfaces and result.surfaces[k]:
            for s in result.surfaces[k]:
                ax.plot(s[:, 0], s[:, 1], **style)
        if first or last:
            ax.annotate("i" if first else "f", f[len(f) // 2], textcoords="offset points",
                        xytext=(0, 5 if first else -12), ha="center")
    wall = implant_polyline(model, result)
    ax.plot(wall[:, 0], wall[:, 1], color="tab:blue", lw=2.5, label="implant wall")
    ax.axvline(0.0, color="0.7", ls=":", lw=0.8)
    ax.axhline(0.0, color="0.7", ls=":", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title or f"{model.name}: {result.status}, h_b = {result.h_b[-1]:.4f} mm")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
