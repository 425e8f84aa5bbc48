"""A 2-D remodeling surface and what every remodeling surface declares: its role and side
(the 3-D :class:`~.surface3d.Surface3D` shares these)."""

from __future__ import annotations

import attrs
import numpy as np


def _arr(dtype):
    return lambda a: np.asarray(a, dtype=dtype)


SURFACE_ROLES = {
    "periosteal": "outer bone surface; frozen when the case sets [remodeling] periosteal = false",
    "endosteal": "inner (canal) bone surface below the stem",
    "calcar": "proximal medial bone top: calcar_resorption_mm2",
    "lateral_corner": "proximal lateral bone corner: lateral_corner_resorption_mm2",
    "free": "any other free bone surface that remodels",
}
"""What a global model's remodeling surface is for core (metrics, case switches), by role;
core never looks a surface up by its name."""

SURFACE_SIDES = ("medial", "lateral", "both")


def _role_ok(instance, attribute, value):
    if value not in SURFACE_ROLES:
        raise ValueError(f"surface {instance.name!r}: role must be one of "
                         f"{', '.join(SURFACE_ROLES)}, got {value!r}")


@attrs.frozen(eq=False)
class Surface:
    """A remodeling surface: ordered bone nodes (bone on the left), outward unit normals,
    its role (:data:`SURFACE_ROLES`) and the side it lies on (medial | lateral | both)."""

    name: str
    nodes: np.ndarray = attrs.field(converter=_arr(np.int64))
    normals: np.ndarray = attrs.field(converter=_arr(float))
    role: str = attrs.field(default="free", validator=_role_ok)
    side: str = attrs.field(default="both", validator=attrs.validators.in_(SURFACE_SIDES))

    @property
    def points(self) -> np.ndarray:
        """The surface's mesh point numbers, as a 3-D ``Surface3D`` names them: its ``nodes``."""
        return self.nodes
