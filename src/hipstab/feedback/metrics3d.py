"""The 3-D metrics of a run (summary.json and the per-iteration series), from positions alone.

Definitions (x medial − → lateral +, y posterior − → anterior +, z distal → proximal):

- Resorbed (deposited) volume of a surface, mm³: with m_p = d_p · n_p the normal move of
  surface point p (d its displacement since the start, n its initial outward normal) and
  A_p = ∫ N_p dA its consistent area weight (:func:`~hipstab.globalmodel.surface3d.point_areas`)
  on the initial (A⁰) and on the current surface (A¹), V = Σ max(0, −m_p) · ½ (A⁰_p + A¹_p)
  (deposited: max(0, m_p)). The trapezoid of the two areas makes it exact for a uniform normal
  move of a cylinder or a plane (tested), second-order in the move otherwise.
- ``calcar_resorption_mm3`` / ``lateral_corner_resorption_mm3``: the resorbed volumes of the
  surfaces of role ``calcar`` / ``lateral_corner``.
- ``interface_resorbed_<side>_mm2``: per quadrant, Σ contact area of the coated sites whose
  ingrowth has fallen below its initial value (the 2-D ``interface_resorbed_length_mm``).
- ``interface_resorption_volume_<side>_mm3``: per quadrant, the ingrowth lost,
  Σ max(0, h_init − h)·A (the 2-D ``interface_resorption_area_mm2``).
- ``interface_detached_<side>_mm2``: per quadrant, Σ contact area of the sites without
  interlock (h < h_min) or detached.
- ``bone_volume_change_mm3_by_gruen_zone``: change of tet10 element volume (exact Gauss
  integration of det J) per Gruen zone of the element's initial centroid: lateral (x > 0) 1–3,
  medial (x < 0) 7–5 from proximal to distal in thirds of the bone's height above the stem
  tip, zone 4 below the tip; ``bone_change_pct_by_gruen_zone`` is that change in per cent
  of the zone's initial bone volume (:mod:`hipstab.feedback.gruen`).
- ``periosteal_hump_mm``: per quadrant of a point's angle about the z axis, the largest
  outward move m_p of a ``periosteal`` surface point within ``metrics.TIP_WINDOW_MM`` of the
  stem tip's height.
"""

from __future__ import annotations

import attrs
import numpy as np

from hipstab.engines.fem.quality3d import shape_derivatives
from hipstab.globalmodel.surface3d import point_areas

from .gruen import percent_change, zone_sums
from .metrics import TIP_WINDOW_MM, detached_mask, lost_ingrowth, resorbed_mask

QUADRANTS = ("medial", "lateral", "anterior", "posterior")
SERIES_3D = ("calcar_resorption_mm3", "lateral_corner_resorption_mm3",
             "interface_resorbed_medial_mm2", "interface_resorbed_lateral_mm2",
             "interface_resorbed_anterior_mm2", "interface_resorbed_posterior_mm2",
             "interface_shear_capacity_N") + tuple(
    f"interface_{kind}_{q}_{unit}" for kind, unit in (("resorption_volume", "mm3"), ("detached", "mm2"))
    for q in ("medial", "lateral", "anterior", "posterior"))
"""Metrics stored per committed iteration of a 3-D run (history ``scalars/<name>``)."""


def _gauss_tet():
    """Points (Q, 3) and weights (Q,) of a degree-3 rule on the reference tetrahedron (volume 1/6)."""
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTet

    X, W = get_quadrature(RefTet, 3)
    return X.T, W


def element_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Volume (E,) mm³ of tet10 elements (scikit-fem node order): ∫ det J over the reference
    tetrahedron, exact (det J of a P2 map is cubic)."""
    X, W = _gauss_tet()
    dN = shape_derivatives(X)                                    # (Q, 10, 3)
    J = np.einsum("eai,qak->eqik", np.asarray(points, float)[tets], dN)
    return np.linalg.det(J) @ W


def surface_volumes(solid0, surface, position1: np.ndarray, points1: np.ndarray | None = None) -> tuple[float, float]:
    """(resorbed, deposited) volume (mm³) of ``surface`` (``Surface3D`` of ``solid0``, its
    initial normals) moved to ``position1`` (k, 3): the module's trapezoid rule. ``points1``:
    all mesh points of the current mesh (default: ``solid0``'s with the surface at
    ``position1``), for the current area weights."""
    p0 = solid0.points[surface.points]
    m = np.einsum("ij,ij->i", np.asarray(position1, float) - p0, surface.normals)
    if points1 is None:
        points1 = solid0.points.copy()
        points1[surface.points] = position1
    a0 = point_areas(solid0, surface)
    a1 = point_areas(attrs.evolve(solid0, points=points1), surface)
    w = 0.5 * (a0 + a1)
    return float(np.sum(np.maximum(-m, 0.0) * w)), float(np.sum(np.maximum(m, 0.0) * w))


def interface_areas(side, area, mask) -> dict[str, float]:
    """Per quadrant, the contact area (mm²) of the ``mask`` sites."""
    side, area, mask = np.asarray(side), np.asarray(area, float), np.asarray(mask, bool)
    return {q: float(area[(side == q) & mask].sum()) for q in QUADRANTS}


def interface_metrics_3d(side, area, group, h, h_init, h_min, detached) -> dict[str, dict[str, float]]:
    """Per quadrant: ``interface_resorbed_area_mm2``, ``interface_resorption_volume_mm3`` and
    ``interface_detached_area_mm2`` (module docstring) of one configuration."""
    lost = lost_ingrowth(group, h, h_init)
    side, area = np.asarray(side), np.asarray(area, float)
    return {"interface_resorbed_area_mm2": interface_areas(side, area, resorbed_mask(group, h, h_init)),
            "interface_resorption_volume_mm3": {q: float((lost * area)[side == q].sum()) for q in QUADRANTS},
            "interface_detached_area_mm2": interface_areas(side, area, detached_mask(group, h, h_min, detached))}


def iteration_metrics_3d(geometry0, points_now: np.ndarray, sites: dict, group, h_min,
                         side, h_init) -> dict[str, float]:
    """The :data:`SERIES_3D` metrics of one iteration: ``points_now`` (P, 3) are the mesh points
    after its accepted move; ``sites`` its site fields (``h``, ``detached``, ``s_max``);
    ``h_init`` the sites' initial ingrowths (mm)."""
    solid0 = geometry0.mesh

    def lost(role):
        return float(sum(surface_volumes(solid0, sf, points_now[sf.points], points_now)[0]
                         for sf in geometry0.surfaces_with_role(role).values()))

    area = geometry0.interface.pairs.area
    itf = interface_metrics_3d(side, area, group, sites["h"], h_init, h_min, sites["detached"])
    out = {"calcar_resorption_mm3": lost("calcar"), "lateral_corner_resorption_mm3": lost("lateral_corner")}
    for q in QUADRANTS:
        out[f"interface_resorbed_{q}_mm2"] = itf["interface_resorbed_area_mm2"][q]
        out[f"interface_resorption_volume_{q}_mm3"] = itf["interface_resorption_volume_mm3"][q]
        out[f"interface_detached_{q}_mm2"] = itf["interface_detached_area_mm2"][q]
    out["interface_shear_capacity_N"] = float(np.nansum(np.asarray(sites["s_max"], float) * area))
    return out


def quadrant(xy: np.ndarray) -> np.ndarray:
    """The quadrant name of each point (…, ≥ 2) by its angle about the z axis (lateral |φ| < 45°)."""
    phi = np.degrees(np.arctan2(xy[..., 1], xy[..., 0]))
    return np.where(np.abs(phi) < 45, "lateral", np.where(np.abs(phi) > 135, "medial",
                                                         np.where(phi > 0, "anterior", "posterior")))


def gruen_zones_3d(centroids: np.ndarray, z_tip: float, z_top: float) -> np.ndarray:
    """Gruen zone (1–7) of each centroid (E, 3): thirds of [z_tip, z_top], x > 0 lateral."""
    third = (z_top - z_tip) / 3.0
    band = np.clip(((z_top - centroids[:, 2]) // third).astype(int), 0, 2)
    zone = np.where(centroids[:, 0] > 0, 1 + band, 7 - band)
    return np.where(centroids[:, 2] < z_tip, 4, zone)


def periosteal_humps_3d(geometry0, position0: dict, final: dict) -> dict[str, float]:
    """Per quadrant, the largest outward move (mm, ≥ 0) of a ``periosteal`` surface point
    within ``TIP_WINDOW_MM`` of the stem tip's height, from ``position0`` to ``final``
    (surface name → (k, 3) positions); the 3-D ``metrics.periosteal_humps``."""
    z_tip = float(geometry0.mesh.points[geometry0.mesh.region_nodes("stem"), 2].min())
    hump = {q: 0.0 for q in QUADRANTS}
    for name, sf in geometry0.surfaces_with_role("periosteal").items():
        p0 = np.asarray(position0[name])
        m = np.einsum("ij,ij->i", np.asarray(final[name]) - p0, sf.normals)
        near = np.abs(p0[:, 2] - z_tip) <= TIP_WINDOW_MM
        quad = quadrant(p0)
        for q in QUADRANTS:
            hump[q] = max(hump[q], float(np.max(m[near & (quad == q)], initial=0.0)))
    return hump


def summary_metrics(geometry0, points0: np.ndarray, points1: np.ndarray, side, area, interface) -> dict:
    """The 3-D metrics of summary.json between the initial mesh points ``points0`` and the
    final ones ``points1`` (P, 3); ``interface`` the :func:`interface_metrics_3d` at the end."""
    solid0 = geometry0.mesh
    if not np.array_equal(points0, solid0.points):
        solid0 = attrs.evolve(solid0, points=points0)
    vol = {name: surface_volumes(solid0, sf, points1[sf.points], points1)
           for name, sf in geometry0.surfaces.items()}
    met: dict = {}
    for role in ("calcar", "lateral_corner"):
        met[f"{role}_resorption_mm3"] = float(sum(vol[k][0] for k in geometry0.surfaces_with_role(role)))
    met["resorbed_volume_mm3"] = {k: v[0] for k, v in vol.items()}
    met["deposited_volume_mm3"] = {k: v[1] for k, v in vol.items()}
    met.update(interface)
    surfs = geometry0.surfaces
    met["periosteal_hump_mm"] = periosteal_humps_3d(geometry0, {k: points0[s.points] for k, s in surfs.items()},
                                                    {k: points1[s.points] for k, s in surfs.items()})
    ref = gruen_reference_3d(geometry0, points0)
    change = gruen_volume_change(ref, points1)
    met["bone_volume_change_mm3_by_gruen_zone"] = {str(z): v for z, v in change.items()}
    met["bone_change_pct_by_gruen_zone"] = percent_change(ref[2], change)
    return met


def gruen_reference_3d(geometry0, points0: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[int, float], np.ndarray]:
    """(bone tets, their Gruen zones, initial bone volume (mm³) per zone, initial element
    volumes) of the mesh at ``points0`` (P, 3): zones by initial centroid, thirds of
    [stem tip, bone top]."""
    solid0 = geometry0.mesh
    z_tip = float(points0[solid0.region_nodes("stem"), 2].min())
    tets = solid0.tets[solid0.region_mask("bone")]
    z_top = float(points0[solid0.region_nodes("bone"), 2].max())
    zones = gruen_zones_3d(points0[tets[:, :4]].mean(axis=1), z_tip, z_top)
    v0 = element_volumes(points0, tets)
    return tets, zones, zone_sums(v0, zones), v0


def gruen_volume_change(ref, points1: np.ndarray) -> dict[int, float]:
    """Change of bone volume (mm³) per Gruen zone from :func:`gruen_reference_3d`'s mesh to
    the same tets at ``points1``."""
    tets, zones, _, v0 = ref
    return zone_sums(element_volumes(points1, tets) - v0, zones)
