"""Front geometry: arcs through node triples, normals, smooth equal-arc-length re-seeding.

A remodeling surface is stored as its BEM nodes, ``2·n + 1`` points for ``n`` quadratic
elements. For the BEM each element becomes a one-element segment whose curve is the circle
through its three nodes (a straight line when they are collinear), so the front is
represented exactly by the nodes it is moved at and no curve type beyond Line/Arc is needed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hipstab.engines.bem import Arc, Line

COLLINEAR_TOL = 1e-7
"""Sagitta / chord below which an element is drawn as a straight line."""


def arc_through(p0, p1, p2) -> Arc | Line:
    """The circular arc from ``p0`` through ``p1`` to ``p2`` (a Line when collinear)."""
    x0, y0, x1, y1 = float(p0[0]), float(p0[1]), float(p1[0]), float(p1[1])
    x2, y2 = float(p2[0]), float(p2[1])
    ax, ay, bx, by = x1 - x0, y1 - y0, x2 - x0, y2 - y0   # a = p1 − p0, b = chord p2 − p0
    cross = bx * ay - by * ax
    if abs(cross) <= COLLINEAR_TOL * (bx * bx + by * by):
        return Line((x0, y0), (x2, y2))
    # circumcentre
    d = 2.0 * (ax * by - ay * bx)
    aa, bb = ax * ax + ay * ay, bx * bx + by * by
    ux = (by * aa - ay * bb) / d
    uy = (ax * bb - bx * aa) / d
    cx, cy = x0 + ux, y0 + uy
    r = math.hypot(ux, uy)
    a0, a1, a2 = math.atan2(y0 - cy, x0 - cx), math.atan2(y1 - cy, x1 - cx), math.atan2(y2 - cy, x2 - cx)
    two_pi = 2.0 * math.pi
    sweep = (a2 - a0) % two_pi
    if (a1 - a0) % two_pi < sweep:        # p1 lies on the counter-clockwise way round
        return Arc((cx, cy), r, a0, a0 + sweep)
    return Arc((cx, cy), r, a0, a0 - (two_pi - sweep))


def element_curves(nodes: np.ndarray) -> list[Arc | Line]:
    """One curve per quadratic element of a ``2n + 1`` node chain."""
    nodes = np.asarray(nodes, float)
    if len(nodes) < 3 or len(nodes) % 2 == 0:
        raise ValueError(f"a front needs 2n+1 >= 3 nodes, got {len(nodes)}")
    pts = nodes.tolist()
    return [arc_through(pts[k], pts[k + 1], pts[k + 2]) for k in range(0, len(pts) - 2, 2)]


@njit(cache=True)
def _natural_spline_dense(pts, s, m):
    """``m`` points at equal chord-parameter spacing on the natural cubic spline through
    ``pts`` (K, 2) at parameters ``s`` (increasing, K ≥ 2)."""
    K = s.size
    # second derivatives Mk: natural ends M0 = M_{K-1} = 0, tridiagonal (Thomas) inside
    M = np.zeros((K, 2))
    if K > 2:
        n = K - 2
        diag = np.empty(n)
        rhs = np.empty((n, 2))
        for i in range(n):
            h0, h1 = s[i + 1] - s[i], s[i + 2] - s[i + 1]
            diag[i] = 2.0 * (h0 + h1)
            for c in range(2):
                rhs[i, c] = 6.0 * ((pts[i + 2, c] - pts[i + 1, c]) / h1 - (pts[i + 1, c] - pts[i, c]) / h0)
        for i in range(1, n):  # forward sweep; sub- and super-diagonal are h_i
            h = s[i + 1] - s[i]
            w = h / diag[i - 1]
            diag[i] -= w * h
            for c in range(2):
                rhs[i, c] -= w * rhs[i - 1, c]
        for i in range(n - 1, -1, -1):
            for c in range(2):
                up = (s[i + 2] - s[i + 1]) * M[i + 2, c] if i + 1 < n else 0.0
                M[i + 1, c] = (rhs[i, c] - up) / diag[i]
    out = np.empty((m, 2))
    k = 0
    total = s[K - 1]
    for j in range(m):
        q = total * j / (m - 1)
        while k < K - 2 and q > s[k + 1]:
            k += 1
        h = s[k + 1] - s[k]
        a, b = (s[k + 1] - q) / h, (q - s[k]) / h
        for c in range(2):
            out[j, c] = (a * pts[k, c] + b * pts[k + 1, c]
                         + ((a * a * a - a) * M[k, c] + (b * b * b - b) * M[k + 1, c]) * h * h / 6.0)
    return out


@njit(cache=True)
def _equal_arc(dense, n_nodes):
    """``n_nodes`` points at equal arc length along the polyline ``dense``."""
    m = dense.shape[0]
    arc = np.zeros(m)
    for j in range(1, m):
        arc[j] = arc[j - 1] + math.hypot(dense[j, 0] - dense[j - 1, 0], dense[j, 1] - dense[j - 1, 1])
    out = np.empty((n_nodes, 2))
    k = 0
    for i in range(n_nodes):
        target = arc[m - 1] * i / (n_nodes - 1)
        while k < m - 2 and target > arc[k + 1]:
            k += 1
        span = arc[k + 1] - arc[k]
        w = (target - arc[k]) / span if span > 0.0 else 0.0
        w = min(max(w, 0.0), 1.0)
        for c in range(2):
            out[i, c] = dense[k, c] + w * (dense[k + 1, c] - dense[k, c])
    return out


def resample(points, n_nodes: int, oversample: int = 40) -> np.ndarray:
    """``n_nodes`` points at equal arc length along the smooth curve through ``points``.

    The curve is a natural cubic spline in chord length (points closer than 1e-12 of
    the total chord dropped), sampled at ``oversample`` points per node for its arc
    length; its ends are kept exactly.
    """
    return _resample(np.ascontiguousarray(points, dtype=float), int(n_nodes), int(oversample))


@njit(cache=True)
def _resample(points, n_nodes, oversample):
    K = points.shape[0]
    chord = np.zeros(K)
    for i in range(1, K):
        chord[i] = chord[i - 1] + math.hypot(points[i, 0] - points[i - 1, 0],
                                             points[i, 1] - points[i - 1, 1])
    tol = 1e-12 * max(chord[K - 1], 1e-300)
    keep = np.ones(K, np.bool_)
    for i in range(1, K):
        keep[i] = chord[i] - chord[i - 1] > tol
    if keep.sum() < 2:
        raise ValueError("front collapsed to a point")
    dense = _natural_spline_dense(points[keep], chord[keep], oversample * max(n_nodes, K))
    out = _equal_arc(dense, n_nodes)
    out[0], out[-1] = points[0], points[K - 1]
    return out


def smooth_increments(d: np.ndarray, weight: float) -> np.ndarray:
    """Light 3-point smoothing of nodal moves (ends untouched); damps saw-tooth modes."""
    d = np.array(d, dtype=float)
    return _smooth(d.reshape(len(d), -1), float(weight)).reshape(d.shape)


@njit(cache=True)
def _smooth(d, weight):
    if weight <= 0 or d.shape[0] < 3:
        return d
    out = d.copy()
    for i in range(1, d.shape[0] - 1):
        for c in range(d.shape[1]):
            out[i, c] = (1.0 - weight) * d[i, c] + weight * (0.5 * (d[i - 1, c] + d[i + 1, c]))
    return out


def length(nodes) -> float:
    """Polyline length (mm)."""
    return float(np.linalg.norm(np.diff(np.asarray(nodes, float), axis=0), axis=1).sum())
