"""3-D remodeling surfaces: point normals out of the bone on a tube (outer radially out, canal
radially in), the surface point graph, smoothing (constants kept, range never widened, the
1-2-1 rule on a chain), normal moves and the joint of two moved faces."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hipstab.engines.fem import solid3d as S
from hipstab.engines.fem.gmsh3d import rod_in_tube
from hipstab.globalmodel.surface3d import (Surface3D, joint_moves, make_surface3d, normal_moves, point_areas, smooth_on_surface, surface_neighbours)

A_IN, B_OUT, L = 5.0, 8.0, 6.0


def _tube_surfaces():
    solid, names, _ = rod_in_tube(A_IN, B_OUT, (0.0, L), (0.0, L), size=2.0)
    bf = S.element_boundary_facets(solid, solid.region_mask("tube"))
    c = solid.points[S.facet_points(solid, bf)].mean(axis=1)
    r = np.hypot(c[:, 0], c[:, 1])
    top = c[:, 2] > L - 1e-6
    bottom = c[:, 2] < 1e-6
    side = ~top & ~bottom
    return solid, {
        "outer": make_surface3d(solid, "outer", bf[side & (r > 0.5 * (A_IN + B_OUT))], role="periosteal"),
        "canal": make_surface3d(solid, "canal", bf[side & (r < 0.5 * (A_IN + B_OUT))], role="endosteal"),
        "top": make_surface3d(solid, "top", bf[top], role="calcar"),
    }


SOLID, SURF = _tube_surfaces()
GRAPH = {k: surface_neighbours(SOLID, s) for k, s in SURF.items()}


def test_normals_are_unit_and_point_out_of_the_bone():
    P = SOLID.points
    for name, sign in (("outer", 1.0), ("canal", -1.0)):
        s = SURF[name]
        assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
        er = P[s.points, :2] / np.hypot(*P[s.points, :2].T)[:, None]
        radial = np.einsum("ij,ij->i", s.normals[:, :2], er)
        assert (sign * radial > 0.98).all() and np.abs(s.normals[:, 2]).max() < 0.1
    assert (SURF["top"].normals[:, 2] > 0.999).all()


def test_areas_and_roles():
    area = {k: point_areas(SOLID, s).sum() for k, s in SURF.items()}
    assert area["outer"] == pytest.approx(2 * np.pi * B_OUT * L, rel=1e-3)
    assert area["canal"] == pytest.approx(2 * np.pi * A_IN * L, rel=1e-3)
    assert area["top"] == pytest.approx(np.pi * (B_OUT**2 - A_IN**2), rel=1e-3)
    assert SURF["outer"].role == "periosteal"
    with pytest.raises(ValueError, match="role"):
        Surface3D(name="x", facets=[0], points=[0], normals=[[0, 0, 1.0]], role="nonsense")
    with pytest.raises(ValueError, match="boundary facets"):
        interior = np.flatnonzero(SOLID.mesh.f2t[1] >= 0)[:3]
        make_surface3d(SOLID, "x", interior)


def test_graph_is_the_sub_triangulation():
    for name, s in SURF.items():
        g = GRAPH[name]
        assert (g != g.T).nnz == 0 and g.diagonal().sum() == 0
        F = len(s.facets)
        v = SOLID.mesh.facets[:, s.facets].T
        e1 = np.unique(np.sort(np.vstack([v[:, [0, 1]], v[:, [1, 2]], v[:, [0, 2]]]), axis=1), axis=0)
        assert g.nnz // 2 == 2 * len(e1) + 3 * F      # each edge halved, 3 inner links per facet
        deg = np.asarray(g.sum(axis=1)).ravel()
        assert deg.min() >= 2


@settings(max_examples=30, deadline=None)
@given(c=st.floats(-10, 10), name=st.sampled_from(sorted(SURF)))
def test_a_constant_field_is_unchanged(c, name):
    s = SURF[name]
    v = np.full(len(s.points), c)
    assert np.allclose(smooth_on_surface(s, GRAPH[name], v), c, rtol=0, atol=1e-12 * (1 + abs(c)))
    vv = np.tile([c, -c, 2 * c], (len(s.points), 1))
    assert np.allclose(smooth_on_surface(s, GRAPH[name], vv), vv, atol=1e-12 * (1 + abs(c)))


@settings(max_examples=30, deadline=None)
@given(name=st.sampled_from(sorted(SURF)), data=st.data())
def test_smoothing_never_widens_the_range(name, data):
    s = SURF[name]
    v = data.draw(hnp.arrays(float, len(s.points), elements=st.floats(-5, 5)))
    w = smooth_on_surface(s, GRAPH[name], v)
    assert w.max() <= v.max() + 1e-12 and w.min() >= v.min() - 1e-12
    # repeated passes flatten a field (the surface graph is connected)
    for _ in range(200):
        w = smooth_on_surface(s, GRAPH[name], w)
    assert np.ptp(w) < 0.5 * np.ptp(v) + 1e-12


def test_on_a_chain_it_is_the_1_2_1_rule():
    k = 7
    g = sp.diags([np.ones(k - 1), np.ones(k - 1)], [-1, 1]).tocsr()
    s = Surface3D(name="chain", facets=[], points=np.arange(k), normals=np.tile([0, 0, 1.0], (k, 1)))
    v = np.arange(k, dtype=float) ** 2
    w = smooth_on_surface(s, g, v)
    assert np.allclose(w[1:-1], 0.25 * v[:-2] + 0.5 * v[1:-1] + 0.25 * v[2:])
    assert w[0] == pytest.approx(0.5 * v[0] + 0.5 * v[1])     # an end: the same rule, one neighbour


def test_normal_moves_and_joints():
    s = SURF["outer"]
    rate = np.linspace(-1.0, 1.0, len(s.points))
    m = normal_moves(s, rate, 0.5)
    assert m.shape == (len(s.points), 3)
    assert np.allclose(np.einsum("ij,ij->i", m, s.normals), 0.5 * rate)
    # the outer surface and the top moved in by 0.1 mm: the ring where they meet goes to the
    # offset faces' edge (both normal components honoured), the others along their normal
    d = joint_moves(SURF, {"outer": -0.1, "top": -0.1})
    ring = np.intersect1d(SURF["outer"].points, SURF["top"].points)
    assert len(ring) > 8
    for name in ("outer", "top"):
        srf = SURF[name]
        n = srf.normals[srf.local(ring)]
        assert np.allclose(np.einsum("ij,ij->i", np.array([d[int(p)] for p in ring]), n), -0.1, atol=1e-12)
    only = np.setdiff1d(SURF["outer"].points, ring)
    n = SURF["outer"].normals[SURF["outer"].local(only)]
    assert np.allclose(np.array([d[int(p)] for p in only]), -0.1 * n)
