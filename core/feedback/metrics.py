"""The metrics of summary.json (SPEC §8), computed from the history alone.

Definitions (plane coordinates x, y; axisymmetric r, z read as x, y):

Surfaces are found by the role the global model gives them
(:data:`hipstab.core.globalmodel.protocol.SURFACE_ROLES`), never by name.

- ``calcar_resorption_mm2``: bone area lost on the proximal medial bone top — the
  surfaces of role ``calcar`` — as Σ max(0, −d·n)·ds over their nodes, d the node's total
  displacement since the start, n the outward normal, ds its tributary length.
- ``lateral_corner_resorption_mm2``: the same on the surfaces of role ``lateral_corner``
  (0 if the model has none).
- ``interface_resorbed_length_mm``: per side, the interface length whose sites are
  resorbed (h < h_min) or detached.
- ``periosteal_hump_mm``: per side (the surface's ``side``; "both" counts for medial and
  lateral), the largest outward movement d·n of a surface of role ``periosteal`` among the
  nodes within ``TIP_WINDOW_MM`` of the stem tip level (axisymmetric: one value, reported
  for both sides).
- ``bone_area_change_mm2_by_gruen_zone``: change of bone element area per Gruen zone:
  lateral (x > 0) 1–3 and medial (x < 0) 7–5 from proximal to distal, in thirds of the
  embedded stem length; zone 4 below the stem tip. Axisymmetric: zones 1–4 (r > 0).
- ``load_capacity_N``: Σ S_max·A over interface sites (A the tributary contact area), at
  the first and the last iteration.
"""

from __future__ import annotations

import numpy as np

TIP_WINDOW_MM = 20.0


def _ds(xy: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    out = np.zeros(len(xy))
    out[:-1] += seg / 2
    out[1:] += seg / 2
    return out


def resorbed_area(position0, position1, normals) -> float:
    if position0 is None or len(position0) < 2:
        return 0.0
    d = np.einsum("ij,ij->i", position1 - position0, normals)
    return float(np.sum(np.maximum(-d, 0.0) * _ds(position0)))


def interface_length(side, s, x, y, mask) -> dict[str, float]:
    out = {}
    for name in ("medial", "lateral"):
        sel = np.flatnonzero(side == name)
        if sel.size == 0:
            continue
        order = sel[np.argsort(s[sel])]
        ds = _ds(np.column_stack([x[order], y[order]]))
        out[name] = float(np.sum(ds[mask[order]]))
    return out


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
