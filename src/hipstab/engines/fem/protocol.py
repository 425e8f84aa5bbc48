"""What every finite-element mesh offers, whatever its dimension and element.

Two implementations: :class:`~.mesh.Mesh` (quad8, plane or axisymmetric, ``dim`` 2) and
:class:`~.solid3d.Solid` (tet10, ``dim`` 3). Code above the engines works on this protocol;
what differs by element lives in the sibling modules of each (``quality``/``quality3d``,
``motion``/``motion3d``, ``assembly``/``assembly3d``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class FEMesh(Protocol):
    """A mesh of one element type with named element regions."""

    dim: ClassVar[int]
    """Space dimension: 2 (quad8) or 3 (tet10)."""
    element: ClassVar[str]
    """Element type: ``"quad8"`` or ``"tet10"``."""
    vtk_cell: ClassVar[str]
    """meshio's name of the element: ``"quad8"`` or ``"tetra10"``."""

    @property
    def nodes(self) -> np.ndarray:
        """(N, dim) node coordinates (mm)."""

    @property
    def connectivity(self) -> np.ndarray:
        """(E, nodes per element) node indices, in VTK's order of ``element``."""

    @property
    def n_nodes(self) -> int: ...

    @property
    def n_elements(self) -> int: ...

    @property
    def region_names(self) -> tuple[str, ...]: ...

    def region_mask(self, name: str) -> np.ndarray:
        """(E,) bool: the elements of region ``name``."""

    def region_nodes(self, name: str) -> np.ndarray:
        """Sorted node indices of region ``name``'s elements."""

    def scaled_jacobian(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Worst scaled Jacobian per element in ``mask`` (1 = ideal, ≤ 0 = invalid)."""

    def with_nodes(self, nodes: np.ndarray) -> FEMesh:
        """Copy with the nodes at ``nodes`` (N, dim), connectivity kept."""

    def moved(self, prescribed: Mapping[int, np.ndarray], region_mask: np.ndarray,
              held: np.ndarray | None = None) -> FEMesh:
        """Copy where ``prescribed`` nodes move by their (dim,) displacements (mm), ``held``
        nodes and nodes outside the region stay, and the region's other nodes follow by a
        pseudo-elastic solve."""
