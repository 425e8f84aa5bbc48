"""3-D quadratic tetrahedra: gmsh's node order mapped right (edge points at their edges, a
linear patch test reproduced exactly on a curved mesh) and the pressurised thick cylinder
against Lamé's closed form (plane strain) within 1 %."""

import numpy as np
import pytest

from hipstab.engines.fem import solid3d as S
from hipstab.engines.fem.gmsh3d import rod_in_tube
from hipstab.engines.fem.solve import solve_linear

A_IN, B_OUT, L = 10.0, 20.0, 5.0
E, NU = 1000.0, 0.3


@pytest.fixture(scope="module")
def tube():
    solid, names, pairs = rod_in_tube(A_IN, B_OUT, (0.0, L), (0.0, L), size=4.0, quarter=True)
    keep = solid.region == names.index("tube")
    return solid, keep, names, pairs


def test_edge_points_sit_on_their_edges(tube):
    from skfem.refdom import RefTet

    solid = tube[0]
    P = solid.points
    for e, (a, b) in enumerate(RefTet.edges):
        mid = 0.5 * (P[solid.tets[:, a]] + P[solid.tets[:, b]])
        half = 0.5 * np.linalg.norm(P[solid.tets[:, a]] - P[solid.tets[:, b]], axis=1)
        # curved edges bow by ≤ a few % of their length; a wrong node order misses by ~ half
        assert (np.linalg.norm(P[solid.tets[:, 4 + e]] - mid, axis=1) < 0.1 * half).all()


def test_linear_patch_test_on_a_curved_mesh(tube):
    solid = tube[0]
    P = solid.points
    G = np.array([[1e-3, 2e-4, -3e-4], [5e-4, -2e-3, 1e-4], [-2e-4, 3e-4, 1.5e-3]])
    exact = (P @ G.T).ravel()
    bnd = np.unique(solid.tets[np.isin(solid.tets, np.unique(solid.mesh.facets[:, solid.mesh.boundary_facets()])).any(axis=1)])
    bf = solid.mesh.boundary_facets()
    on = np.unique(np.concatenate([solid.mesh.facets[:, bf].ravel(), S.facet_points(solid, bf)[:, 3:].ravel()]))
    fixed = solid.dofs(on).ravel()
    K = S.stiffness(solid, E, NU)
    u = solve_linear(K, np.zeros(solid.n_dofs), fixed, exact[fixed])
    assert bnd.size and np.abs(u - exact).max() < 1e-9 * np.abs(exact).max() * 1e3
    sig = S.nodal_stress(solid, u, E, NU)
    lam, mu = S.lame(E, NU)
    eps = 0.5 * (G + G.T)
    target = 2 * mu * eps + lam * np.trace(eps) * np.eye(3)
    assert np.abs(sig - target).max() < 1e-6 * np.abs(target).max()


def test_pressurised_thick_cylinder_matches_lame(tube):
    solid, keep, names, pairs = tube
    P = solid.points
    r = np.hypot(P[:, 0], P[:, 1])
    inner = np.flatnonzero((np.abs(r - A_IN) < 1e-6) & np.isin(np.arange(solid.n_points), solid.tets[keep]))
    fac = S.boundary_facets(solid, inner)
    assert len(fac)
    p = 1.0
    f = S.traction_load(solid, fac, lambda x, n: -p * n)
    # the rod is not part of this problem: hold all its DOFs
    rod = np.setdiff1d(np.arange(solid.n_points), solid.tets[keep])
    tol = 1e-9
    fixed = np.concatenate([solid.dofs(rod).ravel(), 3 * np.flatnonzero(np.abs(P[:, 0]) < tol),
                            3 * np.flatnonzero(np.abs(P[:, 1]) < tol) + 1,
                            3 * np.flatnonzero(np.abs(P[:, 2]) < tol) + 2,
                            3 * np.flatnonzero(np.abs(P[:, 2] - L) < tol) + 2])
    Ee = np.where(keep, E, 1.0)
    u = solve_linear(S.stiffness(solid, Ee, NU), f, fixed).reshape(-1, 3)
    tp = np.unique(solid.tets[keep])
    ur = (u[tp, 0] * P[tp, 0] + u[tp, 1] * P[tp, 1]) / r[tp]
    A = p * A_IN**2 / (B_OUT**2 - A_IN**2)
    B = p * A_IN**2 * B_OUT**2 / (B_OUT**2 - A_IN**2)
    exact = (1 + NU) / E * ((1 - 2 * NU) * A * r[tp] + B / r[tp])
    err = np.abs(ur - exact).max() / np.abs(exact).max()
    assert err < 0.01, err
    # and the total load is p × inner area (consistent facet integration on curved facets)
    assert np.isclose(np.linalg.norm(f.reshape(-1, 3).sum(axis=0)[:2]), p * A_IN * L * np.sqrt(2), rtol=1e-3)


def test_facet_normals_point_out_of_the_body_divergence_theorem():
    """(1/3) ∮ x·n dA over the bone's closed boundary equals its volume: every curved facet's
    normal points outward (the vertex-centroid rule turned 5 of the coarse femur's 1296 inward,
    2.2 % off)."""
    from hipstab.engines.fem.motion3d import element_volumes
    from hipstab.config.materials import BUILTIN_MATERIALS
    from hipstab.plugins.global_3d.model import Global3DModel

    solid = Global3DModel().build("coarse", BUILTIN_MATERIALS["titanium"]).mesh
    bone = solid.region_mask("bone")
    f2t = solid.mesh.f2t
    facets = np.flatnonzero((f2t[1] == -1) & bone[f2t[0]])
    _, _, x, n, w = S.facet_quadrature(solid, facets)
    flux = np.einsum("fqi,fqi,fq->", x, n, w) / 3.0
    assert flux == pytest.approx(element_volumes(solid)[bone].sum(), rel=1e-9)


def test_curved_point_normals_are_the_cylinders_where_flat_ones_tilt(tube):
    """On the tube's outer cylinder r = B_OUT the curved (P2) point normals are radial to
    O(h²) (measured 7e-5), while the flat vertex triangles' tilt by their chords' sagitta over
    their height (measured 0.064)."""
    solid = tube[0]
    P = solid.points
    on = np.flatnonzero(np.abs(np.hypot(P[:, 0], P[:, 1]) - B_OUT) < 1e-6)
    fac = S.boundary_facets(solid, on)
    fp = np.unique(S.facet_points(solid, fac))
    radial = np.column_stack([P[fp, 0], P[fp, 1], 0 * fp]) / B_OUT
    err = {}
    for curved in (True, False):
        n = S.point_normals(solid, fac, curved=curved)[fp]
        assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
        err[curved] = np.linalg.norm(n - radial, axis=1).max()
    assert err[True] < 1e-3 and err[False] > 20 * err[True], err
