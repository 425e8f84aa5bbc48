"""Mesh-quality measure: scaled Jacobian of quad8 elements."""

from __future__ import annotations

import numpy as np

from .element import REF_NODES, gauss_quad, shape
from .mesh import Mesh


def scaled_jacobian(mesh: Mesh, mask: np.ndarray | None = None) -> np.ndarray:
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


def check_quality(mesh: Mesh, region: str = "bone", threshold: float = 0.2) -> tuple[bool, float]:
    """(ok, worst scaled Jacobian) of the elements of ``region``."""
    sj = scaled_jacobian(mesh, mesh.region_mask(region))
    worst = float(sj.min()) if len(sj) else 1.0
    return worst >= threshold, worst
