"""The metrics of summary.json (docs/spec.md §8), computed from the history alone.

Definitions (plane coordinates x, y; axisymmetric r, z read as x, y):

Surfaces are found by the role the global model gives them
(:data:`hipstab.globalmodel.protocol.SURFACE_ROLES`), never by name.

- ``calcar_resorption_mm2``: bone area lost on the proximal medial bone top — the
  surfaces of role ``calcar`` — as Σ max(0, −d·n)·ds over their nodes, d the node's total
  displacement since the start, n the outward normal, ds its tributary length.
- ``lateral_corner_resorption_mm2``: the same on the surfaces of role ``lateral_corner``
  (0 if the model has none).
- ``interface_resorption_area_mm2``: per side, the dissertation's interface resorption
  (§7.2 b, d; Fig. 14b): the ingrowth lost, ∫ max(0, h_init − h) ds over the coated sites
  (mm of ingrowth × mm of interface), ds a site's tributary length along its side.
- ``interface_resorbed_length_mm``: per side, the coated interface length whose ingrowth has
  fallen below its initial value (h < h_init − :data:`RESORBED_TOL_MM`); with
  ``[remodeling] interface_ends = "slide"`` plus the length the side has shortened by (the
  bone front slid along the stem).
- ``interface_detached_length_mm``: per side, the interface length whose sites have lost
  their interlock (h < h_min) or detached (``[interface] detachment = "gap"``), plus the
  slid-off length as above (before 2026-12-25 this was called ``interface_resorbed_length_mm``).
- ``periosteal_hump_mm``: per side (the surface's ``side``; "both" counts for medial and
  lateral), the largest outward movement d·n of a surface of role ``periosteal`` among the
  nodes within ``TIP_WINDOW_MM`` of the stem tip level (axisymmetric: one value, reported
  for both sides).
- ``bone_area_change_mm2_by_gruen_zone``: change of bone element area per Gruen zone:
  lateral (x > 0) 1–3 and medial (x < 0) 7–5 from proximal to distal, in thirds of the
  embedded stem length; zone 4 below the stem tip. Axisymmetric: zones 1–4 (r > 0).
  Without remeshing each element counts in the zone of its initial centre; a remeshed run
  has other elements at the end, so there the initial and final bone areas are both
  measured by clipping the elements to the zones (:func:`gruen_zone_areas`).
- ``interface_shear_capacity_N``: Σ S_max·A over interface sites (A the tributary contact
  area), at the first and the last iteration: the rest-state shear capacities added up as
  if all sites reached them at once and in one direction. ``load_capacity_N`` is the same
  number under its old name (docs/spec.md §8 keeps the key); it is *not* the load the stem carries.
- ``load_capacity_factor``: the largest multiple λ* of the case's peak load at which the
  two-state analysis still finds equilibrium (:mod:`hipstab.globalmodel.capacity`),
  for the configuration analysed in the first and the last iteration and every
  ``run.capacity_every`` iterations; λ* < 1 means the stem fails under its own load.
- ``at_times``: the series metrics (:data:`SERIES`) at the remodeling times
  ``run.report_times``, linearly interpolated between committed iterations.

Every iteration also stores the series metrics of :data:`SERIES` in the history
(``scalars/<name>``), computed by :func:`iteration_metrics` after that iteration's move,
so runs can be compared at equal remodeling time rather than equal iteration count.
"""

from __future__ import annotations

import numpy as np

TIP_WINDOW_MM = 20.0
SERIES = ("calcar_resorption_mm2", "lateral_corner_resorption_mm2", "interface_resorbed_medial_mm",
          "interface_resorbed_lateral_mm", "interface_shear_capacity_N",
          "interface_resorption_area_medial_mm2", "interface_resorption_area_lateral_mm2",
          "interface_detached_medial_mm", "interface_detached_lateral_mm")
"""Metrics stored per committed iteration (history ``scalars/<name>``)."""
RESORBED_TOL_MM = 1e-6
"""A site counts as resorbed once its ingrowth is this far below its initial value (mm):
round-off of a site at rest is not resorption."""


def _ds(xy: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    out = np.zeros(len(xy))
    out[:-1] += seg / 2
    out[1:] += seg / 2
    return out


def resorbed_area(position0, position1, normals) -> float:
    """Area (mm², per mm of depth) swept inward by a surface chain moving from ``position0``
    to ``position1`` (nodes in chain order; ``normals`` outward, at ``position0``)."""
    return surface_change(position0, position1, normals)[0]


def surface_change(position0, position1, normals) -> tuple[float, float]:
    """(resorbed, deposited) areas (mm²) of a surface chain: the inward and the outward
    normal moves of its nodes, each weighted by its share of the chain's length."""
    if position0 is None or len(position0) < 2:
        return 0.0, 0.0
    d = np.einsum("ij,ij->i", position1 - position0, normals)
    ds = _ds(position0)
    return float(np.sum(np.maximum(-d, 0.0) * ds)), float(np.sum(np.maximum(d, 0.0) * ds))


def interface_integral(side, s, x, y, values) -> dict[str, float]:
    """Per side, Σ values·ds over the sites (mm × the unit of ``values``), ds each site's
    tributary length along its side at positions ``x``, ``y`` (sites ordered by ``s``)."""
    out = {}
    values = np.asarray(values, float)
    for name in ("medial", "lateral"):
        sel = np.flatnonzero(side == name)
        if sel.size == 0:
            continue
        order = sel[np.argsort(s[sel])]
        out[name] = float(np.sum(_ds(np.column_stack([x[order], y[order]])) * values[order]))
    return out


def interface_length(side, s, x, y, mask, x0=None, y0=None) -> dict[str, float]:
    """Per side, the interface length (mm) of the ``mask`` sites at positions ``x``, ``y``;
    with the initial positions ``x0``, ``y0`` (interface ends that slide), plus the length
    by which the side has shortened since (the stem surface the bone front slid off)."""
    out = interface_integral(side, s, x, y, np.asarray(mask, float))
    if x0 is not None:
        now = interface_integral(side, s, x, y, np.ones(len(side)))
        then = interface_integral(side, s, x0, y0, np.ones(len(side)))
        out = {k: v + max(0.0, then[k] - now[k]) for k, v in out.items()}
    return out


def lost_ingrowth(group, h, h_init) -> np.ndarray:
    """Ingrowth lost per site (mm): max(0, h_init − h) on coated sites (group ≥ 0), 0 on
    smooth ones."""
    coated = np.asarray(group) >= 0
    return np.where(coated, np.maximum(0.0, np.asarray(h_init, float) - np.asarray(h, float)), 0.0)


def resorbed_mask(group, h, h_init) -> np.ndarray:
    """Coated sites whose ingrowth has fallen below its initial value (the dissertation's
    resorption, :data:`RESORBED_TOL_MM`)."""
    return lost_ingrowth(group, h, h_init) > RESORBED_TOL_MM


def both_sides(values: dict[str, float], axisymmetric: bool) -> dict[str, float]:
    """Per-side values; an axisymmetric model's one interface is reported for both sides."""
    if not axisymmetric:
        return values
    one = sum(values.values())
    return {"medial": one, "lateral": one}


def interface_metrics(side, s, x, y, group, h, h_init, h_min, detached, axisymmetric: bool,
                      x0=None, y0=None) -> dict[str, dict[str, float]]:
    """The per-side interface metrics of one configuration (module docstring):
    ``interface_resorption_area_mm2``, ``interface_resorbed_length_mm`` and
    ``interface_detached_length_mm``; ``x0``, ``y0`` the initial positions when ends slide."""
    side, s = np.asarray(side), np.asarray(s)
    lost = lost_ingrowth(group, h, h_init)
    return {
        "interface_resorption_area_mm2": both_sides(interface_integral(side, s, x, y, lost), axisymmetric),
        "interface_resorbed_length_mm": both_sides(
            interface_length(side, s, x, y, lost > RESORBED_TOL_MM, x0, y0), axisymmetric),
        "interface_detached_length_mm": both_sides(
            interface_length(side, s, x, y, detached_mask(group, h, h_min, detached), x0, y0),
            axisymmetric),
    }


def element_areas(nodes: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Shoelace area of each quad8 outline (corner and mid nodes in boundary order)."""
    ring = elements[:, [0, 4, 1, 5, 2, 6, 3, 7]]
    x, y = nodes[ring, 0], nodes[ring, 1]
    return 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))


def gruen_zones(centroids: np.ndarray, y_tip: float, y_top: float, axisym: bool) -> np.ndarray:
    third = (y_top - y_tip) / 3.0
    band = np.clip(((y_top - centroids[:, 1]) // third).astype(int), 0, 2)  # 0 proximal
    lateral = centroids[:, 0] > 0 if not axisym else np.ones(len(centroids), bool)
    zone = np.where(lateral, 1 + band, 7 - band)
    return np.where(centroids[:, 1] < y_tip, 4, zone)


def _clip(poly: np.ndarray, axis: int, value: float, keep_above: bool) -> np.ndarray:
    """The part of a polygon on one side of the line x[axis] = value (Sutherland–Hodgman)."""
    if len(poly) == 0:
        return poly
    side = (poly[:, axis] >= value) if keep_above else (poly[:, axis] <= value)
    out = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        sp, sq = side[i], side[(i + 1) % len(poly)]
        if sp:
            out.append(p)
        if sp != sq:
            t = (value - p[axis]) / (q[axis] - p[axis])
            out.append(p + t * (q - p))
    return np.array(out) if out else np.zeros((0, 2))


def _shoelace(poly: np.ndarray) -> float:
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def gruen_zone_areas(nodes: np.ndarray, elements: np.ndarray, y_tip: float, y_top: float,
                     axisym: bool) -> dict[int, float]:
    """Bone area (mm²) in each Gruen zone, the elements' 8-node outlines clipped to the
    zones (the zones of :func:`gruen_zones`: thirds of [y_tip, y_top], everything above
    y_top in the proximal third, zone 4 below y_tip; x < 0 medial)."""
    third = (y_top - y_tip) / 3.0
    bands = [(y_top - third, np.inf), (y_tip + third, y_top - third), (y_tip, y_tip + third)]
    out = {z: 0.0 for z in range(1, 8)}
    ring = elements[:, [0, 4, 1, 5, 2, 6, 3, 7]]
    for poly in nodes[ring]:
        for k, (lo, hi) in enumerate(bands):
            part = _clip(poly, 1, lo, True)
            if np.isfinite(hi):
                part = _clip(part, 1, hi, False)
            if axisym:
                out[1 + k] += _shoelace(part)
            else:
                out[1 + k] += _shoelace(_clip(part, 0, 0.0, True))
                out[7 - k] += _shoelace(_clip(part, 0, 0.0, False))
        out[4] += _shoelace(_clip(poly, 1, y_tip, False))
    return out


def detached_mask(group, h, h_min, detached) -> np.ndarray:
    """Sites without interlock: coated with h < h_min, or detached."""
    return ((np.asarray(group) >= 0) & (np.asarray(h) < np.asarray(h_min))) | np.asarray(detached, bool)


def iteration_metrics(geometry0, nodes0: np.ndarray, surfaces_now, sites: dict,
                      group, h_min, side, s, h_init, slide_ends: bool = False) -> dict[str, float]:
    """The :data:`SERIES` metrics of one iteration.

    ``nodes0`` are the initial mesh node positions (mm), ``surfaces_now`` maps each surface
    name to its node positions (k, 2) after the iteration's accepted move (a surface keeps
    its node count when the bone is remeshed, so node i of a surface is compared with its
    initial node i); ``sites`` the iteration's site fields (``h``, ``detached``, ``s_max``
    in MPa, ``x``, ``y``); ``h_init`` (m,) the sites' initial ingrowths (mm).
    """
    def lost(role):  # by the role the global model gives its surfaces (core names none)
        return float(sum(resorbed_area(nodes0[sf.nodes], surfaces_now[name], sf.normals)
                         for name, sf in geometry0.surfaces_with_role(role).items()))

    xy0 = nodes0[geometry0.interface.pairs.bone].T if slide_ends else (None, None)
    itf = interface_metrics(side, s, sites["x"], sites["y"], group, sites["h"], h_init, h_min,
                            sites["detached"], geometry0.axisymmetric, *xy0)
    cap = float(np.nansum(np.asarray(sites["s_max"], float) * geometry0.interface.pairs.area))
    out = {"calcar_resorption_mm2": lost("calcar"), "lateral_corner_resorption_mm2": lost("lateral_corner"),
           "interface_shear_capacity_N": cap}
    for sd in ("medial", "lateral"):
        out[f"interface_resorbed_{sd}_mm"] = itf["interface_resorbed_length_mm"].get(sd, 0.0)
        out[f"interface_detached_{sd}_mm"] = itf["interface_detached_length_mm"].get(sd, 0.0)
        out[f"interface_resorption_area_{sd}_mm2"] = itf["interface_resorption_area_mm2"].get(sd, 0.0)
    return out


def periosteal_humps(geometry0, position0: dict, final: dict) -> dict[str, float]:
    """Largest outward move (mm, ≥ 0) of each side's periosteal surface within
    :data:`TIP_WINDOW_MM` of the stem tip's height, from the initial positions ``position0``
    to ``final`` (surface name → (k, 2) node positions, mm)."""
    stem_y = geometry0.mesh.nodes[geometry0.mesh.region_nodes("stem"), 1]
    y_tip = float(stem_y.min())
    hump = {}
    for name, surf in geometry0.surfaces_with_role("periosteal").items():
        d = np.einsum("ij,ij->i", final[name] - position0[name], surf.normals)
        near = np.abs(position0[name][:, 1] - y_tip) <= TIP_WINDOW_MM
        value = max(float(np.max(np.where(near, d, -np.inf), initial=0.0)), 0.0)
        for sd in (("medial", "lateral") if surf.side == "both" else (surf.side,)):
            hump[sd] = value
    return hump


def at_times(times, series: dict[str, np.ndarray], report_times) -> list[dict]:
    """Series metrics at ``report_times``, linear in time between committed rows.

    ``times`` (n,) are the rows' remodeling times, ``series`` maps names to (n,) values.
    The resorption areas start from 0 at t = 0; other metrics hold their first row's value
    before it. A time beyond the last row is reported with ``reached`` false and no values.
    """
    times = np.asarray(times, float)
    out = []
    for t in sorted(float(x) for x in report_times):
        if times.size == 0 or t > times[-1]:
            out.append({"time": t, "reached": False})
            continue
        row: dict = {"time": t, "reached": True,
                     "iteration": int(np.searchsorted(times, t, side="left")) + 1}
        for name, vals in series.items():
            vals = np.asarray(vals, float)
            if name.endswith(("_mm2", "_mm3")) and "resorption" in name:
                row[name] = float(np.interp(t, np.concatenate([[0.0], times]), np.concatenate([[0.0], vals])))
            else:
                row[name] = float(np.interp(t, times, vals))
        out.append(row)
    return out
