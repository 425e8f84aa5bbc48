"""Reference quad8 element: shape functions from scikit-fem's ElementQuadS2 and Gauss rules.

scikit-fem supplies the serendipity basis (its local DOF order is VTK quad8 order: corners
counter-clockwise, then mid-edge nodes 0-1, 1-2, 2-3, 3-0) on the reference square [0, 1]^2.
Assembly itself is vectorised over elements in :mod:`hipstab.engines.fem.assembly`, because hipstab's
meshes carry their own per-element geometry (side plates keep their geometry while sharing the
bone's DOFs), which scikit-fem's mesh classes do not model.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from skfem import ElementQuadS2

NODES_PER_ELEMENT = 8
#: reference coordinates of the 8 nodes on [0, 1]^2 (VTK quad8 order)
REF_NODES = np.array(ElementQuadS2.doflocs, dtype=float)
#: local node triples (corner, mid, corner) of the four element edges
EDGES = np.array([[0, 4, 1], [1, 5, 2], [2, 6, 3], [3, 7, 0]])


def gauss_1d(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre points and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1.0) / 2.0, w / 2.0


@lru_cache(maxsize=8)
def gauss_quad(n: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Tensor Gauss rule on [0, 1]^2: points (G, 2) and weights (G,)."""
    x, w = gauss_1d(n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    W = np.outer(w, w)
    return np.column_stack([X.ravel(), Y.ravel()]), W.ravel()


def shape(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shape functions (P, 8) and reference gradients (P, 8, 2) at reference points (P, 2)."""
    el = ElementQuadS2()
    X = np.asarray(points, dtype=float).T
    N = np.empty((X.shape[1], 8))
    dN = np.empty((X.shape[1], 8, 2))
    for i in range(8):
        phi, dphi = el.lbasis(X, i)
        N[:, i] = phi
        dN[:, i, :] = np.asarray(dphi).T
    return N, dN


@lru_cache(maxsize=8)
def gauss_shape(n: int = 3):
    """Cached (points, weights, N, dN) of the n×n Gauss rule."""
    p, w = gauss_quad(n)
    N, dN = shape(p)
    return p, w, N, dN


def line_shape(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """3-node line (corner, mid, corner) shape functions and d/dxi on xi in [0, 1]."""
    t = 2.0 * np.asarray(xi) - 1.0
    N = np.column_stack([t * (t - 1) / 2, 1 - t**2, t * (t + 1) / 2])
    dN = np.column_stack([t - 0.5, -2 * t, t + 0.5]) * 2.0
    return N, dN
