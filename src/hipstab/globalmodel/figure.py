"""The figure of one global analysis (``analysis.png``), drawn from plain arrays.

:func:`figure_data` reads what the figure shows off a result and its geometry into a dict of
numpy arrays and strings; :func:`draw` draws and saves that dict. Importing this module loads
neither the solver nor matplotlib (numpy only), so ``hipstab analyze`` can draw (and write its
VTU: :func:`draw_and_write_mesh`) in a process forked at start-up that imports matplotlib and
meshio (:func:`preload`) while the analysis runs (:mod:`hipstab.support.forked`).
"""

from __future__ import annotations

import numpy as np

END_NOTE = ("○ interface ends (bone top, stem tip): mesh-dependent stress concentrations at the "
            "model's corners, values printed; the axes are scaled to the rest")
COLORS = {"stick": "tab:green", "slip": "tab:orange", "open": "tab:red"}
# the quad8 element's edges as node triples (hipstab.engines.fem.element.EDGES, repeated here so
# that this module imports no FEM code; a test keeps the two equal)
EDGES = np.array([[0, 4, 1], [1, 5, 2], [2, 6, 3], [3, 7, 0]])


def preload() -> None:
    """Import what :func:`draw_and_write_mesh` needs (≈ 0.5 s: matplotlib's figure,
    collections, Agg; meshio)."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.collections  # noqa: F401
    import matplotlib.figure  # noqa: F401
    import meshio  # noqa: F401


def draw_and_write_mesh(png, data: dict, vtu=None, parts: tuple | None = None) -> None:
    """:func:`draw` ``data`` into ``png``; then, given ``vtu``, write the mesh of ``parts``
    (points, cells, point_data, cell_data: ``globalmodel.outputs.analysis_mesh_parts``)
    there with meshio."""
    draw(png, data)
    if vtu is not None:
        import meshio

        points, cells, point_data, cell_data = parts
        meshio.Mesh(points, cells, point_data=point_data, cell_data=cell_data).write(str(vtu))


def figure_data(result, geometry, title: str = "") -> dict:
    """What :func:`draw` shows of a :class:`~hipstab.globalmodel.GlobalResult` and its
    :class:`~hipstab.globalmodel.GlobalGeometry`: plain arrays (mm, MPa) and strings."""
    itf = geometry.interface
    mesh = geometry.mesh
    st = result.peak or result.rest
    dim3 = mesh.dim == 3
    vert = 2 if dim3 else 1                   # the coordinate along the stem axis
    sides = list(dict.fromkeys(itf.side.tolist()))
    data = {"title": title, "sides": sides, "dim3": dim3, "axisymmetric": bool(geometry.axisymmetric),
            "which": "peak" if result.peak is not None else "rest",
            "verdict": "equilibrium" if result.equilibrium else "FAILURE: " + result.reason,
            "state": None, "lines": {}}
    pts = mesh.nodes[itf.pairs.bone]
    if dim3:
        # a 3-D model is drawn as its frontal (x–z) section: the interface pairs within 10° of
        # the medial and lateral meridians, each side's lines along its meridian of the quadrant
        phi = np.degrees(np.arctan2(pts[:, 1], pts[:, 0]))
        centre = {"lateral": 0.0, "anterior": 90.0, "medial": 180.0, "posterior": -90.0}
        near = {k: np.abs((phi - c + 180.0) % 360.0 - 180.0) < 10.0 for k, c in centre.items()}
    if st is not None and dim3:
        frontal = near["medial"] | near["lateral"]
        data["state"] = {"counts": {s: int((st.status == s).sum()) for s in COLORS},
                         "points": {s: pts[(st.status == s) & frontal][:, [0, 2]] for s in COLORS}}
    elif st is not None:
        u = st.u.reshape(-1, 2)
        scale = 0.1 * np.ptp(mesh.nodes, axis=0).max() / max(np.abs(u).max(), 1e-12)
        deformed = mesh.nodes + scale * u
        data["state"] = {
            "scale": float(scale),
            "edges": {reg: deformed[mesh.elements[mesh.region_mask(reg)][:, EDGES].reshape(-1, 3)]
                      for reg in ("bone", "stem")},
            "counts": {s: int((st.status == s).sum()) for s in COLORS},
            "points": {s: pts[st.status == s] for s in COLORS}}
    for side in sides:
        msk = np.flatnonzero((itf.side == side) & (near[side] if dim3 else True))
        msk = msk[np.argsort(mesh.nodes[itf.pairs.bone[msk], vert])]
        data["lines"][side] = {"y": mesh.nodes[itf.pairs.bone[msk], vert], **{
            name: None if state is None else {"σ_tt": state.sigma_t[msk], "σ_nn": state.sigma_n[msk],
                                              "−pressure": -state.pressure[msk]}
            for name, state in (("rest", result.rest), ("peak", result.peak))}}
    return data


def stress_limits(lines: dict) -> tuple[float, float]:
    """x-limits (MPa) of a side's stress panel: the values between the interface ends (whose
    singular values would stretch the axis; they are marked and printed), padded, with 0."""
    vals = [np.asarray(v, float)[1:-1] for which in ("rest", "peak") if lines[which] is not None
            for v in lines[which].values()]
    vals = np.concatenate([v[np.isfinite(v)] for v in vals] + [np.zeros(1)])
    lo, hi = float(vals.min()), float(vals.max())
    pad = 0.08 * (hi - lo) + 0.5
    return lo - pad, hi + pad


def _title(title: str, width: int = 110) -> str:
    return title if len(title) <= width else title[:width - 1].rstrip() + "…"


def draw(path, data: dict) -> None:
    """Deformed mesh with contact status, and σ_tt, σ_nn, −pressure along each side of the
    interface (Figs. 22–23), the interface-end values marked as such; saved as PNG at ``path``."""
    # a bare Figure (no pyplot) and a fixed layout: pyplot's import and the constrained
    # layout's solver cost ≈ 0.3 s of a 2 s `hipstab analyze`
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    sides, dim3, axi, st = data["sides"], data["dim3"], data["axisymmetric"], data["state"]
    width = 4 + 4.8 * len(sides)
    fig = Figure(figsize=(width, 6.8))
    ax = fig.subplots(1, 1 + len(sides), gridspec_kw=dict(
        width_ratios=[0.8] + [1] * len(sides), left=0.55 / width, right=1 - 0.3 / width,
        bottom=0.2, top=0.86, wspace=0.25))
    if st is not None:
        if dim3:
            ax[0].set_title(f"{data['which']} state, frontal section (interface pairs)\n"
                            f"{data['verdict']}", fontsize=9)
        else:
            for reg, col in (("bone", "0.3"), ("stem", "tab:blue")):
                ax[0].add_collection(LineCollection(st["edges"][reg], colors=col, linewidths=0.5))
            ax[0].autoscale_view()
            ax[0].set_title(f"{data['which']} state, displacement ×{st['scale']:.0f}\n"
                            f"{data['verdict']}", fontsize=9)
        for sname, color in COLORS.items():
            xy = st["points"][sname]
            ax[0].scatter(xy[:, 0], xy[:, 1], s=8, color=color, zorder=3,
                          label=f"{sname} ({st['counts'][sname]}{' of all' if dim3 else ''})")
        ax[0].legend(fontsize=7, title="contact (peak)", title_fontsize=7, loc="upper center",
                     bbox_to_anchor=(0.5, -0.1), ncol=len(COLORS), frameon=False)  # off the mesh
        ax[0].set_aspect("equal")
        ax[0].set_xlabel("x [mm]   medial ← → lateral" if dim3 or not axi else "r [mm]")
        ax[0].set_ylabel(("z" if axi or dim3 else "y") + " [mm]  (proximal ↑)")
    for k, side in enumerate(sides):
        a = ax[1 + k]
        lines = data["lines"][side]
        y = lines["y"]
        ends = [0, len(y) - 1]
        x_lo, x_hi = stress_limits(lines)
        for which, ls in (("rest", "--"), ("peak", "-")):
            if lines[which] is None:
                continue
            for (name, v), color in zip(lines[which].items(), ("tab:blue", "tab:red", "k")):
                a.plot(v, y, ls, color=color, lw=0.8 if name == "−pressure" else 1.4,
                       label=f"{name}, {which}")
                if which == "peak" or lines["peak"] is None:
                    at = np.clip(v[ends], x_lo, x_hi)  # an end beyond the axis: at its edge
                    a.plot(at, y[ends], "o", mfc="white", mec=color, ms=6, zorder=4, clip_on=False)
                    if name != "−pressure":
                        for i, xi in zip(ends, at):
                            a.annotate(f"{v[i]:.1f}", (xi, y[i]), textcoords="offset points",
                                       xytext=(6, -10 if i == ends[0] else 4), fontsize=7,
                                       color=color)
        a.axvline(0, color="0.6", lw=0.5)
        a.set_xlim(x_lo, x_hi)
        a.set_title(f"{side} interface" + (" (meridian ± 10°)" if dim3 else ""), fontsize=10)
        a.set_xlabel("stress in the bone at the interface [MPa]  (compression < 0)")
        a.set_ylabel(("z" if axi or dim3 else "y") + " [mm]")
        a.grid(alpha=0.3)
    if len(ax) > 1:  # one legend for the stress panels, below them (no 'best': ~1 s a figure)
        handles, labels = ax[1].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=6, fontsize=8,
                   bbox_to_anchor=(0.5, 0.03), frameon=False)
    fig.suptitle((f"{_title(data['title'])}\n" if data["title"] else "") + "global analysis: rest = "
                 "interference fit, peak = fit + load", fontsize=9)
    fig.text(0.5, 0.005, END_NOTE, ha="center", va="bottom", fontsize=7, color="0.3")
    fig.savefig(path, dpi=110)
