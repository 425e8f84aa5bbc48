"""Write one global analysis: interface.csv, analysis.json, analysis.png and analysis.vtu."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from hipstab.core.units import INTERFACE_COLUMNS

from .analysis import GlobalResult
from .protocol import GlobalGeometry

COLUMNS = ("side", "s", "x", "y", "status", "pressure_rest", "pressure_peak", "shear_peak", "slip",
           "micromotion", "sigma_t", "sigma_n", "f_eff", "s_max")


def _col(state, name, m):
    return getattr(state, name) if state is not None else np.full(m, np.nan)


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v


def interface_columns(result: GlobalResult, geometry: GlobalGeometry,
                      s_max: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The columns of interface.csv (:data:`COLUMNS`) as arrays, one entry per node pair.

    Units and meanings: :data:`hipstab.core.units.INTERFACE_COLUMNS`.
    """
    itf = geometry.interface
    m = len(itf)
    xy = geometry.mesh.nodes[itf.pairs.bone]
    if xy.shape[1] == 3:  # 3-D: x and the axial coordinate z (the 2-D models' y)
        xy = xy[:, [0, 2]]
    s_max = np.full(m, np.nan) if s_max is None else np.asarray(s_max, float)
    peak, rest = result.peak, result.rest
    status = peak.status if peak is not None else (rest.status if rest is not None else np.full(m, "none"))
    return {
        "side": np.asarray(itf.side), "s": np.asarray(itf.s), "x": xy[:, 0], "y": xy[:, 1],
        "status": np.asarray(status),
        "pressure_rest": _col(rest, "pressure", m), "pressure_peak": _col(peak, "pressure", m),
        "shear_peak": _col(peak, "shear", m), "slip": _col(peak, "slip", m),
        "micromotion": np.asarray(result.micromotion), "sigma_t": _col(peak, "sigma_t", m),
        "sigma_n": _col(peak, "sigma_n", m), "f_eff": np.asarray(result.f_eff), "s_max": s_max,
    }


def write_analysis(result: GlobalResult, geometry: GlobalGeometry, out_dir, extra: dict | None = None,
                   s_max: np.ndarray | None = None, plot: bool = True, vtu: bool = True) -> dict[str, Path]:
    """Write the analysis files into ``out_dir``; returns their paths by kind.

    ``s_max`` (MPa, per interface pair) is supplied by the caller; NaN when absent.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cols = interface_columns(result, geometry, s_max)
    m = len(geometry.interface)
    paths = {"csv": out / "interface.csv", "json": out / "analysis.json"}
    with open(paths["csv"], "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for i in range(m):
            w.writerow([cols[c][i] if isinstance(cols[c][i], str) else f"{float(cols[c][i]):.10g}" for c in COLUMNS])
    summary = {"equilibrium": bool(result.equilibrium), "reason": result.reason,
               "interface_csv_columns": {k: {"unit": u, "meaning": d}
                                         for k, (u, d) in INTERFACE_COLUMNS.items()},
               "geometry": _jsonable(dict(geometry.info)), "timings": _jsonable(dict(result.timings)),
               "sigma_x_amplitude": _jsonable(result.sigma_x), "sigma_y_amplitude": _jsonable(result.sigma_y),
               "stimulus": _jsonable(dict(result.stimulus)), **_jsonable(extra or {})}
    paths["json"].write_text(json.dumps(summary, indent=2, allow_nan=True))
    if vtu:
        paths["vtu"] = out / "analysis.vtu"
        write_vtu(paths["vtu"], result, geometry)
    if plot:
        paths["png"] = out / "analysis.png"
        plot_analysis(paths["png"], result, geometry, title=str((extra or {}).get("title", "")))
    return paths


def analysis_mesh(result: GlobalResult, geometry: GlobalGeometry, extra: dict | None = None):
    """meshio quad8 (3-D: tetra10) mesh with rest/peak displacement and bone stress (plus
    ``extra`` point data)."""
    import meshio

    mesh = geometry.mesh
    if getattr(mesh, "dim", 2) == 3:  # quadratic tetrahedra (VTK's tetra10 order is scikit-fem's)
        data = {}
        for name, st in (("rest", result.rest), ("peak", result.peak)):
            if st is not None:
                data[f"u_{name}"] = st.u.reshape(-1, 3)
                data[f"stress_{name}"] = np.nan_to_num(st.stress).reshape(-1, 9)
        data.update(extra or {})
        return meshio.Mesh(mesh.points, [("tetra10", mesh.tets)], point_data=data,
                           cell_data={"region": [mesh.region.astype(np.int32)]})
    pts = np.column_stack([mesh.nodes, np.zeros(mesh.n_nodes)])
    data = {}
    for name, st in (("rest", result.rest), ("peak", result.peak)):
        if st is not None:
            data[f"u_{name}"] = np.column_stack([st.u.reshape(-1, 2), np.zeros(mesh.n_nodes)])
            data[f"stress_{name}"] = np.nan_to_num(st.stress)
    data.update(extra or {})
    return meshio.Mesh(pts, [("quad8", mesh.elements)], point_data=data,
                       cell_data={"region": [mesh.region.astype(np.int32)]})


def write_vtu(path, result: GlobalResult, geometry: GlobalGeometry) -> None:
    """ParaView file: quad8 cells, peak/rest displacement and bone stress as point data."""
    analysis_mesh(result, geometry).write(str(path))


END_NOTE = ("○ interface ends (bone top, stem tip): stress concentrations at the corners of the\n"
            "model, mesh-dependent; compare meshes away from them")


def plot_analysis(path, result: GlobalResult, geometry: GlobalGeometry, title: str = "") -> None:
    """Deformed mesh with contact status, and σ_tt, σ_nn, −pressure along each side of the
    interface (Figs. 22–23), the interface-end values marked as such."""
    # a bare Figure (no pyplot) and a fixed layout: pyplot's import and the constrained
    # layout's solver cost ≈ 0.3 s of a 2 s `hipstab analyze`
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    from ..fem.element import EDGES

    itf = geometry.interface
    sides = list(dict.fromkeys(itf.side.tolist()))
    width = 4 + 4.8 * len(sides)
    fig = Figure(figsize=(width, 6.8))
    ax = fig.subplots(1, 1 + len(sides), gridspec_kw=dict(
        width_ratios=[0.8] + [1] * len(sides), left=0.55 / width, right=1 - 0.3 / width,
        bottom=0.15, top=0.84, wspace=0.25))
    mesh = geometry.mesh
    st = result.peak or result.rest
    axi = geometry.axisymmetric
    dim3 = getattr(mesh, "dim", 2) == 3
    vert = 2 if dim3 else 1                   # the coordinate along the stem axis
    if dim3:
        # a 3-D model is drawn as its frontal (x–z) section: the interface pairs within 10° of
        # the medial and lateral meridians, each side's lines along its meridian of the quadrant
        xyz = mesh.nodes[itf.pairs.bone]
        phi = np.degrees(np.arctan2(xyz[:, 1], xyz[:, 0]))
        centre = {"lateral": 0.0, "anterior": 90.0, "medial": 180.0, "posterior": -90.0}
        near = {k: np.abs((phi - c + 180.0) % 360.0 - 180.0) < 10.0 for k, c in centre.items()}
    if st is not None and dim3:
        which = "peak" if result.peak is not None else "rest"
        ax[0].set_title(f"{which} state, frontal section (interface pairs)\n"
                        f"{'equilibrium' if result.equilibrium else 'FAILURE: ' + result.reason}",
                        fontsize=9)
        colors = {"stick": "tab:green", "slip": "tab:orange", "open": "tab:red"}
        frontal = near["medial"] | near["lateral"]
        for sname in colors:
            msk = (st.status == sname) & frontal
            ax[0].scatter(xyz[msk, 0], xyz[msk, 2], s=8, color=colors[sname],
                          label=f"{sname} ({int((st.status == sname).sum())} of all)", zorder=3)
        ax[0].legend(fontsize=7, title="contact (peak)", title_fontsize=7, loc="lower right")
        ax[0].set_aspect("equal")
        ax[0].set_xlabel("x [mm]   medial ← → lateral")
        ax[0].set_ylabel("z [mm]  (proximal ↑)")
    elif st is not None:
        u = st.u.reshape(-1, 2)
        scale = 0.1 * np.ptp(mesh.nodes, axis=0).max() / max(np.abs(u).max(), 1e-12)
        deformed = mesh.nodes + scale * u
        for reg, col in (("bone", "0.3"), ("stem", "tab:blue")):
            edges = mesh.elements[mesh.region_mask(reg)][:, EDGES].reshape(-1, 3)
            ax[0].add_collection(LineCollection(deformed[edges], colors=col, linewidths=0.5))
        ax[0].autoscale_view()
        which = "peak" if result.peak is not None else "rest"
        ax[0].set_title(f"{which} state, displacement ×{scale:.0f}\n"
                        f"{'equilibrium' if result.equilibrium else 'FAILURE: ' + result.reason}",
                        fontsize=9)
        ax[0].set_aspect("equal")
        colors = {"stick": "tab:green", "slip": "tab:orange", "open": "tab:red"}
        for sname in colors:
            msk = st.status == sname
            xy = mesh.nodes[itf.pairs.bone[msk]]
            ax[0].scatter(xy[:, 0], xy[:, 1], s=8, color=colors[sname],
                          label=f"{sname} ({int(msk.sum())})", zorder=3)
        ax[0].legend(fontsize=7, title="contact (peak)", title_fontsize=7, loc="lower right")
        ax[0].set_xlabel("r [mm]" if axi else "x [mm]   medial ← → lateral")
        ax[0].set_ylabel(("z" if axi else "y") + " [mm]  (proximal ↑)")
    for k, side in enumerate(sides):
        a = ax[1 + k]
        msk = np.flatnonzero((itf.side == side) & (near[side] if dim3 else True))
        msk = msk[np.argsort(mesh.nodes[itf.pairs.bone[msk], vert])]
        y = mesh.nodes[itf.pairs.bone[msk], vert]
        ends = [0, len(msk) - 1]
        for state, ls, label in ((result.rest, "--", "rest"), (result.peak, "-", "peak")):
            if state is None:
                continue
            for arr, color, name in ((state.sigma_t, "tab:blue", "σ_tt"),
                                     (state.sigma_n, "tab:red", "σ_nn"),
                                     (-state.pressure, "k", "−pressure")):
                v = arr[msk]
                a.plot(v, y, ls, color=color, lw=0.8 if name == "−pressure" else 1.4,
                       label=f"{name}, {label}")
                if label == "peak" or result.peak is None:
                    a.plot(v[ends], y[ends], "o", mfc="white", mec=color, ms=6, zorder=4)
                    if name != "−pressure":
                        for i in ends:
                            a.annotate(f"{v[i]:.1f}", (v[i], y[i]), textcoords="offset points",
                                       xytext=(6, -10 if i == ends[0] else 4), fontsize=7,
                                       color=color)
        a.axvline(0, color="0.6", lw=0.5)
        a.set_title(f"{side} interface" + (" (meridian ± 10°)" if dim3 else ""), fontsize=10)
        a.set_xlabel("stress in the bone at the interface [MPa]  (compression < 0)")
        a.set_ylabel(("z" if axi or dim3 else "y") + " [mm]")
        a.grid(alpha=0.3)
    if len(ax) > 1:  # one legend for the stress panels, below them (no 'best': ~1 s a figure)
        handles, labels = ax[1].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=6, fontsize=8)
    fig.suptitle((f"{title}\n" if title else "") + "global analysis: rest = interference fit, "
                 f"peak = fit + load\n{END_NOTE}", fontsize=9)
    fig.savefig(path, dpi=110)
