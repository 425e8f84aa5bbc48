"""Isotropic linear-elastic materials (docs/spec.md §1). E in MPa, ν dimensionless."""

from __future__ import annotations

import attrs

from hipstab.config.params import param


@attrs.frozen
class Material:
    """An isotropic linear-elastic material."""

    E_MPa: float = param(18000.0, "MPa", "Young's modulus", gt=0, le=1e6)
    nu: float = param(0.28, "1", "Poisson's ratio", gt=-1.0, lt=0.5)


BUILTIN_MATERIALS: dict[str, Material] = {
    "bone": Material(18000.0, 0.28),
    "steel": Material(200000.0, 0.29),
    "titanium": Material(110000.0, 0.29),
}
"""Bone, and the three stem materials of the dissertation ("bone" = iso-elastic stem)."""

BONE = BUILTIN_MATERIALS["bone"]
