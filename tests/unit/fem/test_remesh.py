"""The gmsh quad8 ring mesher and point location (src/hipstab/engines/fem/remesh.py)."""

import numpy as np
import pytest

from hipstab.engines.fem.element import shape
from hipstab.engines.fem.quality import scaled_jacobian_of
from hipstab.engines.fem.remesh import (MeshingError, curve_interior, interpolate, locate, mesh_rings, serendipity)


def _ring(corners):
    """Ring (corner, mid, …) of a polygon with straight edges."""
    c = np.asarray(corners, float)
    mids = 0.5 * (c + np.roll(c, -1, axis=0))
    out = np.empty((2 * len(c), 2))
    out[0::2], out[1::2] = c, mids
    return out


def _rect(x0, x1, y0, y1, nx, ny):
    xs, ys = np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1)
    pts = ([(x, y0) for x in xs[:-1]] + [(x1, y) for y in ys[:-1]] + [(x, y1) for x in xs[::-1][:-1]]
           + [(x0, y) for y in ys[::-1][:-1]])
    return _ring(pts)


def _area(nodes, el):
    ring = el[:, [0, 4, 1, 5, 2, 6, 3, 7]]
    x, y = nodes[ring, 0], nodes[ring, 1]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)


def test_closed_form_shape_functions_equal_scikit_fem():
    r = np.random.default_rng(1).random((50, 2))
    N, dN = shape(r)
    N2, dN2 = serendipity(r)
    assert np.allclose(N, N2, atol=1e-13) and np.allclose(dN, dN2, atol=1e-12)


def test_ring_mesh_keeps_the_boundary_and_is_all_quad8_counter_clockwise():
    ring = _rect(0.0, 5.0, 0.0, 40.0, 2, 16)
    ring[1] += (0.0, -0.2)  # a curved bottom edge: its mid node is prescribed too
    nodes, el, (rnodes,) = mesh_rings([ring], 2.0)
    assert el.shape[1] == 8 and len(el) > 16
    assert np.array_equal(nodes[rnodes], ring)  # bit-identical boundary nodes
    a = _area(nodes, el)
    assert (a > 0).all()
    assert a.sum() == pytest.approx(5.0 * 40.0 + 0.5 * 2.5 * 0.2, rel=1e-12)  # 8-node polygons
    assert scaled_jacobian_of(nodes[el]).min() > 0.3


def test_ring_mesh_is_deterministic():
    ring = _rect(0.0, 5.0, 0.0, 40.0, 2, 16)
    a = mesh_rings([ring], 1.5)
    b = mesh_rings([ring], 1.5)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def _unit_quads(n):
    """n × n unit-square quad8 mesh (nodes, elements) and its boundary mid nodes."""
    from hipstab.engines.fem.mesh import block

    nodes, el = block(np.arange(n + 1.0), np.arange(n + 1.0))
    mids = np.unique(el[:, 4:].ravel())
    x, y = nodes[mids].T
    return nodes, el, mids[(x == 0) | (x == n) | (y == 0) | (y == n)]


def test_curving_leaves_straight_meshes_straight():
    nodes, el, bmids = _unit_quads(3)
    assert np.array_equal(curve_interior(nodes, el, bmids), nodes)


def test_curving_spreads_a_bent_boundary_edge_into_the_interior():
    nodes, el, bmids = _unit_quads(3)
    bent = nodes.copy()
    k = bmids[np.argmin(np.hypot(nodes[bmids, 0] - 1.5, nodes[bmids, 1]))]  # bottom, middle
    bent[k, 1] += 0.45  # into the element: nearly folds it with straight inner edges
    out = curve_interior(bent, el, bmids)
    corners = np.unique(el[:, :4])
    assert np.array_equal(out[corners], nodes[corners]) and np.array_equal(out[bmids], bent[bmids])
    inner = np.setdiff1d(np.unique(el[:, 4:]), bmids)
    assert np.abs(out[inner] - nodes[inner]).max() > 0.05  # the interior followed
    assert scaled_jacobian_of(out[el]).min() > scaled_jacobian_of(bent[el]).min() + 0.1
    # symmetric about x = 1.5: the interior's moves are mirror images
    mirror = {tuple(np.round(p, 9)): i for i, p in enumerate(nodes)}
    for i in inner:
        j = mirror[(round(3.0 - nodes[i, 0], 9), round(nodes[i, 1], 9))]
        assert out[j, 0] - nodes[j, 0] == pytest.approx(-(out[i, 0] - nodes[i, 0]), abs=1e-12)
        assert out[j, 1] - nodes[j, 1] == pytest.approx(out[i, 1] - nodes[i, 1], abs=1e-12)


def test_self_intersecting_outline_is_refused():
    bow = _ring([(0, 0), (4, 0), (0, 4), (4, 4)])
    with pytest.raises(MeshingError, match="intersects itself"):
        mesh_rings([bow], 1.0)


def test_locate_and_interpolate_invert_the_element_map():
    nodes, el, _ = mesh_rings([_rect(0.0, 6.0, 0.0, 12.0, 3, 6)], 2.0)
    geom = nodes[el]
    pts = np.random.default_rng(2).random((40, 2)) * (6.0, 12.0)
    e, xi = locate(geom, pts)
    assert np.allclose(interpolate(geom, e, xi), pts, atol=1e-10)
    affine = geom @ np.array([[2.0, 0.5], [-1.0, 3.0]]) + 7.0  # a field linear in x
    assert np.allclose(interpolate(affine, e, xi), pts @ np.array([[2.0, 0.5], [-1.0, 3.0]]) + 7.0)
