"""From a plugin's cell outline to a BEM mesh, and reading the surfaces back out of a solution.

A plugin's :meth:`outline` returns :class:`hipstab.protocols.CellSegment` s. Remodeling
surfaces have role ``"front"`` and come as one segment per quadratic element (their nodes
are the moving nodes); every other segment gets its element count from the mesh plan by
name. Consecutive front segments with the same name form one surface: ``"AB"`` is the
main front (A on the symmetry line, B on the wall); others (e.g. the slot's corner cavity
``"CV"``) are extra remodeling surfaces whose ends slide on their neighbouring segments.
"""

from __future__ import annotations

import math

import attrs
import numpy as np
from numba import njit

from hipstab.engines.bem import Arc, Line, Mesh, Segment
from hipstab.protocols import MeshPlan

MAIN = "AB"


@attrs.frozen
class SurfaceRun:
    """Where one remodeling surface sits in the cell: segment indices and its neighbours."""

    name: str
    first: int
    last: int
    before: int   # index of the segment ending at the surface's start
    after: int    # index of the segment starting at the surface's end


def surface_runs(cell) -> list[SurfaceRun]:
    """The remodeling surfaces of an outline, in outline order (main front first)."""
    runs, k, n = [], 0, len(cell)
    while k < n:
        if cell[k].role == "front":
            j = k
            while j + 1 < n and cell[j + 1].role == "front" and cell[j + 1].name == cell[k].name:
                j += 1
            runs.append(SurfaceRun(cell[k].name, k, j, (k - 1) % n, (j + 1) % n))
            k = j + 1
        else:
            k += 1
    if not runs or runs[0].name != MAIN:
        raise ValueError("a local cell outline must start with the front 'AB' (role 'front')")
    return runs


def build_mesh(cell, plan: MeshPlan) -> Mesh:
    """The BEM mesh of an outline: fronts one element per segment, the rest from ``plan``."""
    return Mesh([Segment(c.curve, 1 if c.role == "front" else plan.count(c.name), c.bc)
                 for c in cell])


def surface_state(solution, run: SurfaceRun):
    """(nodes, outward normals) of a remodeling surface (2·n + 1 rows) from a solution."""
    slices = solution.segment_slices[run.first:run.last + 1]
    return _surface_rows(solution.nodes, solution.normals, np.array([sl.start for sl in slices]),
                         np.array([sl.stop for sl in slices]))


@njit(cache=True)
def _surface_rows(nodes, normals, starts, stops):
    """Rows ``starts[k]:stops[k]`` of consecutive segments joined: a junction (last row of
    one, first of the next) once, its normal the normalised sum of the two copies."""
    m = 1 + np.sum(stops - starts - 1)
    x = np.empty((m, 2))
    nv = np.empty((m, 2))
    i = 0
    for k in range(starts.size):
        for r in range(starts[k], stops[k]):
            if r == starts[k] and k > 0:  # junction: average the two copies
                nv[i - 1, 0] += normals[r, 0]
                nv[i - 1, 1] += normals[r, 1]
                continue
            x[i, 0], x[i, 1] = nodes[r, 0], nodes[r, 1]
            nv[i, 0], nv[i, 1] = normals[r, 0], normals[r, 1]
            i += 1
    for i in range(m):
        length = math.sqrt(nv[i, 0] * nv[i, 0] + nv[i, 1] * nv[i, 1])
        nv[i, 0], nv[i, 1] = nv[i, 0] / length, nv[i, 1] / length
    return x, nv


def intersect_curve(point, direction, curve) -> np.ndarray | None:
    """Nearest intersection of the line ``point + s·direction`` with the full line/circle of
    ``curve``; None when they do not meet (parallel line, missed circle)."""
    p = np.asarray(point, float)
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    if isinstance(curve, Line):
        a, b = curve.start, curve.end
        w = b - a
        det = d[0] * (-w[1]) + w[0] * d[1]
        if abs(det) < 1e-9 * np.linalg.norm(w):
            return None
        rhs = a - p
        s = (rhs[0] * (-w[1]) + w[0] * rhs[1]) / det
        return p + s * d
    if isinstance(curve, Arc):
        c = np.array(curve.center)
        f = p - c
        bq = f @ d
        disc = bq * bq - (f @ f - curve.radius ** 2)
        if disc < 0:
            return None
        roots = (-bq - math.sqrt(disc), -bq + math.sqrt(disc))
        s = min(roots, key=abs)
        return p + s * d
    raise TypeError(f"unsupported curve {type(curve).__name__}")


def project_curve(point, curve) -> np.ndarray:
    """Closest point of the full line/circle of ``curve`` to ``point``."""
    p = np.asarray(point, float)
    if isinstance(curve, Line):
        a, w = curve.start, curve.end - curve.start
        return a + ((p - a) @ w) / (w @ w) * w
    c = np.array(curve.center)
    v = p - c
    return c + curve.radius * v / np.linalg.norm(v)
