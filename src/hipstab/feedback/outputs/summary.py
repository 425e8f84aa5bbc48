"""summary.json and the plots of a run, re-drawn from the history alone (SPEC §8)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import attrs as _attrs
import numpy as np

from hipstab.config.case import InterfaceSection
from hipstab.feedback import metrics as M
from hipstab.feedback.ends import end_zone_map, end_zone_map_3d
from hipstab.config.units import time_unit_note

from hipstab.feedback.clamping import clamped_detail
from hipstab.feedback.history import History
from hipstab.feedback.iteration import surface_points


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
    met: dict[str, Any] = {}
    if n:
        last = n - 1
        # interface sites resorbed at the end: coated below h_min, or detached
        resorbed = (((group >= 0) & (history.site("h")[last] < h_min))
                    | history.site("detached")[last].astype(bool))
        if history.dim == 3:
            met.update(_metrics_3d(history, geometry0, last, side, resorbed))
        else:
            met.update(_metrics_2d(history, geometry0, last, side, s, resorbed,
                                   a.get("slide_ends", False)))
        area = geometry0.interface.pairs.area
        smax = history.site("s_max")
        cap = [float(np.nansum(smax[i] * area)) for i in (0, last)]
        met["interface_shear_capacity_N"] = {"initial": cap[0], "last": cap[1]}
        met["load_capacity_N"] = dict(met["interface_shear_capacity_N"])  # old name (SPEC §8)
        met["load_capacity_factor"] = _load_factors(history)
        met["at_times"] = _at_times(history)
        met["clamped_lookups"] = int(np.nansum(history.scalar("clamped")))
    out["metrics"] = met
    out["clamped_lookups"] = met.get("clamped_lookups", 0)
    out["clamped_lookups_detail"] = clamped_detail(history, end_map=_end_map(history, geometry0))
    out["time_unit"] = time_unit_note(_rate_K(a))
    out["databases"] = list(a.get("databases", []))
    out["timings"] = {k: float(v) for k, v in timings.items()}
    return out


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


def _metrics_2d(history: History, geometry0, last: int, side, s, resorbed,
                slide_ends: bool) -> dict[str, Any]:
    """The 2-D metrics after the last accepted move: calcar and lateral-corner resorption
    (mm²), resorbed interface length, humps, bone area change by Gruen zone, remeshes."""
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
    x, y = history.site("x")[last], history.site("y")[last]
    xy0 = (history.site("x")[0], history.site("y")[0]) if slide_ends else (None, None)
    lengths = M.interface_length(side, s, x, y, resorbed, *xy0)
    if geometry0.axisymmetric:  # one interface: report it for both sides
        one = sum(lengths.values())
        lengths = {"medial": one, "lateral": one}
    met["interface_resorbed_length_mm"] = lengths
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
    met["bone_area_change_mm2_by_gruen_zone"] = {str(z): v for z, v in change.items()}
    if history.remeshing:
        met["remeshes"] = int(history.remeshed_rows().sum())
    return met


def _metrics_3d(history: History, geometry0, last: int, side, resorbed) -> dict[str, Any]:
    """The 3-D metrics (:func:`metrics3d.summary_metrics`) after the last accepted move."""
    from hipstab.feedback import metrics3d

    return metrics3d.summary_metrics(geometry0, history.mesh_nodes(0), _final_nodes(history, geometry0, last),
                                     side, geometry0.interface.pairs.area, resorbed)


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


def _at_times(history: History) -> dict[str, Any]:
    """Series metrics at the case's ``run.report_times`` (keyed by the time as text)."""
    case = json.loads(history.attrs["case_json"])
    times = case.get("run", {}).get("report_times", [])
    rows = M.at_times(history.scalar("time"), _series(history), times)
    return {f"{r['time']:g}": {k: v for k, v in r.items() if k != "time"} for r in rows}


def _series(history: History) -> dict[str, np.ndarray]:
    """The stored series metrics (:data:`metrics.SERIES`; 3-D: ``metrics3d.SERIES_3D``) of a
    history, by name."""
    from hipstab.feedback.metrics3d import SERIES_3D

    names = SERIES_3D if history.dim == 3 else M.SERIES
    return {k: history.scalar(k) for k in names if f"scalars/{k}" in history.group}


def metrics_at(out: str | Path, times) -> list[dict[str, Any]]:
    """Series metrics of the run in directory ``out`` at remodeling ``times`` (any run,
    whatever its ``report_times``): one dict per time, see :func:`metrics.at_times`."""
    history = History.open(Path(out) / "history.zarr")
    return M.at_times(history.scalar("time"), _series(history), times)


class Outcomes:
    """A finished (or killed) run in directory ``out``, loaded once — its history, case and
    initial geometry — for :meth:`at` many remodeling times (what :func:`outcomes_at` does
    for one call)."""

    def __init__(self, out: str | Path):
        from hipstab.feedback.case_analysis import build_geometry
        from hipstab.config.resolve import resolve

        from hipstab.feedback.run import load_run_case

        self.out = Path(out)
        case, self.history = load_run_case(self.out)
        self.geometry0 = build_geometry(resolve(case, str(self.out)))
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
        rows = M.at_times(self.t, self.series, times)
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
    """:func:`metrics_at` plus, at each remodeling time reached, the periosteal humps
    (``periosteal_hump_mm``: side → mm, the surfaces interpolated linearly in time between
    committed rows like the series), the developed friction (``f_eff_mean``: side → the
    area-weighted mean f_eff of the attached sites) and ``sites_detached`` (side → count),
    both from the iteration whose step spans t. Many calls on one run: :class:`Outcomes`."""
    return Outcomes(out).at(times)


def _final_nodes(history: History, geometry0, last: int) -> np.ndarray:
    """Mesh nodes after the last accepted move (the last row's nodes + its surface moves).

    A remeshing run's last mesh has other nodes: there, the initial mesh's nodes with every
    surface node at its final place (the outline is right; interior nodes are not moved).
    """
    moved = history.statuses()[last] == "running"
    if history.remeshing:
        nodes = history.mesh_nodes(0).copy()
        for name, surf in geometry0.surfaces.items():
            nodes[surf.nodes] = history.surface(name, "position")[last]
            if moved:
                nodes[surf.nodes] += history.surface(name, "displacement")[last]
        return nodes
    nodes = history.mesh_nodes(last).copy()
    if moved:
        # a node two surfaces share (a joint) is set, not moved twice: by the last surface
        # that has it, as the models' move_surfaces does
        base = nodes.copy()
        for name, surf in geometry0.surfaces.items():
            at = surface_points(surf)
            nodes[at] = base[at] + history.surface(name, "displacement")[last]
    return nodes


def final_bone_mesh(history: History, geometry0, last: int) -> tuple[np.ndarray, np.ndarray]:
    """(nodes, bone elements) of a remeshing run after its last accepted move: the mesh of
    the last row with its surface nodes moved by that row's surface moves (its interior
    nodes are not moved: less than one step's smoothing of max_step_free_mm)."""
    nodes, elements, region = history.mesh(last)
    nodes = nodes.copy()
    names = list(history.attrs.get("region_names", ["bone"]))
    el = elements[region == names.index("bone")]
    if history.statuses()[last] == "running":
        at = {tuple(p): i for i, p in enumerate(nodes.tolist())}
        for name in geometry0.surfaces:
            pos = history.surface(name, "position")[last]
            d = history.surface(name, "displacement")[last]
            idx = [at.get(tuple(p)) for p in pos.tolist()]
            if any(i is None for i in idx):
                raise ValueError(f"surface {name}: positions of the last row not in its mesh")
            nodes[np.asarray(idx)] = pos + d  # a node two surfaces share: the last one's move
    return nodes, el


def write_outputs(out: Path, history: History, geometry0, *, status: str, reason: str,
                  timings: dict[str, float]) -> dict[str, Any]:
    """Write the PNG plots, then summary.json (atomically, last: it marks a finished run);
    returns the summary.

    ``geometry0`` is the run's initial geometry (surfaces, regions, initial normals).
    ``timings`` of a run just finished (``plots`` 0, :mod:`hipstab.feedback.timings`) get the
    seconds of this call as ``plots``, added to the total; others (a re-draw) are kept.
    """
    from .plots import draw_all

    t0 = time.perf_counter()
    summary = compute_summary(history, geometry0, status, reason, timings)
    draw_all(out, history, geometry0)
    if "total" in timings and timings.get("plots") == 0.0:
        plots = time.perf_counter() - t0
        summary["timings"]["plots"] += plots
        summary["timings"]["total"] += plots
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2))
    tmp.replace(out / "summary.json")
    return summary
