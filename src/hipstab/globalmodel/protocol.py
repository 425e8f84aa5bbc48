"""The GlobalModel protocol and the value types a global model builds, for both dimensions.

Conventions: mm, N, MPa; x (or r) medial→lateral, y (or z) distal→proximal; compression < 0.
A 2-D geometry has a quad8 :class:`~hipstab.engines.fem.mesh.Mesh` (plane or axisymmetric),
node-to-node :class:`~hipstab.engines.contact.pairs.ContactPairs` and :class:`Surface` chains;
a 3-D one (capability ``"3d"``) a tet10 :class:`~hipstab.engines.fem.solid3d.Solid`,
:class:`~hipstab.engines.contact.cone.ConePairs` and
:class:`~hipstab.globalmodel.surface3d.Surface3D` facet sets. ``dim`` below is 2 or 3.
Regions: ``bone`` (remodels), ``stem`` (implant), ``plate`` (side plates: bone material, own
geometry, DOFs shared with the bone, never connected to the stem).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, Protocol, Union, runtime_checkable

import attrs
import numpy as np

from hipstab.config.materials import Material
from hipstab.engines.contact.cone import ConePairs
from hipstab.engines.contact.pairs import ContactPairs
from hipstab.engines.fem.mesh import Mesh
from hipstab.engines.fem.solid3d import Solid

from .surface import SURFACE_ROLES, SURFACE_SIDES, Surface, _arr
from .surface3d import Surface3D

__all__ = ["GlobalModel", "GlobalGeometry", "Interface", "Surface", "Surface3D", "SURFACE_ROLES",
           "SURFACE_SIDES", "MESH_LEVELS", "mesh_plan", "AnyMesh"]

AnyMesh = Union[Mesh, Solid]
"""A global model's mesh: the 2-D quad8 Mesh or the 3-D tet10 Solid."""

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


@attrs.frozen(eq=False)
class Interface:
    """Bone–stem interface: node pairs plus where each pair sits."""

    pairs: ContactPairs | ConePairs = attrs.field(metadata={"doc": "2-D ContactPairs, 3-D ConePairs"})
    side: np.ndarray = attrs.field(converter=_arr(str), metadata={
        "doc": "'medial' | 'lateral' per pair (3-D: also 'anterior' | 'posterior')"})
    s: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "1", "doc": "arc-length fraction from the proximal end"})

    def __len__(self) -> int:
        return len(self.side)


@attrs.frozen(eq=False)
class GlobalGeometry:
    """Everything a two-state analysis needs about one global model geometry (2-D or 3-D)."""

    mesh: AnyMesh = attrs.field(metadata={"doc": "2-D quad8 Mesh or 3-D tet10 Solid"})
    axisymmetric: bool
    materials: Mapping[str, Material] = attrs.field(metadata={"doc": "region name → material"})
    interface: Interface
    surfaces: Mapping[str, Surface | Surface3D] = attrs.field(metadata={"doc": "free remodeling surfaces by name "
                                                                "(a 3-D mesh: Surface3D facet sets)"})
    fixed_dofs: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={
        "doc": "DOFs with u = 0 (node × dim + component)"})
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

    Instances are frozen attrs classes whose fields are the geometry parameters (mm), each
    declared with :func:`hipstab.config.params.param` and its range. Optional abilities are
    declared in the class attribute ``capabilities``, a frozenset of names of
    :data:`hipstab.contract.GLOBAL_CAPABILITIES` (``"remesh"``, ``"remesh_surface_size"``,
    ``"slide_ends"``, ``"3d"``; none declared: an empty set), which the registry checks against
    the members when the plugin registers; core asks for the declaration, never the members.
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
        """Nodal forces (N_nodes, dim) in N of the peak-state external load."""
        ...

    def moved(self, geometry: GlobalGeometry,
              surface_node_displacements: Mapping[str, np.ndarray]) -> GlobalGeometry:
        """Geometry with surface nodes moved by (k, dim) mm arrays per surface name (3-D: rows
        in the order of the ``Surface3D``'s points).

        Optional keyword ``node_displacements`` (node → (dim,) mm): interface bone nodes moved
        as well; a model whose ``moved`` takes it declares the capability ``"slide_ends"``
        (``[remodeling] interface_ends = "slide"`` needs it)."""
        ...

    def metadata(self) -> dict[str, Any]:
        """Derived dimensions and other plain-JSON facts about the model."""
        ...

    # Optional, with its capability (not part of the runtime check): ``remeshed(geometry,
    # size_mm, refine=False) -> GlobalGeometry`` ("remesh"), the geometry with its bone meshed
    # anew from its current outline (raising ``hipstab.globalmodel.bone_remesh.RemeshError``
    # when it cannot be), for ``[run] remesh`` (docs/remeshing.md); its keyword
    # ``surface_size_mm`` (mm, the size on the remodeling surfaces at the bone top;
    # "remesh_surface_size") for ``[run] remesh_surface_size_mm``.
