"""Interface-end stresses: taken at a fixed distance from the singular end points.

At both ends of each interface side (the bone top corner, the stem tip) the bi-material
corner makes the linear-elastic stress singular: the nodal value there grows as the mesh
is refined (docs/convergence.md measures it), so a lookup fed with it is a function of the
mesh, not of the case. Sites closer than ``zone_mm`` (arc length along their side) to an
end therefore use the stresses at distance ``zone_mm`` from that end, interpolated
linearly between the two sites around it (never with the end node itself: where the first
interior node lies beyond ``zone_mm``, its value is used); from ``zone_mm`` on the field is
regular and mesh-converged. ``zone_mm = 0`` keeps the nodal values.

>>> import numpy as np
>>> side = np.array(["medial"] * 5); xy = np.column_stack([np.zeros(5), -np.arange(5.0) * 2])
>>> m = end_zone_map(side, np.linspace(0, 1, 5), xy, 3.0)
>>> apply_end_zone(m, np.array([100.0, 4.0, 2.0, 4.0, -50.0])).tolist()
[3.0, 3.0, 2.0, 3.0, 3.0]
"""

from __future__ import annotations

import numpy as np


def end_zone_map(side, s, xy, zone_mm: float):
    """(sites, i0, i1, w) so that value[sites] := (1 − w)·value[i0] + w·value[i1], or None.

    ``side``/``s`` per site (s the arc-length fraction from the proximal end), ``xy`` the
    bone-node positions (mm) that give the arc length. A side shorter than 2·zone_mm is
    left alone.
    """
    if zone_mm <= 0:
        return None
    side, s, xy = np.asarray(side), np.asarray(s, float), np.asarray(xy, float)
    sites, i0, i1, w = [], [], [], []
    for name in np.unique(side):
        sel = np.flatnonzero(side == name)
        order = sel[np.argsort(s[sel])]
        d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy[order], axis=0), axis=1))])
        length = d[-1]
        if length <= 2 * zone_mm:
            continue
        n = len(d)
        for target, near, lo, hi in ((zone_mm, d < zone_mm, 1, n - 2),
                                     (length - zone_mm, d > length - zone_mm, 0, n - 3)):
            # never interpolate with the end node itself: on a mesh coarser than zone_mm the
            # value comes from the first interior node
            j = int(np.clip(np.searchsorted(d, target, side="right") - 1, lo, hi))
            frac = float(np.clip((target - d[j]) / (d[j + 1] - d[j]), 0.0, 1.0))
            for k in order[near]:
                sites.append(k)
                i0.append(order[j])
                i1.append(order[j + 1])
                w.append(frac)
    if not sites:
        return None
    return tuple(np.asarray(a) for a in (sites, i0, i1, w))


def apply_end_zone(zone_map, values: np.ndarray) -> np.ndarray:
    """``values`` (per site) with the end-zone sites replaced (a copy; None map = as is)."""
    values = np.asarray(values, float)
    if zone_map is None:
        return values
    sites, i0, i1, w = zone_map
    out = values.copy()
    out[sites] = (1.0 - w) * values[i0] + w * values[i1]
    return out


END_SET_TOL = 1e-6
"""Sites within this of a side's smallest (largest) s form its proximal (distal) end (3-D)."""


def end_zone_map_3d(side, s, xyz, zone_mm: float):
    """The 3-D form of :func:`end_zone_map` (same return value), for an interface surface
    whose sites are not a chain. Per side, the length ℓ is the median over the sites at its
    largest s (the distal end) of the straight distance to the nearest site at its smallest s
    (the proximal end); a site is d = s·ℓ from the proximal and (1 − s)·ℓ from the distal end
    (s the model's fraction along the interface). A site with d < ``zone_mm`` to either end
    takes the value of the nearest site of its side (straight distance) at least ``zone_mm``
    from both (w = 0). A side without such a site is left alone.
    """
    if zone_mm <= 0:
        return None
    side, s, xyz = np.asarray(side), np.asarray(s, float), np.asarray(xyz, float)
    sites, src = [], []
    for name in np.unique(side):
        sel = np.flatnonzero(side == name)
        p, ss = xyz[sel], s[sel]
        top, tip = p[ss <= ss.min() + END_SET_TOL], p[ss >= ss.max() - END_SET_TOL]
        length = float(np.median(np.linalg.norm(tip[:, None, :] - top[None, :, :], axis=2).min(axis=1)))
        d = np.minimum(ss, 1.0 - ss) * length
        near, regular = d < zone_mm, d >= zone_mm
        if not regular.any() or not near.any():
            continue
        gap = np.linalg.norm(p[near][:, None, :] - p[regular][None, :, :], axis=2)
        sites.extend(sel[near].tolist())
        src.extend(sel[regular][np.argmin(gap, axis=1)].tolist())
    if not sites:
        return None
    src = np.asarray(src)
    return np.asarray(sites), src, src, np.zeros(len(src))
