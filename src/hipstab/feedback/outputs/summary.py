"""summary.json and the plots of a run, re-drawn from the history alone (docs/spec.md §8)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import attrs as _attrs
import numpy as np

from hipstab.config.case import InterfaceSection
from hipstab.feedback import gruen as G
from hipstab.feedback import metrics as M
from hipstab.feedback import metrics3d
from hipstab.feedback.ends import end_zone_map, end_zone_map_3d
from hipstab.config.units import time_unit_note

from hipstab.feedback.clamping import clamped_detail
from hipstab.feedback.history import History, months_per_T
from hipstab.feedback.rundir import load_run_case, read_run_case

from .final import final_bone_mesh, final_nodes as _final_nodes
from .gruen_series import gruen_series
from .plots import draw_all


def _rate_K(attrs: dict) -> float:
    try:
        return float(json.loads(attrs["case_json"]).get("remodeling", {}).get("rate_K", 1.0))
    except (KeyError, ValueError, AttributeError):
        return 1.0


def compute_summary(history: History, geometry0, status: str, reason: str,
                    timings: dict[str, float]) -> dict[str, Any]:
    n = history.n_committed
    a = history.attrs
    side = np.asarray(a["site_side"])
    s = np.asarray(a["site_s"])
    h_min = np.asarray(a["h_min"])
    group = np.asarray(a["site_group"])
    out: dict[str, Any] = {"status": status, "reason": reason, "iterations": n,
                           "time": float(history.scalar("time")[-1]) if n else 0.0}
    months = months_per_T(a)
    if months is not None:
        out["time_months"] = out["time"] * months
    met: dict[str, Any] = {}
    if n:
        last = n - 1
        h_init = site_h_init(history)
        h, detached = history.site("h")[last], history.site("detached")[last]
        if history.dim == 3:
            itf = metrics3d.interface_metrics_3d(side, geometry0.interface.pairs.area, group, h, h_init,
                                                 h_min, detached)
            met.update(_metrics_3d(history, geometry0, last, side, itf))
        else:
            xy0 = (history.site("x")[0], history.site("y")[0]) if a.get("slide_ends", False) else (None, None)
            itf = M.interface_metrics(side, s, history.site("x")[last], history.site("y")[last], group,
                                      h, h_init, h_min, detached, geometry0.axisymmetric, *xy0)
            met.update(_metrics_2d(history, geometry0, last, itf))
        area = geometry0.interface.pairs.area
        smax = history.site("s_max")
        cap = [float(np.nansum(smax[i] * area)) for i in (0, last)]
        met["interface_shear_capacity_N"] = {"initial": cap[0], "last": cap[1]}
        met["load_capacity_N"] = dict(met["interface_shear_capacity_N"])  # old name (docs/spec.md §8)
        met["load_capacity_factor"] = _load_factors(history)
        gruen = gruen_series(history, geometry0)
        met["bone_change_pct_by_gruen_zone_series"] = _series_json(gruen, months)
        met["at_times"] = _at_times(history, gruen)
        if months is not None:
            met["at_months"] = _at_months(history, gruen, months)
        met["clamped_lookups"] = int(np.nansum(history.scalar("clamped")))
    out["metrics"] = met
    out["clamped_lookups"] = met.get("clamped_lookups", 0)
    out["clamped_lookups_detail"] = clamped_detail(history, end_map=_end_map(history, geometry0))
    out["time_unit"] = time_unit_note(_rate_K(a), months)
    out["databases"] = list(a.get("databases", []))
    out["timings"] = {k: float(v) for k, v in timings.items()}
    return out


def site_h_init(history: History) -> np.ndarray:
    """The sites' initial ingrowths (mm): stored with the run (``h_init``), or, for a history
    written before they were, the case's segments assigned to the stored sites again."""
    a = history.attrs
    if "h_init" in a:
        return np.asarray(a["h_init"], float)
    from hipstab.config.case import structure
    from hipstab.config.resolve import resolve
    from hipstab.feedback.sites import build_sites

    case = structure(json.loads(a["case_json"]), str(history.path))
    return build_sites(resolve(case), np.asarray(a["site_side"]), np.asarray(a["site_s"], float)).h_init


def _end_map(history: History, geometry0):
    """The end-zone map the run's lookups used (``feedback.run.setup``'s), from the case and
    the initial geometry."""
    try:
        zone = json.loads(history.attrs["case_json"]).get("interface", {}).get("end_zone_mm")
    except (KeyError, ValueError, AttributeError):
        zone = None
    if zone is None:
        zone = _attrs.fields(InterfaceSection).end_zone_mm.default
    itf = geometry0.interface
    make = end_zone_map_3d if history.dim == 3 else end_zone_map
    return make(itf.side, itf.s, geometry0.mesh.nodes[itf.pairs.bone], float(zone))


def _metrics_2d(history: History, geometry0, last: int, interface: dict) -> dict[str, Any]:
    """The 2-D metrics after the last accepted move: calcar and lateral-corner resorption
    (mm²), the interface metrics ``interface`` (:func:`metrics.interface_metrics`), humps,
    bone area change by Gruen zone, remeshes."""
    met: dict[str, Any] = {}
    surfs = geometry0.surfaces
    pos = {k: history.surface(k, "position") for k in surfs}
    final = {k: pos[k][last] + history.surface(k, "displacement")[last] for k in surfs}

    def lost(name):
        if name not in surfs:
            return 0.0
        return M.resorbed_area(pos[name][0], final[name], surfs[name].normals)

    met["calcar_resorption_mm2"] = sum(map(lost, geometry0.surfaces_with_role("calcar")), 0.0)
    met["lateral_corner_resorption_mm2"] = sum(map(lost, geometry0.surfaces_with_role("lateral_corner")), 0.0)
    met.update(interface)
    stem_y = geometry0.mesh.nodes[geometry0.mesh.region_nodes("stem"), 1]
    y_tip = float(stem_y.min())
    hump = M.periosteal_humps(geometry0, {k: pos[k][0] for k in surfs}, final)
    met["periosteal_hump_mm"] = hump
    mesh = geometry0.mesh
    bone = mesh.region_mask("bone")
    el = mesh.elements[bone]
    n0 = history.mesh_nodes(0)
    a0 = M.element_areas(n0, el)
    y_top = float(n0[mesh.region_nodes("bone"), 1].max())
    zones = M.gruen_zones(n0[el].mean(axis=1), y_tip, y_top, geometry0.axisymmetric)
    if history.remeshing:  # other elements at the end: both areas clipped to the zones
        n1, el1 = final_bone_mesh(history, geometry0, last)
        z0 = M.gruen_zone_areas(n0, el, y_tip, y_top, geometry0.axisymmetric)
        z1 = M.gruen_zone_areas(n1, el1, y_tip, y_top, geometry0.axisymmetric)
        change = {z: float(z1[z] - z0[z]) for z in range(1, 8)}
    else:
        a1 = M.element_areas(_final_nodes(history, geometry0, last), el)
        change = {z: float(np.sum((a1 - a0)[zones == z])) for z in range(1, 8)}
        z0 = G.zone_sums(a0, zones)
    met["bone_area_change_mm2_by_gruen_zone"] = {str(z): v for z, v in change.items()}
    met["bone_change_pct_by_gruen_zone"] = G.percent_change(z0, change)
    if history.remeshing:
        met["remeshes"] = int(history.remeshed_rows().sum())
    return met


def _metrics_3d(history: History, geometry0, last: int, side, interface: dict) -> dict[str, Any]:
    """The 3-D metrics (:func:`metrics3d.summary_metrics`) after the last accepted move."""
    return metrics3d.summary_metrics(geometry0, history.mesh_nodes(0), _final_nodes(history, geometry0, last),
                                     side, geometry0.interface.pairs.area, interface)


def _load_factors(history: History) -> dict[str, Any]:
    """λ* at the first and last iteration and wherever computed, keyed by iteration; the
    ``time`` of an entry is that of the configuration analysed (before its step)."""
    if "scalars/load_factor" not in history.group:
        return {}
    lam = history.scalar("load_factor")
    t = history.scalar("time")
    t_before = np.concatenate([[0.0], t[:-1]])
    if history.statuses()[-1] == "failure":  # a failed iteration does not advance time
        t_before[-1] = t[-1]
    rows = np.flatnonzero(np.isfinite(lam))
    by = {str(i + 1): {"factor": float(lam[i]), "time": float(t_before[i])} for i in rows}
    first = float(lam[0]) if np.isfinite(lam[0]) else None
    final = float(lam[-1]) if np.isfinite(lam[-1]) else None
    return {"initial": first, "last": final, "by_iteration": by}


def _at_times(history: History, gruen=None) -> dict[str, Any]:
    """Series metrics at the case's ``run.report_times`` (keyed by the time as text); with
    ``gruen`` (:func:`gruen_series`) each reached row also has ``bone_change_pct_by_gruen_zone``,
    and with ``[remodeling] months_per_T`` ``time_months``."""
    case = json.loads(history.attrs["case_json"])
    times = case.get("run", {}).get("report_times", [])
    rows = _rows_at(history, gruen, times, months_per_T(history.attrs))
    return {f"{r['time']:g}": {k: v for k, v in r.items() if k != "time"} for r in rows}


def _at_months(history: History, gruen, months: float) -> dict[str, Any]:
    """The rows of :func:`_at_times` at the case's ``run.report_times_months`` (calendar
    months / months_per_T), keyed by the months as text, each with its ``time`` in T."""
    case = json.loads(history.attrs["case_json"])
    wanted = case.get("run", {}).get("report_times_months", [])
    rows = _rows_at(history, gruen, [m / months for m in wanted], months)
    return {f"{r['time_months']:g}": r for r in rows}


def _rows_at(history: History, gruen, times, months: float | None) -> list[dict[str, Any]]:
    rows = M.at_times(history.scalar("time"), _series(history), times)
    if gruen is not None and rows:
        pct = G.pct_at(gruen[0], gruen[1], [r["time"] for r in rows])
        for r, p in zip(rows, pct):
            if r["reached"]:
                r["bone_change_pct_by_gruen_zone"] = G.as_dict(p)
    if months is not None:
        for r in rows:
            r["time_months"] = r["time"] * months
    return rows


def _series_json(gruen, months: float | None) -> dict[str, Any]:
    """The per-iteration Gruen series of summary.json: ``iteration``, ``time`` (T),
    ``time_months`` (with months_per_T) and zone → per cent (NaN zones left out)."""
    time, pct, it = gruen
    out: dict[str, Any] = {"iteration": it.tolist(), "time": time.tolist()}
    if months is not None:
        out["time_months"] = (time * months).tolist()
    out.update({str(z): pct[:, z - 1].tolist() for z in G.ZONES if np.isfinite(pct[:, z - 1]).all()
                and len(pct)})
    return out


def _series(history: History) -> dict[str, np.ndarray]:
    """The stored series metrics (:data:`metrics.SERIES`; 3-D: ``metrics3d.SERIES_3D``) of a
    history, by name."""
    from hipstab.feedback.metrics3d import SERIES_3D

    names = SERIES_3D if history.dim == 3 else M.SERIES
    return {k: history.scalar(k) for k in names if f"scalars/{k}" in history.group}


def metrics_at(out: str | Path, times) -> list[dict[str, Any]]:
    """Series metrics of the run in directory ``out`` at remodeling ``times`` (any run,
    whatever its ``report_times``): one dict per time, see :func:`metrics.at_times`; each
    reached row also has ``bone_change_pct_by_gruen_zone`` (zone → per cent, as in summary.json's
    ``at_times`` rows: linear in time between the committed rows' values)."""
    case, history = read_run_case(Path(out))
    gruen = gruen_series(history, initial_geometry(case, Path(out)))
    return _rows_at(history, gruen, times, None)


def initial_geometry(case, out: Path):
    """The initial global geometry of the run of ``case`` in ``out`` (built again from the case)."""
    from hipstab.feedback.case_analysis import build_geometry
    from hipstab.config.resolve import resolve

    return build_geometry(resolve(case, str(out)))


class Outcomes:
    """A finished (or killed) run in directory ``out``, loaded once — its history, case and
    initial geometry — for :meth:`at` many remodeling times (what :func:`outcomes_at` does
    for one call)."""

    def __init__(self, out: str | Path):
        self.out = Path(out)
        case, self.history = load_run_case(self.out)
        self.geometry0 = initial_geometry(case, self.out)
        self.gruen = gruen_series(self.history, self.geometry0)
        h = self.history
        self.series = _series(h)
        self.t = h.scalar("time")
        names = list(self.geometry0.surfaces)
        self.pos0 = {k: h.surface(k, "position")[0] for k in names}
        self.ends = {k: h.surface(k, "position") + h.surface(k, "displacement") for k in names}
        self.side = np.asarray(h.attrs["site_side"])
        self.f_eff, self.detached = h.site("f_eff"), h.site("detached")

    def _step(self, time: float) -> tuple[int, float]:
        """(row i whose step spans ``time``, weight of its end): the last row beyond the stop."""
        t = self.t
        i = min(int(np.searchsorted(t, time, side="left")), len(t) - 1)
        t0 = t[i - 1] if i else 0.0
        return i, (min(1.0, (time - t0) / (t[i] - t0)) if t[i] > t0 else 1.0)

    def surfaces_at(self, time: float) -> dict[str, np.ndarray]:
        """Each surface's node positions (mm) at remodeling ``time``, linear in time between
        committed rows (from the initial positions before the first; the stop's beyond it)."""
        i, w = self._step(time)
        return {k: (1.0 - w) * (e[i - 1] if i else self.pos0[k]) + w * e[i] for k, e in self.ends.items()}

    def at(self, times) -> list[dict[str, Any]]:
        """The rows of :func:`outcomes_at` at remodeling ``times``."""
        rows = _rows_at(self.history, self.gruen, times, None)
        side, area = self.side, self.geometry0.interface.pairs.area
        for row in rows:
            if not row.get("reached"):
                continue
            i, _ = self._step(row["time"])
            humps = M.periosteal_humps
            if self.history.dim == 3:
                from hipstab.feedback.metrics3d import periosteal_humps_3d as humps
            row["periosteal_hump_mm"] = humps(self.geometry0, self.pos0, self.surfaces_at(row["time"]))
            f, attached = self.f_eff[i], self.detached[i] == 0
            row["f_eff_mean"], row["sites_detached"] = {}, {}
            for sd in dict.fromkeys(side.tolist()):
                on = (side == sd) & attached & np.isfinite(f)
                row["f_eff_mean"][sd] = float(np.sum(f[on] * area[on]) / np.sum(area[on])) if on.any() else 0.0
                row["sites_detached"][sd] = int(np.sum((side == sd) & ~attached))
        return rows


def outcomes_at(out: str | Path, times) -> list[dict[str, Any]]:
    """:func:`metrics_at` (per-cent bone change per Gruen zone included) plus, at each remodeling time reached, the periosteal humps
    (``periosteal_hump_mm``: side → mm, the surfaces interpolated linearly in time between
    committed rows like the series), the developed friction (``f_eff_mean``: side → the
    area-weighted mean f_eff of the attached sites) and ``sites_detached`` (side → count),
    both from the iteration whose step spans t. Many calls on one run: :class:`Outcomes`."""
    return Outcomes(out).at(times)


def write_outputs(out: Path, history: History, geometry0, *, status: str, reason: str,
                  timings: dict[str, float], draw: bool = True) -> dict[str, Any]:
    """Write the PNG plots (unless ``draw`` is false), then summary.json (atomically, last:
    it marks a finished run); returns the summary.

    ``geometry0`` is the run's initial geometry (surfaces, regions, initial normals).
    ``timings`` of a run just finished (``plots`` 0, :mod:`hipstab.feedback.timings`) get the
    seconds of this call as ``plots``, added to the total; others (a re-draw) are kept.
    """
    t0 = time.perf_counter()
    summary = compute_summary(history, geometry0, status, reason, timings)
    if draw:  # (matplotlib itself is imported by the first figure drawn)
        draw_all(out, history, geometry0)
    if "total" in timings and timings.get("plots") == 0.0:
        plots = time.perf_counter() - t0
        summary["timings"]["plots"] += plots
        summary["timings"]["total"] += plots
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2))
    tmp.replace(out / "summary.json")
    return summary
