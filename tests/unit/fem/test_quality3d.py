"""Scaled Jacobian of tet10 elements: 1 for a regular tetrahedron, small for a sliver, < 0
when inverted, lowered by a curved edge, invariant under rigid motions and scaling."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from skfem import ElementTetP2

from hipstab.engines.fem import quality3d as Q
from hipstab.engines.fem.gmsh3d import rod_in_tube

EDGES = Q._EDGES


def straight(vertices) -> np.ndarray:
    """(10, 3) straight-sided tet10 from 4 vertices (edge points at the midpoints)."""
    v = np.asarray(vertices, float)
    return np.vstack([v, [0.5 * (v[i] + v[j]) for i, j in EDGES]])


REGULAR = np.array([[1, 1, 1], [-1, 1, -1], [1, -1, -1], [-1, -1, 1]], float)   # positively oriented


def sj(geom) -> float:
    return float(Q.scaled_jacobian_of(np.asarray(geom)[None])[0])


def test_reference_nodes_are_scikit_fems():
    assert np.allclose(Q._REF_NODES, ElementTetP2.doflocs)
    # shape-function derivatives integrate a linear map exactly: J of x = A ξ is A
    A = np.array([[2.0, 0.3, -0.1], [0.2, 1.5, 0.4], [0.0, -0.3, 1.2]])
    J = np.einsum("ai,qak->qik", Q._REF_NODES @ A.T, Q.shape_derivatives(Q.SAMPLES))
    assert np.allclose(J, A)


def test_regular_tetrahedron_gives_one():
    assert np.linalg.det(np.array([REGULAR[i] - REGULAR[0] for i in (1, 2, 3)]).T) > 0
    assert sj(straight(REGULAR)) == pytest.approx(1.0, abs=1e-12)
    # every vertex numbering with positive orientation gives the same value
    for perm in ((1, 0, 3, 2), (2, 3, 0, 1), (0, 2, 3, 1)):
        assert sj(straight(REGULAR[list(perm)])) == pytest.approx(1.0, abs=1e-12)


def test_right_corner_tetrahedron():
    # corner 0 has three orthogonal unit edges (1 there), the other corners are worse
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    # at corner 1: edges (-1,0,0), (-1,1,0), (-1,0,1); det = 1, norms 1·√2·√2 → √2/2
    assert sj(straight(v)) == pytest.approx(np.sqrt(2) / 2, abs=1e-12)


def test_sliver_is_small_and_inverted_is_negative():
    sliver = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0.02], [0, -1, 0.02]], float)
    sliver = sliver if np.linalg.det((sliver[1:] - sliver[0]).T) > 0 else sliver[[0, 2, 1, 3]]
    assert 0 < sj(straight(sliver)) < 0.05
    inverted = REGULAR.copy()
    c = REGULAR[:3].mean(axis=0)
    inverted[3] = c + 0.5 * (c - REGULAR[3])      # vertex 3 pushed through the opposite face
    assert sj(straight(inverted)) < 0


def test_curved_edge_reduces_it():
    g = straight(REGULAR)
    a = np.linalg.norm(REGULAR[1] - REGULAR[0])
    vals = []
    for bow in (0.05, 0.1, 0.3):                   # edge 0-1's point lifted off the edge
        h = g.copy()
        h[4] = g[4] + bow * a * np.array([0.0, 0.0, 1.0])
        vals.append(sj(h))
    assert 0 < vals[2] < vals[1] < vals[0] < 1.0 - 1e-3
    # the edge point moved along its edge (a non-uniform parametrisation) lowers it too
    h = g.copy()
    h[4] = g[4] + 0.2 * (REGULAR[1] - REGULAR[0])
    assert sj(h) < 0.9


def test_mid_node_pushed_far_inverts():
    h = straight(REGULAR)
    h[4] = REGULAR[1] + 0.2 * (REGULAR[1] - REGULAR[0])   # edge point beyond vertex 1
    assert sj(h) < 0


@settings(max_examples=40, deadline=None)
@given(rot=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
       shift=st.lists(st.floats(-100, 100), min_size=3, max_size=3),
       scale=st.floats(1e-2, 1e2),
       jitter=st.lists(st.floats(-0.25, 0.25), min_size=30, max_size=30))
def test_invariant_under_rotation_translation_scaling(rot, shift, scale, jitter):
    g = straight(REGULAR) + np.reshape(jitter, (10, 3))
    R = Rotation.from_euler("xyz", rot).as_matrix()
    h = scale * g @ R.T + np.asarray(shift)
    assert sj(h) == pytest.approx(sj(g), abs=1e-9)


def test_check_quality3d_on_a_gmsh_mesh():
    solid, names, _ = rod_in_tube(5.0, 8.0, (0.0, 6.0), (0.0, 6.0), size=2.5)
    ok, worst = Q.check_quality3d(solid, "tube", 0.2)
    assert ok and 0.2 < worst < 1.0
    all_sj = Q.scaled_jacobian3d(solid)
    assert all_sj.max() <= 1.0 + 1e-12
    ok, _ = Q.check_quality3d(solid, "tube", 0.99)
    assert not ok


def test_check_quality_dispatches_a_3d_mesh_and_leaves_2d_as_it_was():
    """The loop's ``check_quality`` measures a :class:`Solid` by the tet10 scaled Jacobian; a
    quad8 mesh gets the 2-D measure, the same bits as ``scaled_jacobian``'s minimum."""
    from hipstab.engines.fem import MeshBuilder, move_nodes, scaled_jacobian
    from hipstab.engines.fem.quality import check_quality

    solid, names, _ = rod_in_tube(5.0, 8.0, (0.0, 6.0), (0.0, 6.0), size=2.5)
    for threshold in (0.2, 0.99):
        assert check_quality(solid, "tube", threshold) == Q.check_quality3d(solid, "tube", threshold)
    b = MeshBuilder()
    b.add_block("bone", np.linspace(0, 4, 5), np.linspace(0, 4, 5))
    m = b.build()
    top = np.flatnonzero(np.isclose(m.nodes[:, 1], 4.0))
    m = move_nodes(m, {int(i): (0.3 * m.nodes[i, 0] ** 2 / 16, -1.0) for i in top}, m.region_mask("bone"))
    ok, worst = check_quality(m, "bone", 0.2)
    assert worst == float(scaled_jacobian(m, m.region_mask("bone")).min()) < 1.0 and ok
