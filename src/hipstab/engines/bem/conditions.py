"""Boundary conditions of a segment, expressed in its local normal/tangential frame.

The local frame at a boundary point is (n, t): ``n`` the outward normal, ``t`` the unit tangent
in the direction of travel (the domain lies on the left, so ``n = (t_y, −t_x)``).  Each
condition fixes, for each local component, either the displacement (mm) or the traction (MPa).
"""

from __future__ import annotations

import attrs
import numpy as np

__all__ = ["Traction", "NormalStress", "Displacement", "Roller", "Fixed", "Free", "BoundaryCondition"]


def _local(vec, normals, tangents):
    v = np.asarray(vec, float)
    return np.stack([normals @ v, tangents @ v], -1)


@attrs.frozen
class Traction:
    """Prescribed traction vector ``(tx, ty)`` in global x/y components (MPa)."""

    tx: float = attrs.field(converter=float, metadata={"unit": "MPa"})
    ty: float = attrs.field(converter=float, metadata={"unit": "MPa"})

    def local(self, normals, tangents):
        """Return ``(u_known, values)``, both (n, 2) in (normal, tangential) order."""
        return np.zeros(normals.shape, bool), _local((self.tx, self.ty), normals, tangents)


@attrs.frozen
class NormalStress:
    """Uniform normal stress ``sigma`` (MPa): traction = sigma · outward normal.

    Negative ``sigma`` is a pressure pushing on the boundary.
    """

    sigma: float = attrs.field(converter=float, metadata={"unit": "MPa"})

    def local(self, normals, tangents):
        """Return ``(u_known, values)``, both (n, 2) in (normal, tangential) order."""
        values = np.zeros(normals.shape)
        values[:, 0] = self.sigma
        return np.zeros(normals.shape, bool), values


@attrs.frozen
class Displacement:
    """Prescribed displacement ``(ux, uy)`` in global x/y components (mm)."""

    ux: float = attrs.field(converter=float, metadata={"unit": "mm"})
    uy: float = attrs.field(converter=float, metadata={"unit": "mm"})

    def local(self, normals, tangents):
        """Return ``(u_known, values)``, both (n, 2) in (normal, tangential) order."""
        return np.ones(normals.shape, bool), _local((self.ux, self.uy), normals, tangents)


@attrs.frozen
class Roller:
    """Frictionless support or symmetry line: u_n = 0, t_t = 0."""

    def local(self, normals, tangents):
        """Return ``(u_known, values)``, both (n, 2) in (normal, tangential) order."""
        known = np.zeros(normals.shape, bool)
        known[:, 0] = True
        return known, np.zeros(normals.shape)


@attrs.frozen
class Fixed:
    """Clamped (bonded) boundary: u = 0."""

    def local(self, normals, tangents):
        """Return ``(u_known, values)``, both (n, 2) in (normal, tangential) order."""
        return np.ones(normals.shape, bool), np.zeros(normals.shape)


@attrs.frozen
class Free:
    """Traction-free boundary: t = 0."""

    def local(self, normals, tangents):
        """Return ``(u_known, values)``, both (n, 2) in (normal, tangential) order."""
        return np.zeros(normals.shape, bool), np.zeros(normals.shape)


BoundaryCondition = Traction | NormalStress | Displacement | Roller | Fixed | Free
