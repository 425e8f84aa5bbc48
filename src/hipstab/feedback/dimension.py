"""The feedback loop's steps that depend on the mesh's dimension, behind one interface.

:class:`LoopDimension` is what the loop (:mod:`.iteration`, :mod:`.run`) asks of a dimension;
:mod:`.iteration2d` (quad8: plane and axisymmetric) and :mod:`.iteration3d` (tet10) implement it
as modules, and :func:`of` picks one by the mesh's element — the loop itself has no branch on
the dimension.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from . import iteration2d, iteration3d


class LoopDimension(Protocol):
    """What differs between the 2-D and the 3-D loop (each member documented in both
    implementations)."""

    def check_options(self, case, stimulus, file: str = "<case>") -> None:
        """Raise ``InputError`` for a case option or stimulus this dimension does not have."""

    def initial_quality(self, geometry, region: str = "bone") -> Any:
        """The reference :meth:`quality` compares against (None: an absolute gate)."""

    def quality(self, mesh, reference, threshold: float, region: str = "bone") -> tuple[bool, float, str]:
        """(ok, worst scaled Jacobian, reason) of the moved bone mesh."""

    def warm_start(self, result) -> Any:
        """What the next iteration's contact solve starts from (None: the rest state)."""

    def interface_stimulus(self, stimulus, factor: float, geometry, result) -> np.ndarray:
        """S (m,) at the interface sites from the analysis' peak − rest amplitudes."""

    def free_moves(self, geometry, u_free: dict[str, np.ndarray], dt: float,
                   offset_corners: bool = False) -> dict[str, np.ndarray]:
        """Each remodeling surface's (k, dim) point displacements (mm) for rates × Δt."""

    def end_zones(self, side, s, xy, end_zone_mm: float) -> Any:
        """The interface end-zone map of the sites."""

    def iteration_metrics(self, ctx, geometry0, geometry_after, rec) -> dict:
        """The per-iteration metrics of a record (bone change, interface resorption, …)."""


def of(geometry) -> LoopDimension:
    """The implementation for ``geometry``'s mesh element (``"quad8"`` or ``"tet10"``)."""
    return _BY_ELEMENT[geometry.mesh.element]


_BY_ELEMENT: dict[str, LoopDimension] = {"quad8": iteration2d, "tet10": iteration3d}
