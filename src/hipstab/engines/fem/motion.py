"""Mesh motion: interior nodes of a region follow prescribed boundary-node displacements.

The displacement field is the solution of a pseudo-elastic problem on the region (ν = 0.3,
modulus ∝ 1/element area so that small elements deform least), a standard smooth extension.
"""

from __future__ import annotations

from collections.abc import Mapping
import numpy as np

from .assembly import kinematics, stiffness
from .element import gauss_shape
from .solve import solve_linear
from .protocol import Quad8Mesh



def move_nodes(mesh: Quad8Mesh, prescribed: Mapping[int, np.ndarray], region_mask: np.ndarray,
               held: np.ndarray | None = None) -> Quad8Mesh:
    """New mesh where ``prescribed`` nodes move by the given (2,) displacements (mm).

    Nodes in ``held`` and nodes outside the region stay; other nodes of the region follow.
    """
    region_mask = np.asarray(region_mask, bool)
    _, w, _, dN = gauss_shape(3)
    det, _ = kinematics(mesh.geom, dN)
    area = (det * w).sum(axis=1)
    E = np.where(region_mask, 1.0 / np.maximum(area, 1e-12), 1.0)
    K = stiffness(mesh, E, np.full(mesh.n_elements, 0.3), axisym=False, mask=region_mask)
    n = mesh.n_nodes
    in_region = np.zeros(n, bool)
    in_region[mesh.elements[region_mask].ravel()] = True
    fixed_nodes = set(np.flatnonzero(~in_region).tolist())
    if held is not None:
        fixed_nodes |= set(np.asarray(held, dtype=np.int64).tolist())
    vals = np.zeros((n, 2))
    for i, d in prescribed.items():
        vals[int(i)] = d
        fixed_nodes.add(int(i))
    fixed_nodes = np.array(sorted(fixed_nodes), dtype=np.int64)
    fixed = np.concatenate([2 * fixed_nodes, 2 * fixed_nodes + 1])
    disp = solve_linear(K, np.zeros(2 * n), fixed, vals.ravel()[fixed])
    return mesh.with_nodes(mesh.nodes + disp.reshape(-1, 2))
