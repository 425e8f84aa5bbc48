import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hipstab.engines.fem import MeshBuilder, check_quality, move_nodes, scaled_jacobian


def test_scaled_jacobian_and_motion():
    b = MeshBuilder()
    b.add_block("bone", np.linspace(0, 4, 5), np.linspace(0, 4, 5))
    m = b.build()
    assert np.allclose(scaled_jacobian(m), 1.0)
    top = np.flatnonzero(np.isclose(m.nodes[:, 1], 4.0))
    bottom = np.flatnonzero(np.isclose(m.nodes[:, 1], 0.0))
    m2 = move_nodes(m, {int(i): (0.0, -1.0) for i in top}, m.region_mask("bone"), held=bottom)
    assert np.allclose(m2.nodes[top, 1], 3.0)
    mid = np.flatnonzero(np.isclose(m.nodes[:, 1], 2.0))
    assert np.all((m2.nodes[mid, 1] < 2.0) & (m2.nodes[mid, 1] > 1.0))  # interior follows
    ok, worst = check_quality(m2)
    assert ok and worst > 0.9


def _square_with_mid(a):
    """A 2 mm square whose bottom edge's mid node sits at a (0..1) along it."""
    return np.array([[[0, 0], [2, 0], [2, 2], [0, 2], [2 * a, 0], [2, 1], [1, 2], [0, 1]]], float)


def test_the_edge_ratio_sees_a_mid_node_creeping_to_a_corner_where_the_scaled_jacobian_does_not():
    from hipstab.engines.fem.quality import edge_ratio_of, scaled_jacobian_of

    near = _square_with_mid(0.26)  # one step from folding at the left corner
    assert edge_ratio_of(near)[0] == pytest.approx(0.04)
    assert scaled_jacobian_of(near)[0] > 0.3  # what made the Table 6 run fold unannounced
    assert scaled_jacobian_of(_square_with_mid(0.24))[0] < 0  # folded


@given(st.floats(0.05, 0.95), st.floats(0, 2 * np.pi), st.floats(0.1, 10), st.floats(-5, 5))
def test_the_edge_ratio_is_its_formula_and_invariant_under_similarity(a, angle, scale, shift):
    from hipstab.engines.fem.quality import edge_ratio_of

    g = _square_with_mid(a)
    c, s = np.cos(angle), np.sin(angle)
    moved = scale * g @ np.array([[c, s], [-s, c]]) + shift
    expected = min(4 * a - 1, 3 - 4 * a, 1.0)
    assert edge_ratio_of(moved)[0] == pytest.approx(expected, abs=1e-9)
