"""What every finite-element mesh offers, whatever its dimension and element.

Two implementations: :class:`~.mesh.Mesh` (quad8, plane or axisymmetric, ``dim`` 2) and
:class:`~.solid3d.Solid` (tet10, ``dim`` 3). Code above the engines works on this protocol;
what differs by element lives in the sibling modules of each (``quality``/``quality3d``,
``motion``/``motion3d``, ``assembly``/``assembly3d``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, Protocol, runtime_checkable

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


class Quad8Mesh(FEMesh, Protocol):
    """A quad8 mesh as its operators (:mod:`.assembly`, :mod:`.quality`, :mod:`.motion`,
    :mod:`.recovery`) use it; :class:`~.mesh.Mesh` is one."""

    elements: np.ndarray
    """(E, 8) node indices, VTK quad8 order, counter-clockwise."""
    geom: np.ndarray
    """(E, 8, 2) element geometry (mm)."""
    thickness: np.ndarray
    """(E,) out-of-plane thickness (mm)."""
    own_geometry: np.ndarray
    """(E,) bool: geometry independent of node motion."""
    region: np.ndarray
    """(E,) region number."""


class Tet10Mesh(FEMesh, Protocol):
    """A tet10 mesh as its operators (:mod:`.assembly3d`, :mod:`.quality3d`, :mod:`.motion3d`)
    use it; :class:`~.solid3d.Solid` is one."""

    mesh: Any
    """The scikit-fem ``MeshTet2``."""
    points: np.ndarray
    """(P, 3) P2 points (mm)."""
    tets: np.ndarray
    """(E, 10) point numbers, scikit-fem's local order."""
    region: np.ndarray
    """(E,) region number."""

    @property
    def n_points(self) -> int: ...

    @property
    def n_dofs(self) -> int: ...

    def dofs(self, points: np.ndarray) -> np.ndarray:
        """(k, 3) interleaved DOFs of the given points."""
