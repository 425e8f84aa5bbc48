"""Operators of a tet10 :class:`~.solid3d.Solid` that need no mesh motion: the stiffness
matrix and the boundary facets with their points (what :mod:`.motion3d` builds on)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTetP2
from skfem.refdom import RefTet
from .protocol import Tet10Mesh



def lame(E, nu):
    """Lamé parameters (λ, μ) in MPa."""
    E, nu = np.asarray(E, float), np.asarray(nu, float)
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def stiffness(solid: Tet10Mesh, E: np.ndarray, nu: np.ndarray, intorder: int = 3) -> sp.csr_matrix:
    """Global stiffness (3P × 3P, N/mm, interleaved DOFs) from per-element E (MPa) and ν.

    The scalar P2 basis gradients and quadrature weights come from scikit-fem; the element
    matrices Kₑ[(a,i),(b,j)] = Σ_q w (λ ∂_i N_a ∂_j N_b + μ (∂_j N_a ∂_i N_b + δ_ij ∇N_a·∇N_b))
    are formed as one batched product (several times faster than a generic form). With the
    default ``intorder = 3`` the patch test is exact on curved elements too (∇N·det J is cubic).
    """
    ne = solid.mesh.nelements
    basis = Basis(solid.mesh, ElementTetP2(), intorder=intorder)
    G = np.stack([basis.basis[a][0].grad for a in range(10)])        # (10, 3, E, Q)
    G = G.transpose(2, 3, 0, 1).reshape(ne, -1, 30)                 # (E, Q, 30): x = 3a + i
    w = np.asarray(basis.dx)                                          # (E, Q)
    M1 = np.matmul((G * w[..., None]).transpose(0, 2, 1), G).reshape(ne, 10, 3, 10, 3)
    lam, mu = lame(np.broadcast_to(E, (ne,)), np.broadcast_to(nu, (ne,)))
    tr = np.einsum("eakbk->eab", M1)
    Ke = lam[:, None, None, None, None] * M1 + mu[:, None, None, None, None] * (
        M1.transpose(0, 1, 4, 3, 2) + tr[:, :, None, :, None] * np.eye(3)[None, None, :, None, :])
    dofs = (3 * solid.tets[:, :, None] + np.arange(3)).reshape(ne, 30)
    rows = np.repeat(dofs, 30, axis=1).ravel()
    cols = np.tile(dofs, (1, 30)).ravel()
    n = solid.n_dofs
    return sp.csr_matrix((Ke.reshape(-1), (rows, cols)), shape=(n, n))


def boundary_facets(solid: Tet10Mesh, points: np.ndarray) -> np.ndarray:
    """Boundary facets (indices into ``mesh.facets``) whose three vertices are all in ``points``."""
    inset = np.zeros(solid.n_points, bool)
    inset[np.asarray(points, np.int64)] = True
    bf = solid.mesh.boundary_facets()
    return bf[inset[solid.mesh.facets[:, bf]].all(axis=0)]


def element_boundary_facets(solid: Tet10Mesh, mask: np.ndarray | None = None) -> np.ndarray:
    """Boundary facets (indices into ``mesh.facets``) of the elements in ``mask`` (E,) bool,
    all elements by default (e.g. a region's outer surface: ``solid.region_mask("bone")``)."""
    bf = solid.mesh.boundary_facets()
    return bf if mask is None else bf[np.asarray(mask, bool)[solid.mesh.f2t[0, bf]]]


def facet_points(solid: Tet10Mesh, facets: np.ndarray) -> np.ndarray:
    """(F, 6) points of each quadratic facet: its 3 vertices, then the points on its edges
    (vertex pairs 0-1, 1-2, 0-2)."""
    v = solid.mesh.facets[:, np.asarray(facets)].T.astype(np.int64)   # (F, 3) vertices
    P = solid.n_points
    ed = np.asarray(RefTet.edges)
    a = solid.tets[:, ed[:, 0]].ravel()
    b = solid.tets[:, ed[:, 1]].ravel()
    mid = solid.tets[:, 4:].ravel()
    key = np.minimum(a, b) * P + np.maximum(a, b)
    key, first = np.unique(key, return_index=True)
    mid = mid[first]

    def lookup(x, y):
        kk = np.minimum(x, y) * P + np.maximum(x, y)
        return mid[np.searchsorted(key, kk)]

    return np.column_stack([v, lookup(v[:, 0], v[:, 1]), lookup(v[:, 1], v[:, 2]), lookup(v[:, 0], v[:, 2])])
