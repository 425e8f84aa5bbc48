"""The PNG plots of a run (docs/spec.md §8), drawn from the history with matplotlib (Agg).

- ``outline.png``: the bone outline at the start and at the last iteration with the change
  magnified, resorbed regions filled red and deposited ones blue, the Gruen zones marked,
  and close-ups where remodeling happens (calcar, lateral upper corner, stem tip) — the
  dissertation's Figs. 29–46.
- ``ingrowth.png``: ingrowth along the interface over remodeling time, one curve per sampled
  iteration coloured by a remodeling-time colorbar; polished segments shaded.
- ``smax.png``: S_max and f_eff along the interface, initial and last, medial and lateral
  in distinct colours and markers.
- ``history.png``: remodeling time, Δt, mean ingrowth and mean S_max over the iterations.
- ``gruen.png``: per-cent bone change per Gruen zone at chosen times, bars around a stem
  sketch (:mod:`.gruen_plot`): at ``run.report_times_months`` (calendar runs) or
  ``run.report_times``, else at a quarter, half, three quarters and the end of the run.

Every figure carries the case's title; remodeling time is in T (:mod:`hipstab.config.units`);
with ``[remodeling] months_per_T`` every time axis has a second scale in months.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hipstab.config.units import MONTHS, TIME, months_label, time_label

from hipstab.feedback import gruen as G
from hipstab.feedback.history import History, months_per_T
from .final import final_nodes as _final_nodes
from .gruen_plot import draw_gruen
from .gruen_series import gruen_series
from .mpl import pyplot as _pyplot
from .plots3d import draw_outline_3d
from hipstab.support.outdir import replacing

EDGES = ((0, 4, 1), (1, 5, 2), (2, 6, 3), (3, 7, 0))
SIDE_STYLE = {"medial": {"color": "tab:blue", "marker": "o"},
              "lateral": {"color": "tab:orange", "marker": "s"},
              "anterior": {"color": "tab:green", "marker": "^"},    # 3-D quadrants
              "posterior": {"color": "tab:purple", "marker": "v"}}
RESORPTION, DEPOSITION = "#d62728", "#1f77b4"
MAX_CURVES = 12
"""ingrowth.png draws at most this many iterations (evenly spaced, first and last included)."""


def boundary_edges(elements: np.ndarray) -> np.ndarray:
    """(k, 3) node triples of the quad8 edges used by exactly one element."""
    e = np.concatenate([elements[:, list(t)] for t in EDGES])
    key = np.sort(e[:, [0, 2]], axis=1)
    _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return e[count[inv.ravel()] == 1]


def _draw_edges(ax, nodes, edges, **kw):
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection(nodes[edges], **kw))


def run_title(history: History) -> str:
    """The case's title (or its file name) for figure titles."""
    a = history.attrs
    try:
        title = json.loads(a.get("case_json", "{}")).get("title", "")
    except ValueError:
        title = ""
    return title or str(a.get("case_file", history.path.parent.name))


def _short(title: str, n: int = 110) -> str:
    return title if len(title) <= n else title[:n - 1] + "…"


def _months(history: History) -> float | None:
    return months_per_T(history.attrs)


def _t_text(history: History, t: float) -> str:
    """``t = 12.3 T`` (``= 4.5 months`` with months_per_T)."""
    m = _months(history)
    return f"t = {t:.4g} {TIME}" + (f" = {t * m:.3g} {MONTHS}" if m is not None else "")


def months_axis(ax, history: History, axis: str = "x", what: str = "time") -> None:
    """A second scale in months along a remodeling-time ``axis`` of ``ax`` (calendar runs)."""
    m = _months(history)
    if m is None:
        return
    fwd, inv = (lambda t: t * m), (lambda mo: mo / m)
    sec = ax.secondary_xaxis("top", functions=(fwd, inv)) if axis == "x" else \
        ax.secondary_yaxis("right", functions=(fwd, inv))
    (sec.set_xlabel if axis == "x" else sec.set_ylabel)(months_label(what), fontsize=8)
    sec.tick_params(labelsize=7)


# --- outline -------------------------------------------------------------------------

def outline_data(history: History, geometry0) -> dict:
    """Initial and last positions of every remodeling surface, their normal moves and the
    magnification used to show them."""
    n = history.n_committed
    mesh = geometry0.mesh
    n0 = history.mesh_nodes(0) if n else mesh.nodes
    n1 = _final_nodes(history, geometry0, n - 1) if n else mesh.nodes
    surfaces = {}
    for name, surf in geometry0.surfaces.items():
        p0, p1 = n0[surf.nodes], n1[surf.nodes]
        surfaces[name] = {"p0": p0, "p1": p1, "d": np.einsum("ij,ij->i", p1 - p0, surf.normals)}
    moved = max((np.abs(s["d"]).max(initial=0.0) for s in surfaces.values()), default=0.0)
    size = np.ptp(n0, axis=0).max()
    # remodeling moves are sub-millimetre: magnify them to ~3 % of the model size
    mag = float(max(1.0, np.floor(0.03 * size / moved))) if moved > 0 else 1.0
    if n and history.remeshing and mag > 1:
        # resampling slides surface nodes along the outline; magnified, that slide would
        # distort the drawing: draw the normal moves only (a surface's end nodes, which
        # resampling keeps and other surfaces share, with their whole move)
        n1 = n1.copy()
        for name, surf in geometry0.surfaces.items():
            sf = surfaces[name]
            normal = sf["p0"] + sf["d"][:, None] * surf.normals
            normal[[0, -1]] = sf["p1"][[0, -1]]
            sf["p1"] = normal
            n1[surf.nodes[1:-1]] = normal[1:-1]
    return {"n0": n0, "n1": n1, "surfaces": surfaces, "moved": moved, "mag": mag}


def _fill_changes(ax, data: dict, mag: float) -> None:
    """Quads between the initial and the (magnified) last outline of each surface, red
    where bone resorbed, blue where it was deposited."""
    from matplotlib.collections import PolyCollection

    polys, colors = [], []
    for s in data["surfaces"].values():
        p0, p1, d = s["p0"], s["p0"] + mag * (s["p1"] - s["p0"]), s["d"]
        for i in range(len(p0) - 1):
            dd = 0.5 * (d[i] + d[i + 1])
            if abs(dd) < 1e-9:
                continue
            polys.append([p0[i], p0[i + 1], p1[i + 1], p1[i]])
            colors.append(RESORPTION if dd < 0 else DEPOSITION)
    if polys:
        ax.add_collection(PolyCollection(polys, facecolors=colors, edgecolors=colors,
                                         linewidths=0.3, alpha=0.75, zorder=2))


def _changes(data: dict) -> tuple[bool, bool]:
    """(any resorbed, any deposited) quad of :func:`_fill_changes`, by the same rule."""
    dd = np.concatenate([0.5 * (s["d"][:-1] + s["d"][1:]) for s in data["surfaces"].values()]
                        or [np.zeros(0)])
    return bool((dd <= -1e-9).any()), bool((dd >= 1e-9).any())


def outline_legend(data: dict, mag: float):
    """The outline figure's legend handles: the fills only where the figure has them."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    resorbed, deposited = _changes(data)
    return [Line2D([], [], color="k", ls=":", lw=0.8, label="bone, initial"),
            Line2D([], [], color="k", lw=1.0,
                   label="bone, last" + (f" (change ×{mag:g})" if mag > 1 else "")),
            *([Patch(color=RESORPTION, alpha=0.75, label="resorbed")] if resorbed else []),
            *([Patch(color=DEPOSITION, alpha=0.75, label="deposited")] if deposited else []),
            Patch(color="0.85", label="stem")]


def _largest_move_in(data: dict, window) -> float:
    x0, x1, y0, y1 = window
    best = 0.0
    for sf in data["surfaces"].values():
        p = sf["p0"]
        inside = (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)
        best = max(best, float(np.abs(sf["d"][inside]).max(initial=0.0)))
    return best


STILL_FRACTION = 0.01
"""A close-up whose largest move is below this fraction of the run's largest move (or zero)
shows nothing that moved (drawn ×mag it stays within a line width): the panel says so."""


def still_note(moved_here: float, moved: float) -> str | None:
    """The note a close-up panel carries when nothing in it visibly moved (its largest move
    ``moved_here`` mm below :data:`STILL_FRACTION` of the run's largest move ``moved`` mm, or
    no move at all); None when something did.

    >>> still_note(0.00011, 0.53)
    'nothing moved here\\n(largest move 0.00011 mm)'
    >>> still_note(0.2, 0.53) is None
    True
    """
    if moved_here > STILL_FRACTION * moved and moved_here > 0:
        return None
    return f"nothing moved here\n(largest move {moved_here:.2g} mm)"


def _draw_model(ax, geometry0, data: dict, mag: float, label: bool = False) -> None:
    mesh = geometry0.mesh
    n0, n1 = data["n0"], data["n1"]
    stem = boundary_edges(mesh.elements[mesh.region_mask("stem")])
    bone = boundary_edges(mesh.elements[mesh.region_mask("bone")])

    stem_el = mesh.elements[mesh.region_mask("stem")][:, [0, 1, 2, 3]]
    from matplotlib.collections import PolyCollection

    ax.add_collection(PolyCollection(n0[stem_el], facecolors="0.85", edgecolors="none", zorder=0))
    _draw_edges(ax, n0, stem, colors="0.45", linewidths=0.8, zorder=1)
    _draw_edges(ax, n0, bone, colors="k", linewidths=0.6, linestyles=":", zorder=3)
    shown = n0 + mag * (n1 - n0)
    _draw_edges(ax, shown, bone, colors="k", linewidths=1.0, zorder=4)
    _fill_changes(ax, data, mag)


def _gruen(ax, geometry0, n0) -> None:
    """Dashed lines between the Gruen zones (thirds of the embedded stem) and their numbers."""
    mesh = geometry0.mesh
    bone_xy = n0[mesh.region_nodes("bone")]
    stem_y = n0[mesh.region_nodes("stem"), 1]
    y_tip, y_top = float(stem_y.min()), float(bone_xy[:, 1].max())
    third = (y_top - y_tip) / 3
    x_lo, x_hi = float(bone_xy[:, 0].min()), float(bone_xy[:, 0].max())
    for k in range(4):
        y = y_top - k * third
        ax.plot([x_lo - 4, x_hi + 4], [y, y], color="0.6", lw=0.5, ls="--", zorder=0)
    axisym = geometry0.axisymmetric
    for k in range(3):
        y = y_top - (k + 0.5) * third
        ax.text(x_hi + 2, y, str(1 + k), ha="left", va="center", fontsize=8, color="0.3")
        if not axisym:
            ax.text(x_lo - 2, y, str(7 - k), ha="right", va="center", fontsize=8, color="0.3")
    ax.text(0.5 * (x_lo + x_hi) if not axisym else x_hi + 2, y_tip - 0.5 * third, "4",
            ha="center", va="center", fontsize=8, color="0.3")


def _windows(geometry0, n0) -> list[tuple[str, tuple[float, float, float, float]]]:
    """(title, (x0, x1, y0, y1)) of the close-up panels: calcar, lateral upper corner and
    stem tip (axisymmetric: bone top and stem tip)."""
    mesh = geometry0.mesh
    bone_xy = n0[mesh.region_nodes("bone")]
    stem_xy = n0[mesh.region_nodes("stem")]
    y_tip, y_top = float(stem_xy[:, 1].min()), float(bone_xy[:, 1].max())
    x_lo, x_hi = float(bone_xy[:, 0].min()), float(bone_xy[:, 0].max())
    half = 9.0

    def around(role, fallback):  # the centre of the surfaces of a role (core names none)
        nodes = [s.nodes for s in geometry0.surfaces_with_role(role).values()]
        if nodes:
            c = n0[np.concatenate(nodes)].mean(axis=0)
            return float(c[0]), float(c[1]) - 3.0
        return fallback

    out = []
    if geometry0.axisymmetric:
        cx, cy = around("calcar", (0.5 * (x_lo + x_hi), y_top - 3))  # the axisymmetric bone top
        out.append(("bone top", (cx - half, cx + half, cy - half, cy + half)))
    else:
        stem_lo = float(stem_xy[:, 0].min())
        stem_hi = float(stem_xy[:, 0].max())
        cx, cy = around("calcar", (0.5 * (x_lo + stem_lo), y_top - 3))
        out.append(("calcar (medial bone top)", (cx - half, cx + half, cy - half, cy + half)))
        cx, cy = around("lateral_corner", (0.5 * (x_hi + stem_hi), y_top - 3))
        out.append(("lateral upper corner", (cx - half, cx + half, cy - half, cy + half)))
    lo = min(x_lo, float(stem_xy[:, 0].min())) - 2.0
    hi = max(x_hi, float(stem_xy[:, 0].max())) + 2.0
    dy = max(0.3 * (hi - lo), 10.0)
    out.append(("stem tip", (lo, hi, y_tip - dy, y_tip + dy)))
    return out


def draw_outline(path: Path, history: History, geometry0) -> None:
    plt = _pyplot()
    data = outline_data(history, geometry0)
    mag = data["mag"]
    fig = plt.figure(figsize=(11, 9), layout="constrained")
    wins = _windows(geometry0, data["n0"])
    gs = fig.add_gridspec(2, 3, width_ratios=[1.25, 1, 1], height_ratios=[1.2, 1])
    ax = fig.add_subplot(gs[:, 0])
    _draw_model(ax, geometry0, data, mag)
    _gruen(ax, geometry0, data["n0"])
    ax.autoscale()
    ax.set_aspect("equal")
    x_lo, x_hi = ax.get_xlim()
    pad = 0.35 * (x_hi - x_lo)
    ax.set_xlim(x_lo - pad, x_hi + pad)
    ax.set_xlabel("r [mm]" if geometry0.axisymmetric else "x [mm]   medial ← → lateral")
    ax.set_ylabel("y [mm]  (proximal ↑)")
    ax.set_title("whole bone; Gruen zones " + ("1–4" if geometry0.axisymmetric else "1–7"),
                 fontsize=9)
    for (title, (x0, x1, y0, y1)), cell in zip(wins, (gs[0, 1], gs[0, 2], gs[1, 1:])
                                               if len(wins) == 3 else (gs[0, 1:], gs[1, 1:])):
        a = fig.add_subplot(cell)
        _draw_model(a, geometry0, data, mag)
        a.set_xlim(x0, x1)
        a.set_ylim(y0, y1)
        a.set_aspect("equal", adjustable="box")
        here = _largest_move_in(data, (x0, x1, y0, y1))
        a.set_title(f"{title}\nlargest move {here:.2g} mm, drawn ×{mag:g}", fontsize=9)
        note = still_note(here, data["moved"])
        if note:  # an unchanged close-up says so instead of looking empty
            a.text(0.5, 0.5, note, transform=a.transAxes, ha="center", va="center", fontsize=9,
                   color="0.25", zorder=6, bbox={"fc": "white", "ec": "0.6", "alpha": 0.9})
        a.tick_params(labelsize=7)
        a.set_xlabel("x [mm]" if not geometry0.axisymmetric else "r [mm]", fontsize=8)
        a.set_ylabel("y [mm]", fontsize=8)
        ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="0.4", lw=0.6,
                                   ls="-", zorder=5))
    n = history.n_committed
    t = float(history.scalar("time")[-1]) if n else 0.0
    fig.suptitle(f"{_short(run_title(history))}\nbone outline after {n} iterations, "
                 f"{_t_text(history, t)}; largest move {data['moved']:.3g} mm, drawn ×{mag:g}",
                 fontsize=10)
    fig.legend(handles=outline_legend(data, mag), loc="outside lower center", ncol=5, fontsize=8)
    with replacing(path) as tmp:  # a kill never leaves half a PNG
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


# --- along the interface -----------------------------------------------------------------

def _by_side(history: History):
    a = history.attrs
    side, s = np.asarray(a["site_side"]), np.asarray(a["site_s"])
    for name in SIDE_STYLE:  # a 2-D model has medial and lateral sites only
        sel = np.flatnonzero(side == name)
        if sel.size:
            yield name, sel[np.argsort(s[sel])], s


def _shade_smooth(ax, history: History, order, s) -> None:
    """Grey bands over the polished (smooth) part of this side's interface."""
    group = np.asarray(history.attrs["site_group"])[order]
    ss = s[order]
    smooth = group < 0
    i = 0
    first = True
    while i < len(ss):
        if smooth[i]:
            j = i
            while j + 1 < len(ss) and smooth[j + 1]:
                j += 1
            lo = ss[i - 1] if i > 0 else ss[i]
            ax.axvspan(0.5 * (lo + ss[i]) if i > 0 else ss[i], ss[j], color="0.9", zorder=0,
                       label="polished" if first else None)
            first = False
            i = j + 1
        else:
            i += 1


def _sample_rows(n: int, k: int = MAX_CURVES) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, k)).round().astype(int))


def draw_ingrowth(path: Path, history: History) -> None:
    plt = _pyplot()
    from matplotlib.colors import Normalize

    h = history.site("h")
    time = history.scalar("time")
    sides = list(_by_side(history))
    fig, axes = plt.subplots(1, len(sides), figsize=(5.2 * len(sides) + 1.2, 4.6), squeeze=False,
                             sharey=True, layout="constrained")
    cmap = plt.get_cmap("viridis")
    norm = Normalize(vmin=0.0, vmax=max(float(time[-1]), 1e-12))
    rows = _sample_rows(len(h))
    for ax, (name, order, s) in zip(axes[0], sides):
        _shade_smooth(ax, history, order, s)
        for i in rows:
            last = i == len(h) - 1
            ax.plot(s[order], h[i][order], color=cmap(norm(time[i])), lw=1.8 if last else 0.9,
                    marker=SIDE_STYLE[name]["marker"] if last else None, ms=3)
        ax.set_title(f"{name} interface")
        ax.set_xlabel("s (fraction of the interface length from its proximal end)")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper right")
    axes[0, 0].set_ylabel("ingrowth h [mm]")
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    bar = fig.colorbar(sm, ax=axes[0].tolist(), label=time_label())
    months_axis(bar.ax, history, "y")
    fig.suptitle(f"{_short(run_title(history))}\ningrowth along the interface; "
                 f"{len(rows)} of {len(h)} iterations, last with markers", fontsize=10)
    with replacing(path) as tmp:  # a kill never leaves half a PNG
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


def smax_legend(history: History):
    """The S_max figure's legend handles: "polished segment" only for a case that has one."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    n = history.n_committed
    polished = bool((np.asarray(history.attrs["site_group"]) < 0).any())
    return [Line2D([], [], color="0.45", ls="--", marker="o", mfc="white", label="initial"),
            Line2D([], [], color="k", ls="-", marker="o", label=f"iteration {n} (side colour)"),
            *([Patch(color="0.9", label="polished segment")] if polished else [])]


def draw_smax(path: Path, history: History) -> None:
    plt = _pyplot()
    smax = history.site("s_max")
    f_eff = history.site("f_eff")
    sides = list(_by_side(history))
    fig, axes = plt.subplots(2, len(sides), figsize=(5 * len(sides) + 1, 6.5), sharex=True,
                             sharey="row", squeeze=False, layout="constrained")
    n = history.n_committed
    for k, (name, order, s) in enumerate(sides):
        st = SIDE_STYLE[name]
        for ax, y in ((axes[0, k], smax), (axes[1, k], f_eff)):
            _shade_smooth(ax, history, order, s)
            ax.plot(s[order], y[0][order], ls="--", lw=1.0, color="0.45", marker=st["marker"],
                    ms=4, mfc="white", label="initial")
            ax.plot(s[order], y[-1][order], ls="-", lw=1.6, color=st["color"],
                    marker=st["marker"], ms=4, label=f"iteration {n}")
            ax.grid(alpha=0.3)
        axes[0, k].set_title(f"{name} interface", color=st["color"])
        axes[1, k].set_xlabel("s (fraction of the interface length from its proximal end)")
    axes[0, 0].set_ylabel("S_max [MPa]")
    axes[1, 0].set_ylabel("f_eff [-]  (S_max / P, P ≥ 1 MPa)")
    fig.legend(handles=smax_legend(history), loc="outside lower center", ncol=3, fontsize=8)
    fig.suptitle(f"{_short(run_title(history))}\ninterface strength S_max (eq. 7, capped at "
                 "τ_cap) and effective friction f_eff (eq. 8), initial and last", fontsize=10)
    with replacing(path) as tmp:  # a kill never leaves half a PNG
        fig.savefig(tmp, dpi=120)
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
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), layout="constrained")
    time = history.scalar("time")
    h = history.site("h")
    group = np.asarray(history.attrs["site_group"])
    coated = group >= 0
    smax = history.site("s_max")
    panels = ((axes[0, 0], it, time, "iteration", time_label()),
              (axes[0, 1], time, history.scalar("dt"), time_label(), time_label("step Δt")),
              (axes[0, 2], time, history.scalar("dt_scale"), time_label(),
               "step scale (× the movement limits)"),
              (axes[1, 0], time, _row_means(h[:, coated]) if coated.any() else np.full(len(it), np.nan),
               time_label(), "mean ingrowth of coated sites [mm]"),
              (axes[1, 1], time, _row_means(smax), time_label(), "mean S_max [MPa]"))
    for ax, x, y, xl, yl in panels:
        ax.plot(x, y, ".-", ms=4)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
        if xl == time_label():
            months_axis(ax, history, "x")
    months_axis(axes[0, 0], history, "y")
    months_axis(axes[0, 1], history, "y", "Δt")
    for ax in (axes[0, 1], axes[0, 2]):
        ok = ax.lines[0].get_ydata()
        ok = ok[np.isfinite(ok)]
        if ok.size and ok.min() > 0 and ok.max() > 20 * ok.min():
            ax.set_yscale("log")
    ax = axes[1, 2]  # the dissertation's interface resorption: ingrowth lost, per side
    three_d = history.dim == 3
    series = [(k, k.split("_")[-2]) for k in history.group["scalars"].array_keys()
              if k.startswith("interface_resorption_volume_" if three_d else "interface_resorption_area_")]
    for key, side in sorted(series):
        ax.plot(time, history.scalar(key), ".-", ms=3, label=side, **({"color": SIDE_STYLE[side]["color"]}
                                                                        if side in SIDE_STYLE else {}))
    ax.set_xlabel(time_label())
    ax.set_ylabel("interface resorption: ingrowth lost " + ("[mm³]" if three_d else "[mm²]"))
    ax.grid(alpha=0.3)
    months_axis(ax, history, "x")
    if series:
        ax.legend(fontsize=7)
    m = _months(history)
    fig.suptitle(f"{_short(run_title(history))}\nrun history ({TIME}: remodeling time unit, "
                 "K = rate constant; " + (f"1 {TIME} = {m:g} {MONTHS}, [remodeling] months_per_T)"
                                           if m is not None else "no calendar time)"), fontsize=10)
    with replacing(path) as tmp:  # a kill never leaves half a PNG
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


def draw_all(out: Path, history: History, geometry0) -> None:
    if history.n_committed == 0:
        return
    if history.dim == 3:  # a frontal section (y = 0) instead of the 2-D outline
        draw_outline_3d(out / "outline.png", history, geometry0, _short(run_title(history)))
    else:
        draw_outline(out / "outline.png", history, geometry0)
    draw_smax(out / "smax.png", history)
    draw_ingrowth(out / "ingrowth.png", history)
    draw_history(out / "history.png", history)
    draw_gruen_run(out / "gruen.png", history, geometry0)


def gruen_times(history: History) -> list[float]:
    """The remodeling times (T) gruen.png shows: ``run.report_times_months`` / months_per_T
    (calendar runs), else ``run.report_times``, those the run reached; if none, a quarter,
    half, three quarters and the end of the run."""
    case = json.loads(history.attrs.get("case_json", "{}")).get("run", {})
    t_end = float(history.scalar("time")[-1])
    m = _months(history)
    wanted = [x / m for x in case.get("report_times_months", [])] if m is not None else []
    wanted = wanted or list(case.get("report_times", []))
    reached = sorted(t for t in wanted if 0 < t <= t_end)
    return reached or [f * t_end for f in (0.25, 0.5, 0.75, 1.0)]


def draw_gruen_run(path: Path, history: History, geometry0) -> None:
    """gruen.png of a run (:func:`gruen_times`; :mod:`.gruen_plot`)."""
    time, pct, _ = gruen_series(history, geometry0)
    times = gruen_times(history)
    rows = G.pct_at(time, pct, times)
    panels = [(_t_text(history, t), G.as_dict(r)) for t, r in zip(times, rows)]
    three_d = history.dim == 3
    draw_gruen(path, panels, axisym=bool(getattr(geometry0, "axisymmetric", False)),
               title=f"{_short(run_title(history))}\nbone {'volume' if three_d else 'area'} change per "
               f"Gruen zone, % of the zone's initial bone (at constant tissue density the analogue "
               f"of DEXA's BMD change)")
