"""Mesh-quality measures of quad8 elements: the scaled Jacobian, and the edge ratio that sees
a mid node sliding along its edge (which the scaled Jacobian does not, until it folds)."""

from __future__ import annotations

import numpy as np

from .element import REF_NODES, gauss_quad, shape
from .protocol import FEMesh, Quad8Mesh



def scaled_jacobian(mesh: Quad8Mesh, mask: np.ndarray | None = None) -> np.ndarray:
    """Minimum scaled Jacobian det J / (|∂x/∂ξ| |∂x/∂η|) per element (1 = rectangle, ≤ 0 = invalid).

    Sampled at the 8 nodes and the 3×3 Gauss points.
    """
    sel = np.ones(mesh.n_elements, bool) if mask is None else np.asarray(mask, bool)
    return scaled_jacobian_of(mesh.geom[sel])


def scaled_jacobian_of(geom: np.ndarray) -> np.ndarray:
    """:func:`scaled_jacobian` of element geometries (E, 8, 2)."""
    pts = np.vstack([REF_NODES, gauss_quad(3)[0]])
    _, dN = shape(pts)
    J = np.einsum("eai,pak->epik", geom, dN)
    det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
    scale = np.linalg.norm(J[..., :, 0], axis=-1) * np.linalg.norm(J[..., :, 1], axis=-1)
    return (det / scale).min(axis=1)


EDGES = ((0, 1, 4), (1, 2, 5), (2, 3, 6), (3, 0, 7))
"""Each quad8 edge as (corner, corner, mid node)."""


def edge_ratio_of(geom: np.ndarray) -> np.ndarray:
    """Per element (E, 8, 2), the smallest over its edges of min(4a − 1, 3 − 4a), a the mid
    node's place along the chord (projected; 0 and 1 at the corners): 1 with the mid node
    halfway, 0 at a quarter (the edge's tangent vanishes at the nearer corner: one step
    further and the element folds there), < 0 beyond.

    The scaled Jacobian normalises each point's Jacobian by its own column lengths, so a
    mid node creeping toward a corner leaves it near its old value until the fold;
    this ratio falls steadily instead.

    >>> sq = np.array([[[0, 0], [2, 0], [2, 2], [0, 2], [1, 0], [2, 1], [1, 2], [0, 1]]], float)
    >>> edge_ratio_of(sq).tolist()
    [1.0]
    >>> sq[0, 4] = [0.5, 0]  # the bottom edge's mid node at a quarter
    >>> edge_ratio_of(sq).round(12).tolist()
    [0.0]
    """
    out = np.full(len(geom), np.inf)
    for i, j, m in EDGES:
        chord = geom[:, j] - geom[:, i]
        a = np.einsum("ek,ek->e", geom[:, m] - geom[:, i], chord) / np.einsum("ek,ek->e", chord, chord)
        out = np.minimum(out, np.minimum(4.0 * a - 1.0, 3.0 - 4.0 * a))
    return out


def remesh_quality(mesh: Quad8Mesh, region: str = "bone", worst_scaled: float | None = None) -> float:
    """The worst of the scaled Jacobian and the edge ratio over ``region``'s elements: what
    decides when a remeshing run remeshes (docs/remeshing.md). ``worst_scaled``: the worst
    scaled Jacobian when the caller has it (:func:`check_quality`'s), not computed again."""
    geom = mesh.geom[mesh.region_mask(region)]
    if not len(geom):
        return 1.0
    if worst_scaled is None:
        worst_scaled = scaled_jacobian_of(geom).min()
    return float(min(worst_scaled, edge_ratio_of(geom).min()))


def check_quality(mesh: FEMesh, region: str = "bone", threshold: float = 0.2) -> tuple[bool, float]:
    """(ok, worst scaled Jacobian) of the elements of ``region`` of any mesh (its own
    :meth:`~.protocol.FEMesh.scaled_jacobian`: quad8 here, tet10 by :mod:`.quality3d`, 1 for a
    rectangle or a regular tetrahedron); ok when worst ≥ ``threshold``."""
    sj = mesh.scaled_jacobian(mesh.region_mask(region))
    worst = float(sj.min()) if len(sj) else 1.0
    return worst >= threshold, worst
