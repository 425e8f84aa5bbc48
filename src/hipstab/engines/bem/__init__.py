"""2D plane-strain elastostatic boundary element engine (direct BIE, quadratic elements).

Knows nothing about bone or implants.  Units: mm and MPa throughout.

Method, in one paragraph: the boundary is a closed counter-clockwise chain of segments
(straight :class:`Line` or circular :class:`Arc`), each divided into equal 3-node
quadratic elements mapped exactly (arcs by angle).  Displacement and traction are
interpolated quadratically, continuous within a segment.  Every segment owns its end
nodes, so a corner carries two nodes ("double node"), one per side, each with its own
normal, condition and traction.  Interior nodes are collocated at the node.  A corner
with exactly two unknowns shares one displacement between its copies and is collocated
at the corner; other corners (e.g. fixed–fixed) keep independent copies collocated
inside their elements at ξ = ±2/3.  Singular integrals: log-weighted Gauss
for ``ln r`` in U; rigid-body identity for the diagonal of H at node collocation points;
analytic subtraction of the Cauchy principal value (plus the ½ free term) at the off-node
points; graded subdivision for elements near a collocation or interior point.
Boundary stress: traction plus the tangential strain from a five-node derivative of the
displacement along the segment (plane-strain Hooke).  Interior stress: Somigliana (D, S
kernels) with the uniform state of the nearest boundary point subtracted.

Boundary conditions are imposed in the local (outward normal, tangent) frame of each
node; :class:`Traction` and :class:`Displacement` take global x/y components.

Limitations: corner rows converge more slowly than the rest (one-sided derivative, and
tractions oscillate mildly next to a corner); stress singularities at re-entrant or
mixed-condition corners are not resolved, only approximated; curves are lines and arcs
only (a moving front must be built from them); self-intersection and holes
(multiply-connected domains) are not supported; points passed to ``stress_at`` must lie
strictly inside.

Modules: :mod:`.geometry` (curves), :mod:`.conditions` (boundary conditions), :mod:`.mesh`
(segments, closed chain), :mod:`.discretisation` (nodes, elements, collocation, double
nodes), :mod:`.quadrature`, :mod:`.kernels` (Kelvin U, T, D, S), :mod:`.integration`
(regular / nearly singular rules and the interior stress), :mod:`.assembly` (H, G),
:mod:`.solution` (solve, boundary and interior stress).  The loops over (point, element)
pairs are compiled with numba (a first call in a fresh checkout compiles them, ≈ 15 s;
later processes load them from ``__pycache__``).
"""

from .conditions import Displacement, Fixed, Free, NormalStress, Roller, Traction
from .geometry import Arc, Line
from .mesh import Mesh, Segment
from .solution import Solution, solve

__all__ = [
    "Line", "Arc", "Segment", "Mesh", "solve", "Solution",
    "Traction", "NormalStress", "Displacement", "Roller", "Fixed", "Free",
]
