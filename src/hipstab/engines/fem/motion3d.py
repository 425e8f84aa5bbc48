"""Mesh motion in 3-D: the points of a region's tet10 elements follow prescribed boundary moves.

The 3-D counterpart of :mod:`.motion`: the displacement field is the solution of a
pseudo-elastic problem on the region (ν = 0.3, modulus ∝ 1/element volume so that small
elements deform least), a standard smooth extension of the boundary moves.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
import attrs
import numpy as np
import scipy.sparse.linalg as spla
from skfem import Basis, ElementTetP0

from .assembly3d import element_boundary_facets, facet_points, stiffness
from .protocol import Tet10Mesh


MOTION_NU = 0.3
"""Poisson ratio of the pseudo-elastic mesh-motion problem."""


def element_volumes(solid: Tet10Mesh) -> np.ndarray:
    """(E,) element volumes (mm³) on the curved elements."""
    return np.asarray(Basis(solid.mesh, ElementTetP0(), intorder=3).dx).sum(axis=1)


def with_points(solid: Tet10Mesh, points: np.ndarray) -> Tet10Mesh:
    """``solid`` with its P2 points at ``points`` (P, 3), numbering and connectivity kept
    (the scikit-fem mesh gets the new coordinates: its DOF locations are the points)."""
    points = np.ascontiguousarray(points, dtype=float)
    if points.shape != solid.points.shape:
        raise ValueError(f"points must have shape {solid.points.shape}, got {points.shape}")
    mesh = dataclasses.replace(solid.mesh, doflocs=np.ascontiguousarray(points.T))
    return attrs.evolve(solid, mesh=mesh, points=points)


def boundary_edge_points(solid: Tet10Mesh, mask: np.ndarray | None = None) -> np.ndarray:
    """(n, 3) (end, end, edge point) of the edges of the boundary facets of the elements in
    ``mask`` (all by default), each edge once."""
    fp = facet_points(solid, element_boundary_facets(solid, mask))
    e = np.vstack([fp[:, [0, 1, 3]], fp[:, [1, 2, 4]], fp[:, [0, 2, 5]]])
    _, first = np.unique(e[:, 2], return_index=True)     # an edge point names its edge
    return e[first]


def move_points(solid: Tet10Mesh, prescribed: Mapping[int, np.ndarray], region_mask: np.ndarray,
                held: np.ndarray | None = None) -> Tet10Mesh:
    """New solid where the ``prescribed`` points move by their (3,) displacements (mm) and the
    other points of the region's elements follow by the pseudo-elastic solve.

    Contract:

    - points of no region element, and region points that also belong to an element outside
      the region (their other elements would be distorted), stay; prescribing one of them is a
      ``ValueError``;
    - points in ``held`` stay, unless prescribed (a prescribed move wins, as in 2-D);
    - the edge point of a boundary edge (an edge of a boundary facet of the region) whose two
      end points are prescribed and which is itself neither prescribed nor held moves by the
      mean of its ends' moves, so a boundary edge moved at its ends stays a consistent
      quadratic edge (its bow kept) instead of being left to the interior solve;
    - all other region points, boundary ones included, are free: a boundary that is neither
      prescribed nor held slides with the solve (hold it if it must stay).

    No move (empty ``prescribed``, or all zero) returns a solid with identical points. A rigid
    translation of all the region's boundary points translates every region point exactly
    (the solve reproduces rigid modes). Modulus per element: 1 / volume, ν = :data:`MOTION_NU`.
    The sparse system is solved directly (SuperLU).
    """
    region_mask = np.asarray(region_mask, bool)
    P = solid.n_points
    in_region = np.zeros(P, bool)
    in_region[solid.tets[region_mask].ravel()] = True
    other = np.zeros(P, bool)
    other[solid.tets[~region_mask].ravel()] = True
    stays = ~in_region | other
    is_held = np.zeros(P, bool)
    if held is not None:
        is_held[np.asarray(held, np.int64)] = True
    vals = np.zeros((P, 3))
    pres = np.zeros(P, bool)
    for i, d in prescribed.items():
        i = int(i)
        if stays[i]:
            raise ValueError(f"point {i} is not a point of the region alone: it cannot be moved")
        vals[i] = np.asarray(d, float).reshape(3)
        pres[i] = True
    if not np.any(vals):
        return with_points(solid, solid.points.copy())
    edges = boundary_edge_points(solid, region_mask)
    follow = pres[edges[:, 0]] & pres[edges[:, 1]] & ~pres[edges[:, 2]] & ~is_held[edges[:, 2]]
    e = edges[follow]
    vals[e[:, 2]] = 0.5 * (vals[e[:, 0]] + vals[e[:, 1]])
    pres[e[:, 2]] = True
    fixed = stays | pres | is_held
    free_pts = np.flatnonzero(~fixed)
    disp = vals.copy().ravel()
    if free_pts.size:
        E = np.where(region_mask, 1.0 / np.maximum(element_volumes(solid), 1e-300), 0.0)
        K = stiffness(solid, E, np.full(solid.n_elements, MOTION_NU)).tocsr()
        fr = solid.dofs(free_pts).ravel()
        fx = solid.dofs(np.flatnonzero(fixed)).ravel()
        rhs = -(K[fr][:, fx] @ disp[fx])
        disp[fr] = spla.spsolve(K[fr][:, fr].tocsc(), rhs)
    disp = disp.reshape(P, 3)
    disp[stays | (is_held & ~pres)] = 0.0
    return with_points(solid, solid.points + disp)
