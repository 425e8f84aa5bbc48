"""2D plane-strain elastostatic boundary element engine (direct BIE, quadratic elements).

Knows nothing about bone or implants.  Units: mm and MPa throughout.

Modules: :mod:`.geometry` (curves), :mod:`.conditions` (boundary conditions), :mod:`.mesh`
(segments, closed chain), :mod:`.discretisation` (nodes, elements, collocation, double
nodes), :mod:`.quadrature`, :mod:`.kernels` (Kelvin U, T, D, S), :mod:`.integration`
(regular / nearly singular rules), :mod:`.assembly` (H, G), :mod:`.solution` (solve,
boundary and interior stress).
"""

from .conditions import Displacement, Fixed, Free, NormalStress, Roller, Traction
from .geometry import Arc, Line
from .mesh import Mesh, Segment
from .solution import Solution, solve

__all__ = [
    "Line", "Arc", "Segment", "Mesh", "solve", "Solution",
    "Traction", "NormalStress", "Displacement", "Roller", "Fixed", "Free",
]
