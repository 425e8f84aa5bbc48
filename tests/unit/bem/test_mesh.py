import numpy as np
import pytest

from hipstab.engines.bem import Arc, Fixed, Free, Line, Mesh, Roller, Segment
from hipstab.engines.bem.discretisation import discretise

from hipstab.engines.bem.benchmarks import lame_quarter, rectangle


def test_open_chain_rejected():
    segs = [
        Segment(Line((0, 0), (1, 0)), 1, Free()),
        Segment(Line((1, 0), (1, 1)), 1, Free()),
        Segment(Line((1, 1), (0, 1.01)), 1, Free()),
        Segment(Line((0, 1), (0, 0)), 1, Roller()),
    ]
    with pytest.raises(ValueError, match="not closed"):
        Mesh(segs)


def test_clockwise_chain_rejected():
    c = [(0, 0), (0, 1), (1, 1), (1, 0)]
    segs = [Segment(Line(c[k], c[(k + 1) % 4]), 1, Free()) for k in range(4)]
    with pytest.raises(ValueError, match="counter-clockwise"):
        Mesh(segs)


def test_clockwise_arc_chain_rejected():
    # full circle travelled clockwise
    with pytest.raises(ValueError, match="counter-clockwise"):
        Mesh([Segment(Arc((0, 0), 1.0, 2 * np.pi, 0.0), 4, Fixed())])


def test_closure_tolerance_is_relative():
    s = 1e-3  # a 1 µm cell closes with a 1e-15 mm gap
    c = [(0, 0), (s, 0), (s, s), (0, s)]
    Mesh([Segment(Line(c[k], c[(k + 1) % 4]), 1, Free()) for k in range(3)]
         + [Segment(Line((0, s), (1e-15, 0)), 1, Roller())])


@pytest.mark.parametrize("bad", [
    lambda: Segment(Line((0, 0), (1, 0)), 0, Free()),
    lambda: Line((1, 1), (1, 1)),
    lambda: Arc((0, 0), -1.0, 0, 1),
    lambda: Arc((0, 0), 1.0, 0, 0),
    lambda: Segment(Line((0, 0), (1, 0)), 1, "free"),
    lambda: Mesh([]),
])
def test_invalid_values_rejected(bad):
    with pytest.raises((ValueError, TypeError)):
        bad()


def test_value_objects_are_frozen():
    line = Line((0, 0), (1, 0))
    with pytest.raises(AttributeError):
        line.p0 = (1, 1)
    assert Line([0, 0], [1, 0]) == line


def test_area_of_lame_quarter():
    assert lame_quarter(2).area == pytest.approx(np.pi / 4 * (4 - 1))


def test_nodes_lie_on_curves_and_normals_point_out():
    d = discretise(lame_quarter(3))
    r = np.linalg.norm(d.nodes, axis=1)
    outer, bore = d.segment_slices[1], d.segment_slices[3]
    assert np.allclose(r[outer], 2.0) and np.allclose(r[bore], 1.0)
    assert np.allclose(d.normals[outer], d.nodes[outer] / 2.0)
    assert np.allclose(d.normals[bore], -d.nodes[bore])
    # every collocation point lies on the curve of its segment
    rc = np.linalg.norm(d.colloc_points, axis=1)
    assert np.allclose(rc[bore], 1.0) and np.allclose(rc[outer], 2.0)


def test_corner_copies_share_displacement_where_possible():
    from hipstab.engines.bem import Fixed
    from hipstab.engines.bem.benchmarks import kirsch_quarter

    d = discretise(lame_quarter(2))  # roller/free/roller/pressure: every corner shared
    assert d.corner_pairs == ((4, 5), (13, 14), (18, 19), (27, 0))
    for a, b in d.corner_pairs:
        assert d.colloc_on_node[a] and np.allclose(d.colloc_points[a], d.nodes[a])
    # collinear rollers (Kirsch split line) and fixed–fixed corners keep separate copies,
    # collocated inside their elements
    dk = discretise(kirsch_quarter())
    first = dk.segment_slices[1].start
    assert all(b != first for _, b in dk.corner_pairs)
    assert not dk.colloc_on_node[first]
    c = [(0, 0), (1, 0), (1, 1), (0, 1)]
    df = discretise(Mesh([Segment(Line(c[k], c[(k + 1) % 4]), 1, Fixed() if k < 2 else Free()) for k in range(4)]))
    assert (2, 3) not in df.corner_pairs  # fixed–fixed at (1, 0)
    assert (5, 6) in df.corner_pairs  # fixed–free at (1, 1)


def test_row_layout_double_nodes():
    m = rectangle(2.0, 1.0, 1.0, 1.0, n=(1, 2, 3, 4))
    d = discretise(m)
    sizes = [sl.stop - sl.start for sl in d.segment_slices]
    assert sizes == [3, 5, 7, 9]
    assert d.segment_slices[0].start == 0 and d.segment_slices[-1].stop == d.n_nodes
    for k, sl in enumerate(d.segment_slices):
        nxt = d.segment_slices[(k + 1) % 4]
        assert np.allclose(d.nodes[sl.stop - 1], d.nodes[nxt.start])  # corner copies
    assert np.allclose(d.normals[d.segment_slices[0]], [0, -1])
    assert np.allclose(d.normals[d.segment_slices[1]], [1, 0])


def test_element_geometry_matches_reference_map_and_is_exact():
    from hipstab.engines.bem.geometry import element_map

    d = discretise(lame_quarter(2))
    e = np.repeat(np.arange(len(d.jac)), 5)
    xi = np.tile(np.linspace(-1, 1, 5), len(d.jac))
    x, t, n = d.geometry(e, xi)
    base, lin, radius, theta0, dtheta = d.table[0:2].T, d.table[2:4].T, *d.table[4:7]
    xr, dxr = element_map(base[e], lin[e], radius[e], theta0[e], dtheta[e], xi)
    assert np.allclose(x, xr) and np.allclose(t, dxr / d.jac[e][:, None])
    arcs = radius[e] > 0
    assert np.allclose(np.linalg.norm(x[arcs], axis=1), radius[e][arcs])  # exact arc
    assert np.allclose(np.einsum("ki,ki->k", t, n), 0.0)
