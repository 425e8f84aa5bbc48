"""Remodeling surfaces of a 3-D global model: facet sets with point normals, their point graph,
the smoothing of a nodal field on it, and moves along the normals.

The 3-D counterparts of :class:`~.protocol.Surface` (an ordered node chain), the 1-2-1 chain
smoothing of the feedback loop and its normal moves. A surface is a set of quadratic boundary
facets of the bone; its points are the facets' six points each (corners and edge points), in
increasing point number; its normals are the area-weighted outward point normals of those
facets alone (:func:`~hipstab.engines.fem.solid3d.point_normals`), so on an edge where two
surfaces meet each surface keeps its own normal there. Library code: the feedback loop does
not use it yet (``docs/global3d.md``).
"""

from __future__ import annotations

from collections.abc import Mapping

import attrs
import numpy as np
import scipy.sparse as sp

from hipstab.engines.fem import solid3d as S
from .surface import SURFACE_ROLES, SURFACE_SIDES, _arr, _role_ok


@attrs.frozen(eq=False)
class Surface3D:
    """A 3-D remodeling surface: boundary facets of the bone, their points, outward unit point
    normals, role (:data:`~.protocol.SURFACE_ROLES`) and side (medial | lateral | both)."""

    name: str
    facets: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(F,) facet numbers (mesh.facets)"})
    points: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(k,) unique point numbers, increasing"})
    normals: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "1", "doc": "(k, 3) outward unit normals"})
    role: str = attrs.field(default="free", validator=_role_ok)
    side: str = attrs.field(default="both", validator=attrs.validators.in_(SURFACE_SIDES))

    def __attrs_post_init__(self):
        if self.normals.shape != (len(self.points), 3):
            raise ValueError(f"surface {self.name!r}: normals must be ({len(self.points)}, 3), "
                             f"got {self.normals.shape}")

    def local(self, points: np.ndarray) -> np.ndarray:
        """Positions in :attr:`points` of the given point numbers (all must be on the surface)."""
        points = np.asarray(points, np.int64)
        i = np.searchsorted(self.points, points)
        if np.any(i >= len(self.points)) or np.any(self.points[np.minimum(i, len(self.points) - 1)] != points):
            raise ValueError(f"surface {self.name!r}: points not on the surface")
        return i


def make_surface3d(solid: S.Solid, name: str, facets: np.ndarray, role: str = "free",
                   side: str = "both") -> Surface3D:
    """Surface of the boundary ``facets`` of the bone elements: points = the facets' tri6
    points, normals = their area-weighted point normals pointing away from the facets' elements
    (out of the bone). ``facets`` must be boundary facets (one element each)."""
    facets = np.unique(np.asarray(facets, np.int64))
    if np.any(solid.mesh.f2t[1, facets] >= 0):
        raise ValueError(f"surface {name!r}: facets must be boundary facets")
    points = np.unique(S.facet_points(solid, facets))
    return Surface3D(name=name, facets=facets, points=points,
                     normals=S.point_normals(solid, facets)[points], role=role, side=side)


def renormalised(solid: S.Solid, surface: Surface3D) -> Surface3D:
    """``surface`` with its normals recomputed on ``solid`` (after the points moved)."""
    return attrs.evolve(surface, normals=S.point_normals(solid, surface.facets)[surface.points])


_SUB_EDGES = np.array([[0, 3], [3, 1], [1, 4], [4, 2], [2, 5], [5, 0], [3, 4], [4, 5], [5, 3]])
"""The 9 edges of a quadratic facet's 4 sub-triangles (tri6 local numbers: corners 0-2, edge
points 3 = 0-1, 4 = 1-2, 5 = 0-2): the 3-D analogue of a chain's corner–mid–corner links."""


def surface_neighbours(solid: S.Solid, surface: Surface3D) -> sp.csr_matrix:
    """The surface's point graph (k × k CSR, entries 1, symmetric, empty diagonal), indexed
    like :attr:`Surface3D.points`: each facet split into its four sub-triangles (corner–edge
    point and edge point–edge point links), so corner and edge points are treated alike."""
    fp = surface.local(S.facet_points(solid, surface.facets).ravel()).reshape(-1, 6)
    a = fp[:, _SUB_EDGES[:, 0]].ravel()
    b = fp[:, _SUB_EDGES[:, 1]].ravel()
    k = len(surface.points)
    g = sp.coo_matrix((np.ones(2 * len(a)), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(k, k)).tocsr()
    g.data[:] = 1.0                                  # an edge shared by two facets counts once
    return g


def smooth_on_surface(surface: Surface3D, graph: sp.csr_matrix, values: np.ndarray) -> np.ndarray:
    """One pass of v_i ← ½ v_i + ½ mean(v_j over the graph neighbours j of i): the 3-D form of
    the chain's 1-2-1 smoothing (which it is on a chain). ``values`` is (k,) or (k, d).

    The same rule holds on the surface's boundary curve (its neighbours are the surface's
    points only), unlike the 2-D chain, whose two end nodes are kept: a boundary curve has no
    ends to keep. Each new value is a convex combination of old ones, so a constant field is
    unchanged and the range never widens. A point without neighbours keeps its value.

    >>> chain = sp.csr_matrix(np.diag(np.ones(3), 1) + np.diag(np.ones(3), -1))   # 0-1-2-3
    >>> s = Surface3D(name="s", facets=[], points=np.arange(4), normals=np.tile([0, 0, 1.0], (4, 1)))
    >>> smooth_on_surface(s, chain, np.array([0.0, 0.0, 4.0, 0.0])).tolist()
    [0.0, 1.0, 2.0, 2.0]
    """
    v = np.asarray(values, float)
    if v.shape[0] != len(surface.points) or graph.shape != (len(surface.points),) * 2:
        raise ValueError("values and graph must be indexed like the surface's points")
    deg = np.asarray(graph.sum(axis=1)).ravel()
    s = graph @ v
    mean = np.where((deg > 0).reshape((-1,) + (1,) * (v.ndim - 1)),
                    s / np.maximum(deg, 1).reshape((-1,) + (1,) * (v.ndim - 1)), v)
    return 0.5 * v + 0.5 * mean


def normal_moves(surface: Surface3D, rate: np.ndarray, dt: float) -> np.ndarray:
    """(k, 3) moves (mm) along the outward normals: rate (k,; mm/T, > 0 = apposition,
    outward) × Δt (T)."""
    rate = np.broadcast_to(np.asarray(rate, float), (len(surface.points),))
    return (rate * dt)[:, None] * surface.normals


def point_areas(solid: S.Solid, surface: Surface3D) -> np.ndarray:
    """(k,) consistent surface weights ∫ N_p dA (mm²) of the surface's points: Σ m_p w_p is
    the volume (mm³) a normal move m (k,; mm) adds, to first order. A flat quadratic
    triangle's corner weights are 0 (its edge points carry its area)."""
    one, _ = S.facet_area_weights(solid, surface.facets)
    return one[surface.points]


def joint_moves(surfaces: Mapping[str, Surface3D], moves: Mapping[str, np.ndarray],
                rcond: float = 0.2) -> dict[int, np.ndarray]:
    """Point displacements (3,) mm from normal moves (k,; mm, outward > 0) of several surfaces,
    for :func:`~hipstab.engines.fem.motion3d.move_points`.

    A point on one surface moves m n. A point on several (an edge where faces meet) moves by
    the least-norm d with n_s · d = m_s on each of its surfaces s, i.e. to the edge of the
    offset faces; normals closer than 2 arctan(``rcond``) (22.6°) count as one direction
    (least squares with singular values below ``rcond`` × the largest dropped), so a smooth
    joint moves by the mean.
    """
    rows: dict[int, list] = {}
    for name, m in moves.items():
        surf = surfaces[name]
        m = np.broadcast_to(np.asarray(m, float), (len(surf.points),))
        for p, n, mi in zip(surf.points.tolist(), surf.normals, m):
            rows.setdefault(p, []).append((n, mi))
    out = {}
    for p, r in rows.items():
        if len(r) == 1:
            out[p] = r[0][1] * r[0][0]
        else:
            N = np.array([n for n, _ in r])
            out[p] = np.linalg.lstsq(N, np.array([mi for _, mi in r]), rcond=rcond)[0]
    return out
