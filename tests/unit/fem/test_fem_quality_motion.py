import numpy as np

from hipstab.core.fem import MeshBuilder, check_quality, move_nodes, scaled_jacobian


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
