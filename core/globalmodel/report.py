"""Write one global analysis: interface.csv, analysis.json, analysis.png and analysis.vtu."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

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


def write_analysis(result: GlobalResult, geometry: GlobalGeometry, out_dir, extra: dict | None = None,
                   s_max: np.ndarray | None = None, plot: bool = True, vtu: bool = True) -> dict[str, Path]:
    """Write the analysis files into ``out_dir``; returns their paths by kind.

    ``s_max`` (MPa, per interface pair) is supplied by the caller; NaN when absent.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    itf = geometry.interface
    m = len(itf)
    xy = geometry.mesh.nodes[itf.pairs.bone]
    s_max = np.full(m, np.nan) if s_max is None else np.asarray(s_max, float)
    peak, rest = result.peak, result.rest
    status = peak.status if peak is not None else (rest.status if rest is not None else np.full(m, "none"))
    cols = {
        "side": itf.side, "s": itf.s, "x": xy[:, 0], "y": xy[:, 1], "status": status,
        "pressure_rest": _col(rest, "pressure", m), "pressure_peak": _col(peak, "pressure", m),
        "shear_peak": _col(peak, "shear", m), "slip": _col(peak, "slip", m),
        "micromotion": result.micromotion, "sigma_t": _col(peak, "sigma_t", m),
        "sigma_n": _col(peak, "sigma_n", m), "f_eff": result.f_eff, "s_max": s_max,
    }
    paths = {"csv": out / "interface.csv", "json": out / "analysis.json"}
    with open(paths["csv"], "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for i in range(m):
            w.writerow([cols[c][i] if isinstance(cols[c][i], str) else f"{float(cols[c][i]):.10g}" for c in COLUMNS])
    summary = {"equilibrium": bool(result.equilibrium), "reason": result.reason,
               "geometry": _jsonable(dict(geometry.info)), "timings": _jsonable(dict(result.timings)),
               "sigma_x_amplitude": _jsonable(result.sigma_x), "sigma_y_amplitude": _jsonable(result.sigma_y),
               "stimulus": _jsonable(dict(result.stimulus)), **_jsonable(extra or {})}
    paths["json"].write_text(json.dumps(summary, indent=2, allow_nan=True))
    if vtu:
        paths["vtu"] = out / "analysis.vtu"
        write_vtu(paths["vtu"], result, geometry)
    if plot:
        paths["png"] = out / "analysis.png"
        plot_analysis(paths["png"], result, geometry)
    return paths


def analysis_mesh(result: GlobalResult, geometry: GlobalGeometry, extra: dict | None = None):
    """meshio quad8 mesh with rest/peak displacement and bone stress (plus ``extra`` point data)."""
    import meshio

    mesh = geometry.mesh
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


def plot_analysis(path, result: GlobalResult, geometry: GlobalGeometry) -> None:
    """Deformed outline, contact status/pressure and σ_tt, σ_nn along the interface (Figs. 22–23)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..fem.element import EDGES

    itf = geometry.interface
    sides = list(dict.fromkeys(itf.side.tolist()))
    fig, ax = plt.subplots(1, 1 + len(sides), figsize=(5 + 4.5 * len(sides), 6))
    mesh = geometry.mesh
    st = result.peak or result.rest
    if st is not None:
        u = st.u.reshape(-1, 2)
        scale = 0.1 * np.ptp(mesh.nodes, axis=0).max() / max(np.abs(u).max(), 1e-12)
        for reg, col in (("bone", "0.3"), ("stem", "tab:blue")):
            tri = mesh.elements[mesh.region_mask(reg)][:, EDGES]
            for e in tri.reshape(-1, 3):
                p = mesh.nodes[e] + scale * u[e]
                ax[0].plot(p[:, 0], p[:, 1], color=col, lw=0.5)
        ax[0].set_title(f"deformed (×{scale:.0f}); {'equilibrium' if result.equilibrium else 'FAILURE'}")
        ax[0].set_aspect("equal")
        colors = {"stick": "tab:green", "slip": "tab:orange", "open": "tab:red"}
        for sname in colors:
            msk = st.status == sname
            xy = mesh.nodes[itf.pairs.bone[msk]]
            ax[0].scatter(xy[:, 0], xy[:, 1], s=8, color=colors[sname], label=sname, zorder=3)
        ax[0].legend(loc="upper right", fontsize=7)  # loc='best' costs ~1 s per figure
    for k, side in enumerate(sides):
        a = ax[1 + k]
        msk = itf.side == side
        y = mesh.nodes[itf.pairs.bone[msk], 1]
        for state, ls in ((result.rest, "--"), (result.peak, "-")):
            if state is None:
                continue
            a.plot(state.sigma_t[msk], y, ls, color="tab:blue", label=f"σ_tt {'rest' if ls == '--' else 'peak'}")
            a.plot(state.sigma_n[msk], y, ls, color="tab:red", label=f"σ_nn {'rest' if ls == '--' else 'peak'}")
            a.plot(-state.pressure[msk], y, ls, color="k", lw=0.8, label=f"−pressure {'rest' if ls == '--' else 'peak'}")
        a.set_title(f"{side} interface")
        a.set_xlabel("MPa")
        a.set_ylabel("y (mm)")
        a.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
