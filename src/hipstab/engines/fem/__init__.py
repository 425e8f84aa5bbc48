"""Finite-element engine: quad8 plane strain (with thickness) and axisymmetric elasticity.

Small modules: :mod:`.mesh` (structured blocks), :mod:`.element` (scikit-fem ElementQuadS2
basis, Gauss rules), :mod:`.assembly` (stiffness, loads), :mod:`.solve` (sparse direct),
:mod:`.recovery` (nodal stress within one region), :mod:`.quality` (scaled Jacobian),
:mod:`.motion` (mesh motion).
"""

from .assembly import boundary_edges, edge_weights, pressure_load, stiffness, traction_load
from .material import elasticity
from .mesh import Mesh, MeshBuilder, block, graded
from .motion import move_nodes
from .quality import check_quality, scaled_jacobian
from .recovery import NodalFields, nodal_fields, rotate
from .solve import free_dofs, solve_linear

__all__ = ["elasticity", "Mesh", "MeshBuilder", "block",
           "graded", "stiffness", "edge_weights", "traction_load", "pressure_load",
           "boundary_edges", "solve_linear", "free_dofs", "nodal_fields", "NodalFields", "rotate",
           "scaled_jacobian", "check_quality", "move_nodes"]
