"""3-D isotropic linear elasticity on quadratic (10-node) tetrahedra, assembled with scikit-fem.

Points are the P2 nodes (vertices first, then one per edge, in scikit-fem's scalar P2 DOF
order); DOFs are interleaved per point: point p has DOFs 3p, 3p+1, 3p+2 (x, y, z), the layout
the contact operators and :class:`hipstab.engines.contact.condensed.Condensation` use. The mesh
may hold several disconnected bodies (contact pairs join them, not elements).

Node order: gmsh's 10-node tetrahedron numbers its edge nodes 0-1, 1-2, 2-0, 3-0, 3-2, 3-1;
scikit-fem's ``ElementTetP2`` takes them in the order of ``RefTet.edges`` (0-1, 1-2, 0-2, 0-3,
1-3, 2-3), so nodes 8 and 9 swap (:data:`GMSH_TO_SKFEM`; checked by a patch test that
reproduces a quadratic displacement field exactly on a curved mesh).
"""

from __future__ import annotations

from typing import ClassVar

import attrs
import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTetP0, ElementTetP2, ElementVector, MeshTet2

from . import motion3d, quality3d
from .assembly3d import boundary_facets, element_boundary_facets, facet_points, lame, stiffness

__all__ = ["GMSH_TO_SKFEM", "Solid", "solid_from_tet10", "lame", "stiffness", "boundary_facets",
           "element_boundary_facets", "facet_points", "facet_quadrature", "traction_load",
           "facet_area_weights", "surface_mass", "nodal_strain_stress", "nodal_stress",
           "patch_traction", "point_normals"]

GMSH_TO_SKFEM = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 8])
"""Column permutation taking gmsh's tet10 node order to scikit-fem's ElementTetP2 order."""


def _arr(dtype):
    return lambda a: np.asarray(a, dtype=dtype)


@attrs.frozen(eq=False)
class Solid:
    """A quadratic tetrahedral mesh with per-element regions.

    ``points`` are the P2 nodes, ``tets`` the (E, 10) point numbers of each element in
    scikit-fem's local order, ``region`` the (E,) region number of each element.
    """

    mesh: MeshTet2
    points: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "mm", "doc": "(P, 3)"})
    tets: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(E, 10) point numbers"})
    region: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(E,) region number"})
    perm: np.ndarray = attrs.field(converter=_arr(np.int64),
                                   metadata={"doc": "(3P,) scikit-fem vector DOF of each interleaved DOF"})
    source: np.ndarray = attrs.field(converter=_arr(np.int64),
                                     metadata={"doc": "(P,) input node number of each point"})

    names: tuple = attrs.field(default=(), converter=tuple, metadata={"doc": "region names by number"})
    dim: ClassVar[int] = 3
    """Space dimension (:class:`~.protocol.FEMesh`)."""
    element: ClassVar[str] = "tet10"
    """Element type: quadratic tetrahedra (:class:`~.protocol.FEMesh`)."""
    vtk_cell: ClassVar[str] = "tetra10"
    """VTK's tetra10 node order is scikit-fem's."""

    @property
    def n_points(self) -> int:
        return len(self.points)

    # the members of the 2-D :class:`~.mesh.Mesh` that region-wise code uses
    @property
    def nodes(self) -> np.ndarray:
        return self.points

    @property
    def connectivity(self) -> np.ndarray:
        return self.tets

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @property
    def n_elements(self) -> int:
        return len(self.tets)

    @property
    def region_names(self) -> tuple:
        return self.names

    def region_mask(self, name: str) -> np.ndarray:
        return self.region == self.names.index(name)

    def region_nodes(self, name: str) -> np.ndarray:
        return np.unique(self.tets[self.region_mask(name)])

    @property
    def n_dofs(self) -> int:
        return 3 * len(self.points)

    def dofs(self, points: np.ndarray) -> np.ndarray:
        """(k, 3) interleaved DOFs of the given points."""
        p = np.asarray(points, np.int64)
        return 3 * p[:, None] + np.arange(3)[None, :]

    def basis(self, intorder: int = 3) -> Basis:
        return Basis(self.mesh, ElementVector(ElementTetP2()), intorder=intorder)

    def to_interleaved(self, v_skfem: np.ndarray) -> np.ndarray:
        return np.asarray(v_skfem)[self.perm]

    def to_skfem(self, v: np.ndarray) -> np.ndarray:
        out = np.empty(len(self.perm))
        out[self.perm] = v
        return out

    def scaled_jacobian(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Scaled Jacobian per element in ``mask`` (all by default; :mod:`.quality3d`)."""
        return quality3d.scaled_jacobian3d(self, mask)

    def with_nodes(self, nodes: np.ndarray) -> "Solid":
        """Copy with the points at ``nodes`` (P, 3) (:func:`.motion3d.with_points`)."""
        return motion3d.with_points(self, nodes)

    def moved(self, prescribed, region_mask: np.ndarray, held: np.ndarray | None = None) -> "Solid":
        """Copy where the ``prescribed`` points move by their (3,) displacements (mm) and the
        other points of the region follow (:func:`.motion3d.move_points`)."""
        return motion3d.move_points(self, prescribed, region_mask, held)

    def volume(self, mask: np.ndarray | None = None) -> float:
        """Volume (mm³) of the elements in ``mask`` (all by default)."""
        b = Basis(self.mesh, ElementTetP0(), intorder=3)
        vol = (b.dx).sum(axis=1)
        return float(vol.sum() if mask is None else vol[np.asarray(mask, bool)].sum())


def solid_from_tet10(nodes: np.ndarray, tets: np.ndarray, region: np.ndarray | None = None,
                     order: str = "gmsh") -> Solid:
    """Build a :class:`Solid` from node coordinates (N, 3) and (E, 10) connectivity.

    ``order`` is the connectivity's local node order, ``"gmsh"`` or ``"skfem"``. Nodes used by
    no element are dropped; points are renumbered to scikit-fem's P2 DOF order.
    """
    tets = np.asarray(tets, np.int64)
    if order == "gmsh":
        tets = tets[:, GMSH_TO_SKFEM]
    elif order != "skfem":
        raise ValueError(f"order must be 'gmsh' or 'skfem', got {order!r}")
    nodes = np.asarray(nodes, float)
    # positive orientation: swap vertices 1 and 2 (and their edges) where the volume is negative
    v = nodes[tets[:, :4]]
    det = np.einsum("ij,ij->i", np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), v[:, 3] - v[:, 0])
    flip = det < 0
    if flip.any():
        # swapping vertices 1 and 2: edges 0-1 ↔ 0-2 and 1-3 ↔ 2-3; edge 1-2 stays
        tets[flip] = tets[flip][:, [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]]
    mesh = MeshTet2(nodes.T.copy(), tets.T.copy())
    sb = Basis(mesh, ElementTetP2(), intorder=2)
    points = sb.doflocs.T.copy()
    vb = Basis(mesh, ElementVector(ElementTetP2()), intorder=2)
    # scalar point p ↔ vector DOFs: vertices from nodal_dofs, edges from edge_dofs
    nv = vb.nodal_dofs.shape[1]
    vec = np.vstack([vb.nodal_dofs.T, vb.edge_dofs.T])           # (P, 3) in scalar point order
    if len(vec) != len(points):
        raise RuntimeError("unexpected P2 DOF layout")
    # the scalar basis numbers vertices then edges too
    if not (np.array_equal(sb.nodal_dofs[0], np.arange(nv))):
        raise RuntimeError("unexpected scalar P2 DOF layout")
    source = np.full(len(points), -1, np.int64)
    source[sb.element_dofs.T] = tets
    reg = np.zeros(mesh.nelements, np.int64) if region is None else np.asarray(region, np.int64)
    return Solid(mesh=mesh, points=points, tets=sb.element_dofs.T.copy(), region=reg,
                 perm=vec.ravel(), source=source)


# Dunavant's 7-point rule on the reference triangle (degree 5), weights summing to 1/2
_A1, _B1 = 0.059715871789770, 0.470142064105115
_A2, _B2 = 0.797426985353087, 0.101286507323456
_TRI_X = np.array([[1 / 3, 1 / 3], [_B1, _B1], [_A1, _B1], [_B1, _A1], [_B2, _B2], [_A2, _B2], [_B2, _A2]])
_TRI_W = 0.5 * np.array([0.225] + [0.132394152788506] * 3 + [0.125939180544827] * 3)


def _t6(xi: np.ndarray):
    """Quadratic-triangle shape functions (Q, 6) and their (ξ, η) derivatives (Q, 6, 2);
    nodes: 3 vertices, then the edges 0-1, 1-2, 0-2."""
    x, y = xi[:, 0], xi[:, 1]
    L = np.stack([1 - x - y, x, y], axis=1)
    dL = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    N = np.column_stack([L[:, 0] * (2 * L[:, 0] - 1), L[:, 1] * (2 * L[:, 1] - 1), L[:, 2] * (2 * L[:, 2] - 1),
                         4 * L[:, 0] * L[:, 1], 4 * L[:, 1] * L[:, 2], 4 * L[:, 0] * L[:, 2]])
    dN = np.empty((len(xi), 6, 2))
    for i in range(3):
        dN[:, i] = (4 * L[:, i:i + 1] - 1) * dL[i]
    for k, (i, j) in enumerate(((0, 1), (1, 2), (0, 2))):
        dN[:, 3 + k] = 4 * (L[:, i:i + 1] * dL[j] + L[:, j:j + 1] * dL[i])
    return N, dN


def facet_quadrature(solid: Solid, facets: np.ndarray):
    """Quadrature on the curved (quadratic) boundary ``facets``, computed on the facets
    themselves (no inverse mapping into the elements, which fails on strongly curved ones).

    Returns (points (F, 6), N (Q, 6), x (F, Q, 3), outward unit normal (F, Q, 3), weights
    w·|J| (F, Q) in mm²).
    """
    fp, N, x, nrm, jac = _curved_facets(solid, facets, _TRI_X)
    return fp, N, x, nrm, jac * _TRI_W[None, :]


def _curved_facets(solid: Solid, facets: np.ndarray, xi: np.ndarray):
    """The quadratic facets' map at reference points ``xi`` (Q, 2): (points (F, 6), N (Q, 6),
    x (F, Q, 3), outward unit normal (F, Q, 3), |J| (F, Q))."""
    facets = np.asarray(facets)
    fp = facet_points(solid, facets)
    X = solid.points[fp]                                           # (F, 6, 3)
    N, dN = _t6(xi)
    x = np.einsum("qa,fai->fqi", N, X)
    J = np.einsum("qak,fai->fqik", dN, X)                           # (F, Q, 3, 2)
    nrm = np.cross(J[..., 0], J[..., 1])
    jac = np.linalg.norm(nrm, axis=-1)
    nrm = nrm / jac[..., None]
    # outward: away from the element's vertex off the facet. The curved normals share the
    # flat triangle's orientation (the P2 map's vertex order), and a valid tetrahedron's
    # fourth vertex always lies on the inner side of its facet's plane — unlike the vertex
    # centroid, which a strongly bulging facet can pass.
    tet = solid.tets[solid.mesh.f2t[0, facets], :4]                 # (F, 4)
    opposite = solid.points[tet[~(tet[:, :, None] == fp[:, None, :3]).any(axis=2)]]   # (F, 3)
    flat = np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0])
    out = np.einsum("fi,fi->f", flat, X[:, 0] - opposite) < 0
    nrm[out] *= -1
    return fp, N, x, nrm, jac


_T6_NODES = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
"""Reference coordinates of the quadratic triangle's nodes, in :func:`facet_points` order."""


def traction_load(solid: Solid, facets: np.ndarray, traction) -> np.ndarray:
    """Consistent nodal forces (3P,) of a traction on boundary facets.

    ``traction(x, n)`` returns the traction (3, …) in MPa at points x (3, …) with outward unit
    normals n (3, …); e.g. a pressure p is ``lambda x, n: -p * n``.
    """
    fp, N, x, nrm, w = facet_quadrature(solid, facets)
    t = np.asarray(traction(x.transpose(2, 0, 1), nrm.transpose(2, 0, 1)), float)   # (3, F, Q)
    fe = np.einsum("qa,ifq,fq->fai", N, t, w)                      # (F, 6, 3)
    f = np.zeros((solid.n_points, 3))
    np.add.at(f, fp.ravel(), fe.reshape(-1, 3))
    return f.ravel()


def facet_area_weights(solid: Solid, facets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Surface integrals ∫ N_p dA (mm²) of the points' P2 shape functions over ``facets``,
    and the lumped area per point (the surface mass matrix's diagonal scaled to the area):
    (consistent, lumped). The consistent weights of a quadratic triangle are zero at its
    vertices; the lumped ones are positive everywhere."""
    fp, N, x, nrm, w = facet_quadrature(solid, facets)
    one = np.zeros(solid.n_points)
    np.add.at(one, fp.ravel(), np.einsum("qa,fq->fa", N, w).ravel())
    d = np.zeros(solid.n_points)
    np.add.at(d, fp.ravel(), np.einsum("qa,fq->fa", N * N, w).ravel())
    total = one.sum()
    lumped = d * (total / d.sum()) if d.sum() > 0 else d
    return one, lumped


def surface_mass(solid: Solid, facets: np.ndarray) -> sp.csr_matrix:
    """Scalar P2 surface mass matrix (P × P, mm²) over ``facets``."""
    fp, N, x, nrm, w = facet_quadrature(solid, facets)
    Me = np.einsum("qa,qb,fq->fab", N, N, w)
    rows = np.repeat(fp, 6, axis=1).ravel()
    cols = np.tile(fp, (1, 6)).ravel()
    return sp.csr_matrix((Me.ravel(), (rows, cols)), shape=(solid.n_points, solid.n_points))


def nodal_strain_stress(solid: Solid, u: np.ndarray, E: np.ndarray, nu: np.ndarray,
                        mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Strain (P, 3, 3; tensor components, ε_ij = ½(∂_j u_i + ∂_i u_j)) and stress (P, 3, 3; MPa)
    at the points: each element's values at its own 10 nodes, averaged over the elements in
    ``mask`` that share a point (NaN at points of no such element). The strain is recovered
    exactly like the stress (the same average of the same element gradients), so at a point
    where all averaged elements share one material σ = λ tr ε I + 2 μ ε holds between them."""
    E = np.broadcast_to(np.asarray(E, float), (solid.mesh.nelements,))
    nu = np.broadcast_to(np.asarray(nu, float), (solid.mesh.nelements,))
    sel = np.ones(solid.mesh.nelements, bool) if mask is None else np.asarray(mask, bool)
    X = ElementTetP2.doflocs.T                                   # (3, 10) reference nodes
    basis = Basis(solid.mesh, ElementVector(ElementTetP2()), quadrature=(X, np.ones(10) / 60.0),
                  elements=np.flatnonzero(sel))
    G = basis.interpolate(solid.to_skfem(u)).grad                # (3, 3, E_sel, 10): du_i/dx_j
    eps = 0.5 * (G + G.transpose(1, 0, 2, 3))
    lam, mu = lame(E[sel], nu[sel])
    tr = np.trace(eps, axis1=0, axis2=1)
    sig = 2 * mu[None, None, :, None] * eps + (lam[:, None] * tr)[None, None] * np.eye(3)[:, :, None, None]
    pts = solid.tets[sel]                                        # (E_sel, 10), local order = reference nodes
    cnt = np.zeros(solid.n_points)
    np.add.at(cnt, pts.ravel(), 1.0)
    out = []
    for f in (eps, sig):
        acc = np.zeros((solid.n_points, 3, 3))
        np.add.at(acc, pts.ravel(), f.transpose(2, 3, 0, 1).reshape(-1, 3, 3))
        with np.errstate(invalid="ignore", divide="ignore"):
            out.append(acc / cnt[:, None, None])
    return out[0], out[1]


def nodal_stress(solid: Solid, u: np.ndarray, E: np.ndarray, nu: np.ndarray,
                 mask: np.ndarray | None = None) -> np.ndarray:
    """Stress (P, 3, 3) in MPa at the points, averaged over the elements in ``mask`` that
    share a point (NaN at points of no such element); :func:`nodal_strain_stress`'s stress."""
    return nodal_strain_stress(solid, u, E, nu, mask)[1]


def patch_traction(solid: Solid, facets: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Nodal forces (P, …) on the surface ``facets`` → a traction (P, …) (MPa) at their points.

    A quadratic triangle's consistent forces vanish at its vertices, so force / tributary
    area is no pointwise traction. Each point's force is shared among its facets by area,
    a facet's traction is its share over its area, and a point's traction is the
    area-weighted mean over its facets (exact for a uniform traction on a flat mesh).
    """
    facets = np.asarray(facets)
    fp, _, _, _, w = facet_quadrature(solid, facets)              # fp: (F, 6)
    area = w.sum(axis=1)                                           # (F,)
    force = np.asarray(force, float)
    tail = force.shape[1:]
    wsum = np.zeros(solid.n_points)
    np.add.at(wsum, fp.ravel(), np.repeat(area, 6))
    share = area[:, None] / wsum[fp]                               # (F, 6)
    Ff = np.einsum("fa,fa...->f...", share, force[fp])
    tf = Ff / area.reshape((-1,) + (1,) * len(tail))
    acc = np.zeros((solid.n_points,) + tail)
    np.add.at(acc, fp.ravel(), np.repeat(tf * area.reshape((-1,) + (1,) * len(tail)), 6, axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        return acc / wsum.reshape((-1,) + (1,) * len(tail))


def point_normals(solid: Solid, facets: np.ndarray, curved: bool = False) -> np.ndarray:
    """(P, 3) outward unit normals at the points of boundary ``facets``: the area-weighted mean
    of the facets' normals at each point; zero rows at other points.

    ``curved=False``: the flat vertex triangles' normals (robust on a moved surface, whose
    edge points follow a smoothed field). ``curved=True``: at each of a quadratic facet's six
    points the curved facet's normal there, weighted by the facets' areas — for a surface as
    meshed, whose P2 points lie on it: the surface's normal to O(h²). A flat triangle on a
    cylinder of radius r whose vertices differ in height tilts out of the cross-section by
    about its chord's sagitta over its height (axial components up to 0.16 on the coarse 3-D
    canal, which an axial slide of node-to-node pairs reads as a normal gap: a wedge)."""
    facets = np.asarray(facets)
    acc = np.zeros((solid.n_points, 3))
    if curved:
        fp, _, _, nrm, _ = _curved_facets(solid, facets, _T6_NODES)    # (F, 6, 3)
        area = _curved_facets(solid, facets, _TRI_X)[4] @ _TRI_W       # (F,)
        np.add.at(acc, fp.ravel(), (nrm * area[:, None, None]).reshape(-1, 3))
    else:
        v = solid.mesh.facets[:, facets].T
        P = solid.points
        nrm = np.cross(P[v[:, 1]] - P[v[:, 0]], P[v[:, 2]] - P[v[:, 0]])      # length = 2 × area
        elem = solid.mesh.f2t[0, facets]
        centre = P[solid.tets[elem, :4]].mean(axis=1)
        flip = np.einsum("ij,ij->i", nrm, P[v[:, 0]] - centre) < 0           # point away from the element
        nrm[flip] *= -1
        np.add.at(acc, facet_points(solid, facets).ravel(), np.repeat(nrm, 6, axis=0))
    ln = np.linalg.norm(acc, axis=1)
    return np.where(ln[:, None] > 0, acc / np.where(ln > 0, ln, 1.0)[:, None], 0.0)
