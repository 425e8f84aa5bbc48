"""Write one global analysis: interface.csv, analysis.json, analysis.png and analysis.vtu."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from hipstab.config.units import INTERFACE_COLUMNS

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
    """The columns of interface.csv (:data:`COLUMNS`, and ``z`` after ``y`` for a 3-D
    geometry, whose x, y, z are the bone point's coordinates) as arrays, one per node pair.

    Units and meanings: :data:`hipstab.config.units.INTERFACE_COLUMNS`.
    """
    itf = geometry.interface
    m = len(itf)
    xy = geometry.mesh.nodes[itf.pairs.bone]      # 3-D: x, y, z (a ``z`` column after ``y``)
    s_max = np.full(m, np.nan) if s_max is None else np.asarray(s_max, float)
    peak, rest = result.peak, result.rest
    status = peak.status if peak is not None else (rest.status if rest is not None else np.full(m, "none"))
    return {
        "side": np.asarray(itf.side), "s": np.asarray(itf.s), "x": xy[:, 0], "y": xy[:, 1],
        **({"z": xy[:, 2]} if xy.shape[1] == 3 else {}), "status": np.asarray(status),
        "pressure_rest": _col(rest, "pressure", m), "pressure_peak": _col(peak, "pressure", m),
        "shear_peak": _col(peak, "shear", m), "slip": _col(peak, "slip", m),
        "micromotion": np.asarray(result.micromotion), "sigma_t": _col(peak, "sigma_t", m),
        "sigma_n": _col(peak, "sigma_n", m), "f_eff": np.asarray(result.f_eff), "s_max": s_max,
    }


def headline(cols: dict[str, np.ndarray]) -> dict:
    """The numbers a user looks for first, from :func:`interface_columns`' arrays: the peak
    state's largest contact pressure (MPa) and where (side, s), the largest micromotion (mm),
    and per side the interface length slipping at peak (mm: each slipping node's half of the
    spans to its neighbours along the side; for a 3-D interface, the count of slipping
    points instead, as ``slipping_points``)."""
    p = np.nan_to_num(np.asarray(cols["pressure_peak"], float), nan=-np.inf)
    i = int(np.argmax(p)) if p.size else -1
    mm = np.asarray(cols["micromotion"], float)
    out = {"peak_pressure_MPa": float(p[i]) if i >= 0 and np.isfinite(p[i]) else float("nan"),
           "peak_pressure_at": {"side": str(cols["side"][i]), "s": float(cols["s"][i])} if i >= 0 else {},
           "max_micromotion_mm": float(np.nanmax(mm)) if np.isfinite(mm).any() else float("nan")}
    side, status = np.asarray(cols["side"]), np.asarray(cols["status"])
    if "z" in cols:
        out["slipping_points"] = {str(k): int(np.sum((side == k) & (status == "slip")))
                                  for k in np.unique(side)}
        return out
    xy = np.column_stack([cols["x"], cols["y"]])
    lengths = {}
    for k in np.unique(side):
        order = np.flatnonzero(side == k)[np.argsort(np.asarray(cols["s"])[side == k])]
        span = np.linalg.norm(np.diff(xy[order], axis=0), axis=1)
        share = 0.5 * (np.r_[0.0, span] + np.r_[span, 0.0])
        lengths[str(k)] = float(share[status[order] == "slip"].sum())
    out["slip_length_mm"] = lengths
    return out


def write_analysis(result: GlobalResult, geometry: GlobalGeometry, out_dir, extra: dict | None = None,
                   s_max: np.ndarray | None = None, plot: bool = True, vtu: bool = True,
                   figure_process=None) -> dict[str, Path]:
    """Write the analysis files into ``out_dir``; returns their paths by kind.

    ``s_max`` (MPa, per interface pair) is supplied by the caller; NaN when absent. With
    ``figure_process`` (a :class:`~hipstab.support.forked.Forked`) the figure is drawn and
    the VTU written there, beside the other files, complete once the caller has joined it.
    """
    from hipstab.globalmodel.figure import draw, draw_and_write_mesh, figure_data

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "analysis.png"
    vtu_path = out / "analysis.vtu"
    in_child = figure_process is not None and plot
    if plot:
        data = figure_data(result, geometry, title=str((extra or {}).get("title", "")))
        if in_child:  # the child writes the VTU too: meshio is imported there, beforehand
            parts = analysis_mesh_parts(result, geometry) if vtu else None
            figure_process.submit(draw_and_write_mesh, png, data, vtu_path if vtu else None, parts)
        else:
            draw(png, data)
    cols = interface_columns(result, geometry, s_max)
    names = [c for c in (*COLUMNS[:4], "z", *COLUMNS[4:]) if c in cols]
    m = len(geometry.interface)
    paths = {"csv": out / "interface.csv", "json": out / "analysis.json"}
    with open(paths["csv"], "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for i in range(m):
            w.writerow([cols[c][i] if isinstance(cols[c][i], str) else f"{float(cols[c][i]):.10g}" for c in names])
    summary = {"equilibrium": bool(result.equilibrium), "reason": result.reason,
               "interface_csv_columns": {k: {"unit": u, "meaning": d}
                                         for k, (u, d) in INTERFACE_COLUMNS.items()},
               "geometry": _jsonable(dict(geometry.info)), "timings": _jsonable(dict(result.timings)),
               "sigma_x_amplitude": _jsonable(result.sigma_x), "sigma_y_amplitude": _jsonable(result.sigma_y),
               "stimulus": _jsonable(dict(result.stimulus)), "headline": _jsonable(headline(cols)),
               **_jsonable(extra or {})}
    paths["json"].write_text(json.dumps(summary, indent=2, allow_nan=True))
    if vtu:
        paths["vtu"] = vtu_path
        if not in_child:
            write_vtu(vtu_path, result, geometry)
    if plot:
        paths["png"] = png
    return paths


def analysis_mesh_parts(result: GlobalResult, geometry: GlobalGeometry,
                        extra: dict | None = None) -> tuple:
    """The arrays of :func:`analysis_mesh` (points, cells, point_data, cell_data) without
    meshio, to build the mesh elsewhere (``hipstab analyze``'s drawing process)."""
    mesh = geometry.mesh
    n = mesh.n_nodes
    data = {}
    for name, st in (("rest", result.rest), ("peak", result.peak)):
        if st is not None:
            data[f"u_{name}"] = _xyz(st.u.reshape(n, mesh.dim))
            data[f"stress_{name}"] = np.nan_to_num(st.stress).reshape(n, -1)
    if result.stimulus:  # S at the remodeling surfaces' points, NaN elsewhere
        stim = np.full(n, np.nan)
        for name, s in geometry.surfaces.items():
            stim[s.points] = result.stimulus[name]
        data["stimulus"] = stim
    data.update(extra or {})
    return (_xyz(mesh.nodes), [(mesh.vtk_cell, mesh.connectivity)], data,
            {"region": [mesh.region.astype(np.int32)]})


def analysis_mesh(result: GlobalResult, geometry: GlobalGeometry, extra: dict | None = None):
    """meshio mesh of the geometry's own cells (quad8 or tetra10) with rest/peak displacement,
    stress and ``stimulus`` (S at the remodeling surfaces' points) as point data, plus
    ``extra`` point data."""
    import meshio

    points, cells, point_data, cell_data = analysis_mesh_parts(result, geometry, extra)
    return meshio.Mesh(points, cells, point_data=point_data, cell_data=cell_data)


def _xyz(v: np.ndarray) -> np.ndarray:
    """(N, 2 or 3) → (N, 3): plane vectors get z = 0 (VTK's points and vectors are 3-D)."""
    return v if v.shape[1] == 3 else np.column_stack([v, np.zeros(len(v))])



def write_vtu(path, result: GlobalResult, geometry: GlobalGeometry) -> None:
    """ParaView file: quad8 cells, peak/rest displacement and bone stress as point data."""
    analysis_mesh(result, geometry).write(str(path))

