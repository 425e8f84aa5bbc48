"""Nodes, quadratic elements and collocation points of a mesh (the double-node layout).

Row layout
----------
Every segment owns its ``2·n_elements + 1`` nodes, listed in travel order; segments follow
in mesh order.  A corner (the junction of two segments) therefore appears twice: as the
last node of one segment and the first node of the next, each copy with its own normal,
condition, displacement and traction ("double node").

Collocation and corners
-----------------------
Interior nodes of a segment are collocated at the node itself.  At a corner the two
copies have two tractions (one per side) and, physically, one displacement:

* *Shared corner* — when the corner has exactly two unknowns (free directions of the
  common displacement plus traction components left unknown by prescribed displacement
  components), both copies carry one common displacement, constrained by every
  displacement component prescribed on either side, and the corner is collocated once,
  at the corner point (its free term comes from the rigid-body identity).  This covers
  free/loaded–anything, roller–roller at an angle, fixed–free/loaded, …
* *Independent copies* — otherwise (fixed–fixed, fixed–roller, collinear rollers, …) each
  copy keeps its own unknowns and is collocated inside its element at ξ = ∓2/3, where the
  boundary is smooth (free term ½δ_ij), so the two copies give independent equations.

Nodal interpolation stays continuous within a segment.
"""

from __future__ import annotations

import functools
import math

import attrs
import numpy as np
from numba import njit

from .integration import element_point
from .mesh import Mesh

__all__ = ["Discretisation", "discretise", "shape", "END_COLLOCATION"]

END_COLLOCATION = 2.0 / 3.0


def shape(xi):
    """Quadratic shape functions at ξ, shape ``xi.shape + (3,)`` (nodes at ξ = −1, 0, 1)."""
    xi = np.asarray(xi, float)
    return np.stack([0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0)], -1)


@attrs.define(eq=False, frozen=True, slots=False)
class Discretisation:
    """Arrays describing the discretised boundary (internal; see module docstring)."""

    nodes: np.ndarray  # (N, 2) mm
    normals: np.ndarray  # (N, 2) outward
    tangents: np.ndarray  # (N, 2) direction of travel
    elem_nodes: np.ndarray  # (E, 3) node rows of each element
    jac: np.ndarray  # (E,) ds/dξ, constant on each element (mm)
    # (10, E) constants of the exact element map (see _element_table); rows 0–6 are the
    # element parameters of geometry.element_map: base x, y, lin x, y, radius, θ0, Δθ
    table: np.ndarray
    segment_slices: tuple[slice, ...]
    elem_segment: np.ndarray  # (E,)
    colloc_points: np.ndarray  # (N, 2)
    colloc_elem: np.ndarray  # (N,) element holding the collocation point
    colloc_xi: np.ndarray  # (N,)
    colloc_on_node: np.ndarray  # (N,) bool
    u_known: np.ndarray  # (N, 2) bool, local (n, t) components with displacement prescribed
    bc_values: np.ndarray  # (N, 2) prescribed local values (mm or MPa)
    # corners with one shared displacement: (a, b) = (last node of a segment, first of the
    # next); row a is collocated at the corner, row b is dropped; the shared displacement
    # is u = u_p + null @ w (constraints from both sides' prescribed components);
    # corner_up (K, 2) stacks u_p, corner_null (2K, W) the null-space bases block-diagonally
    corner_pairs: tuple[tuple[int, int], ...] = ()
    corner_up: np.ndarray = attrs.field(factory=lambda: np.zeros((0, 2)))
    corner_null: np.ndarray = attrs.field(factory=lambda: np.zeros((0, 0)))
    corner_rows: np.ndarray = attrs.field(factory=lambda: np.zeros((0, 2), np.int64))  # pairs (K, 2)

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    def geometry(self, elem, xi):
        """Points, unit tangents and outward normals at (element, ξ) pairs (broadcast)."""
        return _geometry(self.table, elem, xi)


@njit(cache=True)
def _element_table(params):
    """Jacobians ds/dξ (E,) and the (10, E) constants of the exact element map.

    ``params`` (E, 7): base x, y; lin x, y; radius; θ0; Δθ (``Curve.element_params``).
    Rows: those seven, then ½·radius·Δθ/J and ½·lin x, y/J — the point is
    ``base + radius·(cos θ, sin θ) + s·lin`` at ``θ = θ0 + s·Δθ``, ``s = (ξ+1)/2``.
    """
    E = params.shape[0]
    jac = np.empty(E)
    table = np.empty((10, E))
    for e in range(E):
        p = params[e]
        jac[e] = 0.5 * (abs(p[4] * p[6]) + math.sqrt(p[2] * p[2] + p[3] * p[3]))
        table[:7, e] = p
        table[7, e] = 0.5 * p[4] * p[6] / jac[e]
        table[8, e] = 0.5 * p[2] / jac[e]
        table[9, e] = 0.5 * p[3] / jac[e]
    return jac, table


@njit(cache=True)
def _node_frames(table, e_all, xi_all, rows, n_nodes):
    """Nodes, unit tangents and outward normals (n_nodes, 2 each) at the (element, ξ)
    pairs of the element nodes (the first ``rows.size``, scattered to node ``rows``), and
    the points of the remaining pairs (the collocation points)."""
    m = rows.size
    nodes = np.zeros((n_nodes, 2))
    tangents = np.zeros((n_nodes, 2))
    normals = np.zeros((n_nodes, 2))
    cp = np.empty((e_all.size - m, 2))
    for k in range(e_all.size):
        x, y, nx, ny = element_point(table, e_all[k], xi_all[k])
        if k < m:
            i = rows[k]
            nodes[i, 0], nodes[i, 1] = x, y
            normals[i, 0], normals[i, 1] = nx, ny
            tangents[i, 0], tangents[i, 1] = -ny, nx
        else:
            cp[k - m, 0], cp[k - m, 1] = x, y
    return nodes, tangents, normals, cp


def _geometry(table, elem, xi):
    """Points, unit tangents and outward normals at (element, ξ) pairs (broadcast)."""
    P = table[:, elem]  # (10, *elem.shape)
    s = 0.5 * (xi + 1.0)
    th = P[5] + s * P[6]
    c, sn = np.cos(th), np.sin(th)
    shp = np.broadcast_shapes(np.shape(elem), np.shape(xi))
    x = np.empty(shp + (2,))
    t = np.empty(shp + (2,))
    n = np.empty(shp + (2,))
    x[..., 0] = P[0] + P[4] * c + s * P[2]
    x[..., 1] = P[1] + P[4] * sn + s * P[3]
    t[..., 0] = P[8] - P[7] * sn
    t[..., 1] = P[9] + P[7] * c
    n[..., 0] = t[..., 1]
    n[..., 1] = -t[..., 0]
    return x, t, n


@functools.lru_cache(maxsize=64)
def _topology(plan: tuple[int, ...]):
    """Index arrays that depend only on the element counts: elements, slices, collocation."""
    elem_nodes, elem_segment, slices = [], [], []
    colloc_elem, colloc_xi, colloc_on_node = [], [], []
    offset = e_offset = 0
    for k, n in enumerate(plan):
        elem_nodes.append(offset + 2 * np.arange(n)[:, None] + np.arange(3)[None, :])
        elem_segment.append(np.full(n, k))
        slices.append(slice(offset, offset + 2 * n + 1))
        # collocation: node j of the segment lies in element (j-1)//2 (junctions: either)
        j = np.arange(2 * n + 1)
        e_loc = np.minimum(j // 2, n - 1)
        xi = (j - 2 * e_loc - 1).astype(float)
        xi[0], xi[-1] = -END_COLLOCATION, END_COLLOCATION
        on = np.ones(2 * n + 1, bool)
        on[0] = on[-1] = False
        colloc_elem.append(e_offset + e_loc)
        colloc_xi.append(xi)
        colloc_on_node.append(on)
        offset += 2 * n + 1
        e_offset += n
    out = tuple(np.concatenate(v) for v in (elem_nodes, elem_segment, colloc_elem, colloc_xi, colloc_on_node))
    # the (element, ξ) pairs of every element's three nodes, then of the collocation points
    n_el = e_offset
    e_all = np.concatenate([np.repeat(np.arange(n_el), 3), out[2]])
    xi_all = np.concatenate([np.tile([-1.0, 0.0, 1.0], n_el), out[3]])
    # junctions: last node of segment k, first node of segment k + 1
    starts = np.array([sl.start for sl in slices])
    junctions = (np.array([sl.stop - 1 for sl in slices]), np.roll(starts, -1))
    out = out + (e_all, xi_all) + junctions
    for arr in out:
        arr.setflags(write=False)
    return out + (tuple(slices),)


def discretise(mesh: Mesh) -> Discretisation:
    """Build nodes, elements, collocation points and local conditions for ``mesh``."""
    plan = tuple(seg.n_elements for seg in mesh.segments)
    (elem_nodes, elem_segment, colloc_elem0, colloc_xi0, colloc_on0, e_all, xi_all, ja, jb,
     slices) = _topology(plan)
    params = np.array([r for seg in mesh.segments for r in seg.curve.element_params(seg.n_elements)])
    jac, table = _element_table(params)
    # node coordinates and frames (exact on the curve) and collocation points, one pass
    n_nodes = slices[-1].stop
    nodes, tangents, normals, cp = _node_frames(table, e_all, xi_all, elem_nodes.ravel(), n_nodes)

    u_known = np.zeros((n_nodes, 2), bool)
    values = np.zeros((n_nodes, 2))
    for seg, sl in zip(mesh.segments, slices):
        u_known[sl], values[sl] = seg.bc.local(normals[sl], tangents[sl])

    shared, ups, nulls, widths = _shared_corners(normals, tangents, u_known, values, ja, jb)
    colloc_xi, colloc_on = colloc_xi0.copy(), colloc_on0.copy()
    corner_rows, corner_up, corner_null = _corner_layout(shared, ups, nulls, widths, ja, jb, nodes,
                                                         cp, colloc_xi, colloc_on)
    return Discretisation(
        nodes=nodes, normals=normals, tangents=tangents, elem_nodes=elem_nodes, jac=jac, table=table,
        segment_slices=slices, elem_segment=elem_segment, colloc_points=cp,
        colloc_elem=colloc_elem0, colloc_xi=colloc_xi, colloc_on_node=colloc_on,
        u_known=u_known, bc_values=values,
        corner_pairs=tuple(tuple(r) for r in corner_rows.tolist()), corner_up=corner_up,
        corner_null=corner_null, corner_rows=corner_rows,
    )


@njit(cache=True)
def _corner_layout(shared, ups, nulls, widths, ja, jb, nodes, cp, colloc_xi, colloc_on):
    """The shared corners of :func:`_shared_corners`: node rows (K, 2), stacked u_p (K, 2)
    and block-diagonal null-space bases (2K, Σ width); each is collocated at the corner
    itself, the end of the last element of its segment (``cp``, ``colloc_xi``,
    ``colloc_on`` updated in place)."""
    sel = np.nonzero(shared)[0]
    K = sel.size
    rows = np.empty((K, 2), np.int64)
    up = np.empty((K, 2))
    null = np.zeros((2 * K, widths[sel].sum()))
    col = 0
    for c in range(K):
        j = sel[c]
        a = ja[j]
        rows[c, 0], rows[c, 1] = a, jb[j]
        up[c] = ups[j]
        null[2 * c:2 * c + 2, col:col + widths[j]] = nulls[j, :, :widths[j]]
        col += widths[j]
        colloc_on[a] = True
        colloc_xi[a] = 1.0
        cp[a] = nodes[a]
    return rows, up, null


@njit(cache=True)
def _shared_corners(normals, tangents, u_known, values, ja, jb):
    """Which junctions (copies ``ja[j]``, ``jb[j]``) can share one displacement u = u_p + null·w.

    Returns ``(shared (J,), u_p (J, 2), null (J, 2, 2), width (J,))``: the null-space basis of
    junction j is ``null[j, :, :width[j]]``.

    Sharing needs exactly two unknowns at the corner (its one collocation point gives two
    equations): the free directions of the shared displacement plus the traction
    components that are unknown because their displacement is prescribed.  That holds
    for free/loaded–anything-but-doubly-supported corners; e.g. a roller beside a fixed
    side, two fixed sides or two collinear rollers keep independent copies with off-node
    collocation (their displacement is prescribed anyway, or their extra traction unknown
    needs the second equation).  Inconsistent prescribed displacements keep them apart too.
    """
    J = ja.size
    shared = np.zeros(J, np.bool_)
    ups = np.zeros((J, 2))
    nulls = np.zeros((J, 2, 2))
    widths = np.zeros(J, np.int64)
    rows = np.empty((4, 2))
    vals = np.empty(4)
    for j in range(J):
        m = 0  # the prescribed displacement components of both copies: direction, value
        for node in (ja[j], jb[j]):
            for c in range(2):
                if u_known[node, c]:
                    d = normals[node] if c == 0 else tangents[node]
                    rows[m, 0], rows[m, 1], vals[m] = d[0], d[1], values[node, c]
                    m += 1
        if m == 0:
            shared[j], widths[j] = True, 2
            nulls[j, 0, 0] = nulls[j, 1, 1] = 1.0
            continue
        # rows are unit vectors: rank 2 iff some row is not parallel to the first
        d1x, d1y, v1 = rows[0, 0], rows[0, 1], vals[0]
        k, best = 0, -1.0
        for i in range(m):
            cross = abs(d1x * rows[i, 1] - d1y * rows[i, 0])
            if cross > best:
                k, best = i, cross
        rank = 2 if best > 1e-8 else 1
        if (2 - rank) + m != 2:
            continue
        if rank == 2:
            dkx, dky, vk = rows[k, 0], rows[k, 1], vals[k]
            det = d1x * dky - d1y * dkx
            up0, up1 = (v1 * dky - d1y * vk) / det, (d1x * vk - v1 * dkx) / det
        else:
            up0, up1 = v1 * d1x, v1 * d1y
            nulls[j, 0, 0], nulls[j, 1, 0], widths[j] = -d1y, d1x, 1
        resid, vmax = 0.0, 0.0
        for i in range(m):
            resid = max(resid, abs(rows[i, 0] * up0 + rows[i, 1] * up1 - vals[i]))
            vmax = max(vmax, abs(vals[i]))
        if resid <= 1e-9 * (1.0 + vmax):
            shared[j] = True
            ups[j, 0], ups[j, 1] = up0, up1
    return shared, ups, nulls, widths
