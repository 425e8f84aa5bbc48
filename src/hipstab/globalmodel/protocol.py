"""The GlobalModel protocol and the value types a global model builds.

Conventions: mm, N, MPa; x (or r) medial→lateral, y (or z) distal→proximal; compression < 0.
Regions: ``bone`` (remodels), ``stem`` (implant), ``plate`` (side plates: bone material, own
geometry, DOFs shared with the bone, never connected to the stem).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, Protocol, runtime_checkable

import attrs
import numpy as np

from hipstab.engines.contact.pairs import ContactPairs
from hipstab.config.materials import Material
from hipstab.engines.fem.mesh import Mesh

MESH_LEVELS = ("coarse", "default", "fine")


def mesh_plan(plans: Mapping[str, Mapping[str, int]], mesh_level: str,
              mesh_counts: Mapping[str, int] | None = None) -> dict[str, int]:
    """The element counts of ``mesh_level`` with the explicit ``mesh_counts`` applied.

    >>> mesh_plan({"default": {"a": 2, "b": 3}}, "default", {"b": 5})
    {'a': 2, 'b': 5}
    """
    if mesh_level not in MESH_LEVELS:
        raise ValueError(f"mesh_level must be one of {MESH_LEVELS}, got {mesh_level!r}")
    plan = dict(plans[mesh_level])
    for name, count in (mesh_counts or {}).items():
        if name not in plan:
            raise ValueError(f"unknown mesh count {name!r} (known: {', '.join(plan)})")
        least = 0 if plan[name] == 0 else 1   # 0 in the plan: an optional zone, 0 = none
        if int(count) != count or count < least:
            raise ValueError(f"mesh count {name} must be a whole number >= {least}, got {count}")
        plan[name] = int(count)
    return plan


def _arr(dtype):
    return lambda a: np.asarray(a, dtype=dtype)


@attrs.frozen(eq=False)
class Interface:
    """Bone–stem interface: node pairs plus where each pair sits."""

    pairs: ContactPairs
    side: np.ndarray = attrs.field(converter=_arr(str), metadata={"doc": "'medial' | 'lateral' per pair"})
    s: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "1", "doc": "arc-length fraction from the proximal end"})

    def __len__(self) -> int:
        return len(self.side)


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


@attrs.frozen(eq=False)
class GlobalGeometry:
    """Everything a two-state analysis needs about one global model geometry."""

    mesh: Mesh
    axisymmetric: bool
    materials: Mapping[str, Material] = attrs.field(metadata={"doc": "region name → material"})
    interface: Interface
    surfaces: Mapping[str, Surface] = attrs.field(metadata={"doc": "free remodeling surfaces by name "
                                                                "(a 3-D mesh: Surface3D facet sets)"})
    fixed_dofs: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "DOFs with u = 0"})
    load_sets: Mapping[str, np.ndarray] = attrs.field(factory=dict, metadata={"doc": "named ordered node sets (loads, supports)"})
    info: Mapping[str, Any] = attrs.field(factory=dict, metadata={"doc": "dimensions, element counts"})

    def surfaces_with_role(self, role: str) -> dict[str, Surface]:
        """The surfaces of ``role`` by name (in the model's order)."""
        return {k: s for k, s in self.surfaces.items() if s.role == role}

    def element_materials(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-element E (MPa) and ν from the region materials."""
        E = np.empty(self.mesh.n_elements)
        nu = np.empty(self.mesh.n_elements)
        for name in self.mesh.region_names:
            mat = self.materials[name]
            msk = self.mesh.region_mask(name)
            E[msk], nu[msk] = mat.E_MPa, mat.nu
        return E, nu


@runtime_checkable
class GlobalModel(Protocol):
    """A global (cm-scale) FEM model of bone, stem and interface.

    Instances are frozen attrs classes whose fields are the geometry parameters (mm).
    """

    name: ClassVar[str]
    version: ClassVar[str]
    mesh_count_names: ClassVar[tuple[str, ...]]
    """Names of the element counts a case may set in ``[global.mesh_counts]``."""

    def build(self, mesh_level: str, implant: Material,
              mesh_counts: Mapping[str, int] | None = None) -> GlobalGeometry:
        """Mesh, regions, interface pairs, surfaces (each with a role of
        :data:`SURFACE_ROLES` and a side) and supports for ``mesh_level``; entries of
        ``mesh_counts`` (names from ``mesh_count_names``) replace the level's element counts."""
        ...

    def loads(self, geometry: GlobalGeometry, **load_kwargs: float) -> np.ndarray:
        """Nodal forces (N_nodes, 2) in N of the peak-state external load."""
        ...

    def moved(self, geometry: GlobalGeometry,
              surface_node_displacements: Mapping[str, np.ndarray]) -> GlobalGeometry:
        """Geometry with surface nodes moved by (k, 2) mm arrays per surface name ((k, 3) for a
        3-D geometry, rows in the order of the ``Surface3D``'s points).

        Optional keyword ``node_displacements`` (node → (2,) mm): interface bone nodes moved
        as well (needed for ``[remodeling] interface_ends = "slide"``, which a model whose
        ``moved`` lacks it is refused)."""
        ...

    def metadata(self) -> dict[str, Any]:
        """Derived dimensions and other plain-JSON facts about the model."""
        ...

    # Optional (not part of the runtime check): ``remeshed(geometry, size_mm, refine=False)
    # -> GlobalGeometry``, the geometry with its bone meshed anew from its current outline
    # (raising ``hipstab.globalmodel.bone_remesh.RemeshError`` when it cannot be); a model
    # that has it can run with ``[run] remesh`` (docs/remeshing.md), and one whose
    # ``remeshed`` also takes ``surface_size_mm`` (mm, the size on its remodeling surfaces
    # at the bone top) with ``[run] remesh_surface_size_mm``.
