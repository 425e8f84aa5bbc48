"""The one module a plugin imports (docs/spec.md §9.1): the hook marker, the protocols, ``param``, the
value types, the base class of local models and the helpers the built-in plugins build with.

Everything here is re-exported from the module that defines it (``hipstab.hookspecs.hookimpl``,
``hipstab.config.params.param``, ``hipstab.protocols.LocalInterfaceModel``,
``hipstab.local.model.LocalModelBase`` … stay importable from there); a plugin that imports
only this module keeps working when core moves its modules. Importing it loads the BEM and FEM
engines and the value types, not the feedback loop, databases, runs or the CLI.

Sections (lengths mm, stresses MPa, forces N):

- **Hooks**: :data:`hookimpl`, :data:`API_VERSION` (declare ``HIPSTAB_API_VERSION = API_VERSION``).
- **Parameters**: :func:`param` (default, unit, doc, and a range ``gt``/``ge``/``lt``/``le`` or
  ``unbounded=True``), :class:`Material`, :data:`BONE`.
- **Local models**: :class:`LocalInterfaceModel`, :data:`OPTIONAL_LOCAL_MEMBERS`,
  :class:`LocalModelBase`, :class:`CellSegment`, :class:`MeshPlan`, :func:`select_plans`,
  :func:`scaled_plans`, :func:`front_segments`, :func:`element_curves`, :func:`wall_condition`,
  :data:`WALLS`, the BEM curves :class:`Line`, :class:`Arc` and conditions :class:`Free`,
  :class:`Fixed`, :class:`Roller`, :class:`NormalStress`, :class:`Traction`,
  :class:`Displacement`; :func:`wedge_s_max` (eq. 7).
- **Global models, both dimensions**: :class:`GlobalModel`, :data:`GLOBAL_CAPABILITIES` (what a
  model declares in ``capabilities``), :class:`GlobalGeometry`, :class:`Interface`,
  :func:`mesh_plan`, :data:`MESH_LEVELS`, :data:`SURFACE_ROLES`, :data:`SURFACE_SIDES`.
- **2-D global models**: :class:`Mesh`, :class:`MeshBuilder`, :func:`graded`,
  :class:`ContactPairs`, :class:`Surface`, :func:`make_surface`, :func:`side_pairs`,
  :func:`interface_from_sides`, :func:`move_surfaces`, :func:`traction_load` (edges, (N, 2));
  remeshing (capability ``remesh``): :class:`Chain`, :func:`edge_chain`, :func:`remesh_bone`,
  :class:`RemeshError`.
- **3-D global models** (capability ``3d``): :class:`Solid`, :func:`gmsh_model`,
  :func:`read_tet10`, :class:`ConePairs`, :class:`Surface3D`, :func:`make_surface3d`,
  :func:`renormalised`, :func:`move_points`, :func:`scaled_jacobian3d`, and on a solid's facets
  :func:`boundary_facets`, :func:`element_boundary_facets`, :func:`facet_points`,
  :func:`point_normals`, :func:`facet_area_weights`, :func:`traction_load3d` (facets, (3P,)).
  One module for both dimensions, as the specification has it; the one 3-D helper whose name
  a 2-D one already has carries the suffix ``3d`` that the 3-D names of core already use.

>>> from hipstab.plugin import LocalModelBase, hookimpl, param
>>> import hipstab.local.model, hipstab.hookspecs
>>> LocalModelBase is hipstab.local.model.LocalModelBase and hookimpl is hipstab.hookspecs.hookimpl
True
"""

from __future__ import annotations

from hipstab.config.materials import BONE, Material
from hipstab.config.params import param
from hipstab.contract import GLOBAL_CAPABILITIES
from hipstab.engines.bem import Arc, Displacement, Fixed, Free, Line, NormalStress, Roller, Traction
from hipstab.engines.contact.cone import ConePairs
from hipstab.engines.contact.pairs import ContactPairs
from hipstab.engines.fem.assembly import traction_load
from hipstab.engines.fem.gmsh3d import gmsh_model, read_tet10
from hipstab.engines.fem.mesh import Mesh, MeshBuilder, graded
from hipstab.engines.fem.motion3d import move_points
from hipstab.engines.fem.quality3d import scaled_jacobian3d
from hipstab.engines.fem.solid3d import (Solid, boundary_facets, element_boundary_facets, facet_area_weights,
                                         facet_points, point_normals)
from hipstab.engines.fem.solid3d import traction_load as traction_load3d
from hipstab.globalmodel.bone_remesh import Chain, RemeshError, edge_chain, remesh_bone
from hipstab.globalmodel.geometry import interface_from_sides, make_surface, move_surfaces, side_pairs
from hipstab.globalmodel.protocol import (MESH_LEVELS, SURFACE_ROLES, SURFACE_SIDES, GlobalGeometry, GlobalModel,
                                          Interface, Surface, mesh_plan)
from hipstab.globalmodel.surface3d import Surface3D, make_surface3d, renormalised
from hipstab.hookspecs import API_VERSION, hookimpl
from hipstab.local import WALLS
from hipstab.local.front import element_curves
from hipstab.local.model import LocalModelBase, front_segments, scaled_plans, wall_condition
from hipstab.protocols import OPTIONAL_LOCAL_MEMBERS, CellSegment, LocalInterfaceModel, MeshPlan, select_plans
from hipstab.science.friction import wedge_s_max

__all__ = [
    # hooks and parameters
    "hookimpl", "API_VERSION", "param", "Material", "BONE",
    # local models
    "LocalInterfaceModel", "OPTIONAL_LOCAL_MEMBERS", "LocalModelBase", "CellSegment", "MeshPlan",
    "select_plans", "scaled_plans", "front_segments", "element_curves", "wall_condition", "WALLS",
    "Line", "Arc", "Free", "Fixed", "Roller", "NormalStress", "Traction", "Displacement", "wedge_s_max",
    # global models, both dimensions
    "GlobalModel", "GLOBAL_CAPABILITIES", "GlobalGeometry", "Interface", "mesh_plan", "MESH_LEVELS",
    "SURFACE_ROLES", "SURFACE_SIDES",
    # 2-D global models
    "Mesh", "MeshBuilder", "graded", "ContactPairs", "Surface", "make_surface", "side_pairs",
    "interface_from_sides", "move_surfaces", "traction_load", "Chain", "edge_chain", "remesh_bone",
    "RemeshError",
    # 3-D global models
    "Solid", "gmsh_model", "read_tet10", "ConePairs", "Surface3D", "make_surface3d", "renormalised",
    "move_points", "scaled_jacobian3d", "boundary_facets", "element_boundary_facets", "facet_points",
    "point_normals", "facet_area_weights", "traction_load3d",
]
