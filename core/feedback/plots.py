"""The PNG plots of a run (SPEC §8), drawn from the history with matplotlib (Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .history import History
from .summary import _final_nodes

EDGES = ((0, 4, 1), (1, 5, 2), (2, 6, 3), (3, 7, 0))


def boundary_edges(elements: np.ndarray) -> np.ndarray:
    """(k, 3) node triples of the quad8 edges used by exactly one element."""
    e = np.concatenate([elements[:, list(t)] for t in EDGES])
    key = np.sort(e[:, [0, 2]], axis=1)
    _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return e[count[inv.ravel()] == 1]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _draw_edges(ax, nodes, edges, **kw):
    segs = nodes[edges]  # (k, 3, 2)
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection(segs, **kw))


def draw_outline(path: Path, history: History, geometry0) -> None:
    plt = _pyplot()
    mesh = geometry0.mesh
    n = history.n_committed
    n0 = history.mesh_nodes(0) if n else mesh.nodes
    n1 = _final_nodes(history, geometry0, n - 1) if n else mesh.nodes
    fig, ax = plt.subplots(figsize=(5, 8))
    stem = boundary_edges(mesh.elements[mesh.region_mask("stem")])
    bone = boundary_edges(mesh.elements[mesh.region_mask("bone")])
    moved = np.abs(n1 - n0).max(initial=0.0)
    size = np.ptp(n0, axis=0).max()
    # remodeling moves are sub-millimetre: magnify them so the pattern can be seen
    mag = float(max(1.0, np.floor(0.03 * size / moved))) if moved > 0 else 1.0
    shown = n0 + mag * (n1 - n0)
    _draw_edges(ax, n0, stem, colors="0.5", linewidths=1.0, label="stem")
    _draw_edges(ax, n0, bone, colors="tab:blue", linewidths=0.8, label="bone, initial")
    _draw_edges(ax, shown, bone, colors="tab:red", linewidths=0.8,
                label=f"bone, iteration {n}" + (f" (changes ×{mag:g})" if mag > 1 else ""))
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]  (medial ← → lateral)" if not geometry0.axisymmetric else "r [mm]")
    ax.set_ylabel("y [mm] (proximal ↑)")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title(f"bone outline, initial and last (largest move {moved:.3g} mm)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _by_side(history: History):
    a = history.attrs
    side, s = np.asarray(a["site_side"]), np.asarray(a["site_s"])
    for name in ("medial", "lateral"):
        sel = np.flatnonzero(side == name)
        if sel.size:
            yield name, sel[np.argsort(s[sel])], s


def draw_smax(path: Path, history: History) -> None:
    plt = _pyplot()
    smax = history.site("s_max")
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, order, s in _by_side(history):
        ax.plot(s[order], smax[0][order], "--", label=f"{name}, initial")
        ax.plot(s[order], smax[-1][order], "-", label=f"{name}, last")
    ax.set_xlabel("s (fraction of interface length from the proximal end)")
    ax.set_ylabel("S_max [MPa]")
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def draw_ingrowth(path: Path, history: History) -> None:
    plt = _pyplot()
    h = history.site("h")
    sides = list(_by_side(history))
    fig, axes = plt.subplots(1, len(sides), figsize=(5 * len(sides), 4), squeeze=False)
    cmap = plt.get_cmap("viridis")
    for ax, (name, order, s) in zip(axes[0], sides):
        for i in range(len(h)):
            ax.plot(s[order], h[i][order], color=cmap(i / max(len(h) - 1, 1)), lw=0.8)
        ax.set_title(name)
        ax.set_xlabel("s from the proximal end")
        ax.set_ylabel("ingrowth h [mm]")
    fig.suptitle("ingrowth along the interface (dark → light: iterations)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _row_means(a: np.ndarray) -> np.ndarray:
    """Mean of each row over its finite entries (NaN for a row with none, silently)."""
    a = np.asarray(a, float)
    ok = np.isfinite(a)
    n = ok.sum(axis=1)
    return np.where(n > 0, np.where(ok, a, 0.0).sum(axis=1) / np.maximum(n, 1), np.nan)


def draw_history(path: Path, history: History) -> None:
    plt = _pyplot()
    it = np.arange(1, history.n_committed + 1)
    fig, axes = plt.subplots(2, 2, figsize=(9, 6))
    h = history.site("h")
    smax = history.site("s_max")
    panels = ((history.scalar("time"), "remodeling time"), (history.scalar("dt"), "Δt"),
              (_row_means(h) if len(h) else [], "mean ingrowth [mm]"),
              (_row_means(smax) if len(smax) else [], "mean S_max [MPa]"))
    for ax, (y, label) in zip(axes.ravel(), panels):
        ax.plot(it, y, ".-")
        ax.set_xlabel("iteration")
        ax.set_ylabel(label)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def draw_all(out: Path, history: History, geometry0) -> None:
    if history.n_committed == 0:
        return
    draw_outline(out / "outline.png", history, geometry0)
    draw_smax(out / "smax.png", history)
    draw_ingrowth(out / "ingrowth.png", history)
    draw_history(out / "history.png", history)
