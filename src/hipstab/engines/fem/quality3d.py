"""Mesh-quality measure of quadratic tetrahedra: the scaled Jacobian of tet10 elements.

The 3-D counterpart of :mod:`.quality` (quad8). At a point ξ of the reference tetrahedron
(vertices (0,0,0), (1,0,0), (0,1,0), (0,0,1)) let J = ∂x/∂ξ. For each corner c the three
reference edges out of c, ordered so that they form a right-handed frame A_c (det A_c = +1),
give the columns j_k = J a_k; the corner's scaled Jacobian is

    √2 · det(J A_c) / (|j_1| |j_2| |j_3|),

and an element's value is the minimum over the four corners and over the sample points (the
10 nodes and the 11 points of Keast's degree-4 rule, so the interior of a curved element is
seen too). Corner 0's frame is J itself: this is det J over the product of J's column norms;
taking all four corners makes the measure independent of the vertex numbering, and for a
straight-sided tetrahedron it is the usual (Knupp/Verdict) tet scaled Jacobian. The factor √2
normalises it: a regular straight-sided tetrahedron gives 1 (its three edges out of a corner
meet at 60°, det = a³/√2); a degenerate (flat) element gives 0, an inverted one < 0. Element
corners must be positively oriented (as :func:`~.solid3d.solid_from_tet10` makes them).
"""

from __future__ import annotations

import numpy as np

from .quality import check_quality
from .protocol import Tet10Mesh


_REF_NODES = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1],
                       [.5, 0, 0], [.5, .5, 0], [0, .5, 0], [0, 0, .5], [.5, 0, .5], [0, .5, .5]], float)
"""Reference nodes in scikit-fem's ``ElementTetP2`` order: vertices, edges 0-1, 1-2, 0-2, 0-3, 1-3, 2-3."""

_EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))


def _keast4() -> np.ndarray:
    """The 11 points of Keast's degree-4 rule on the reference tetrahedron."""
    a, b = 0.0714285714285714285, 0.785714285714285714
    c, d = 0.399403576166799219, 0.100596423833200785
    pts = [[0.25, 0.25, 0.25], [a, a, a], [b, a, a], [a, b, a], [a, a, b]]
    for p in ((c, c, d), (c, d, c), (d, c, c), (c, d, d), (d, c, d), (d, d, c)):
        pts.append(list(p))
    return np.array(pts)


SAMPLES = np.vstack([_REF_NODES, _keast4()])
"""Sample points (21, 3) of :func:`scaled_jacobian_of`: the 10 nodes, then 11 interior points."""


def shape_derivatives(xi: np.ndarray) -> np.ndarray:
    """Derivatives (Q, 10, 3) of the tet10 shape functions (scikit-fem order) at points (Q, 3)."""
    xi = np.asarray(xi, float)
    L = np.column_stack([1 - xi.sum(axis=1), xi])                  # barycentric (Q, 4)
    dL = np.array([[-1.0, -1.0, -1.0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    dN = np.empty((len(xi), 10, 3))
    for i in range(4):
        dN[:, i] = (4 * L[:, i:i + 1] - 1) * dL[i]
    for k, (i, j) in enumerate(_EDGES):
        dN[:, 4 + k] = 4 * (L[:, i:i + 1] * dL[j] + L[:, j:j + 1] * dL[i])
    return dN


def _corner_frames() -> np.ndarray:
    """(4, 3, 3): the reference edges out of each corner as columns, right-handed."""
    V = _REF_NODES[:4]
    frames = []
    for c in range(4):
        others = [o for o in range(4) if o != c]
        A = (V[others] - V[c]).T
        if np.linalg.det(A) < 0:
            A = A[:, [1, 0, 2]]
        frames.append(A)
    return np.array(frames)


_FRAMES = _corner_frames()
_DN = shape_derivatives(SAMPLES)


def scaled_jacobian_of(geom: np.ndarray) -> np.ndarray:
    """Scaled Jacobian (E,) of element geometries (E, 10, 3) (nodes in scikit-fem order):
    the minimum over :data:`SAMPLES` and the four corner frames (module docstring).

    >>> v = np.array([[1, 1, 1], [-1, 1, -1], [1, -1, -1], [-1, -1, 1]], float)   # regular
    >>> tet10 = np.vstack([v, [(v[i] + v[j]) / 2 for i, j in _EDGES]])
    >>> scaled_jacobian_of(tet10[None]).round(12).tolist()
    [1.0]
    """
    geom = np.asarray(geom, float)
    J = np.einsum("eai,qak->eqik", geom, _DN)                        # (E, Q, 3, 3)
    Jc = np.einsum("eqik,ckl->eqcil", J, _FRAMES)                    # (E, Q, 4, 3, 3)
    det = np.linalg.det(Jc)
    scale = np.prod(np.linalg.norm(Jc, axis=-2), axis=-1)           # column norms
    with np.errstate(invalid="ignore", divide="ignore"):
        sj = np.sqrt(2.0) * det / scale
    sj = np.where(scale > 0, sj, -np.inf)                            # a collapsed edge
    return sj.reshape(len(geom), -1).min(axis=1)


def scaled_jacobian3d(solid: Tet10Mesh, mask: np.ndarray | None = None) -> np.ndarray:
    """:func:`scaled_jacobian_of` of the elements of ``solid`` in ``mask`` (all by default)."""
    sel = np.ones(solid.n_elements, bool) if mask is None else np.asarray(mask, bool)
    return scaled_jacobian_of(solid.points[solid.tets[sel]])


def check_quality3d(solid: Tet10Mesh, region: str = "bone", threshold: float = 0.2) -> tuple[bool, float]:
    """(ok, worst scaled Jacobian) of the elements of ``region``; ok when worst ≥ ``threshold``
    (the 3-D :func:`~.quality.check_quality`)."""
    return check_quality(solid, region, threshold)
