"""Front geometry: arcs through node triples, normals, smooth equal-arc-length re-seeding.

A remodeling surface is stored as its BEM nodes, ``2·n + 1`` points for ``n`` quadratic
elements. For the BEM each element becomes a one-element segment whose curve is the circle
through its three nodes (a straight line when they are collinear), so the front is
represented exactly by the nodes it is moved at and no curve type beyond Line/Arc is needed.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from core.bem import Arc, Line

COLLINEAR_TOL = 1e-7
"""Sagitta / chord below which an element is drawn as a straight line."""


def arc_through(p0, p1, p2) -> Arc | Line:
    """The circular arc from ``p0`` through ``p1`` to ``p2`` (a Line when collinear)."""
    p0, p1, p2 = (np.asarray(p, float) for p in (p0, p1, p2))
    chord = p2 - p0
    L = float(np.hypot(*chord))
    cross = chord[0] * (p1 - p0)[1] - chord[1] * (p1 - p0)[0]
    if abs(cross) <= COLLINEAR_TOL * L * L:
        return Line(tuple(p0), tuple(p2))
    # circumcentre
    a, b = p1 - p0, p2 - p0
    d = 2.0 * (a[0] * b[1] - a[1] * b[0])
    ux = (b[1] * (a @ a) - a[1] * (b @ b)) / d
    uy = (a[0] * (b @ b) - b[0] * (a @ a)) / d
    c = p0 + np.array([ux, uy])
    r = float(np.hypot(ux, uy))
    a0, a1, a2 = (math.atan2(*(p - c)[::-1]) for p in (p0, p1, p2))
    two_pi = 2.0 * math.pi
    sweep = (a2 - a0) % two_pi
    if (a1 - a0) % two_pi < sweep:        # p1 lies on the counter-clockwise way round
        return Arc(tuple(c), r, a0, a0 + sweep)
    return Arc(tuple(c), r, a0, a0 - (two_pi - sweep))


def element_curves(nodes: np.ndarray) -> list[Arc | Line]:
    """One curve per quadratic element of a ``2n + 1`` node chain."""
    nodes = np.asarray(nodes, float)
    if len(nodes) < 3 or len(nodes) % 2 == 0:
        raise ValueError(f"a front needs 2n+1 >= 3 nodes, got {len(nodes)}")
    return [arc_through(nodes[k], nodes[k + 1], nodes[k + 2]) for k in range(0, len(nodes) - 2, 2)]


def _spline(points: np.ndarray):
    chord = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    keep = np.r_[True, np.diff(chord) > 1e-12 * max(chord[-1], 1e-300)]
    pts, s = points[keep], chord[keep]
    if len(pts) < 2:
        raise ValueError("front collapsed to a point")
    if len(pts) == 2:
        return lambda q: pts[0] + (q / s[-1])[:, None] * (pts[1] - pts[0]), s[-1]
    return CubicSpline(s, pts, axis=0, bc_type="natural"), s[-1]


def resample(points, n_nodes: int, oversample: int = 40) -> np.ndarray:
    """``n_nodes`` points at equal arc length along the smooth curve through ``points``.

    The curve is a natural cubic spline in chord length; its ends are kept exactly.
    """
    points = np.asarray(points, float)
    f, total = _spline(points)
    q = np.linspace(0.0, total, oversample * max(n_nodes, len(points)))
    dense = f(q)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))]
    target = np.linspace(0.0, arc[-1], n_nodes)
    out = np.stack([np.interp(target, arc, dense[:, i]) for i in range(2)], -1)
    out[0], out[-1] = points[0], points[-1]
    return out


def smooth_increments(d: np.ndarray, weight: float) -> np.ndarray:
    """Light 3-point smoothing of nodal moves (ends untouched); damps saw-tooth modes."""
    d = np.asarray(d, float).copy()
    if weight <= 0 or len(d) < 3:
        return d
    inner = 0.5 * (d[:-2] + d[2:])
    d[1:-1] = (1.0 - weight) * d[1:-1] + weight * inner
    return d


def length(nodes) -> float:
    """Polyline length (mm)."""
    return float(np.linalg.norm(np.diff(np.asarray(nodes, float), axis=0), axis=1).sum())
