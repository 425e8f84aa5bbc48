"""summary._final_nodes: the mesh after the last accepted move, a joint node moved once."""

import types

import numpy as np

from hipstab.feedback.outputs.summary import _final_nodes


class _History:
    remeshing = False

    def __init__(self, nodes, moves, dim=2):
        self._nodes, self._moves, self.dim = nodes, moves, dim

    def status(self, row):
        return "running"

    def mesh_nodes(self, row):
        return self._nodes

    def surface_row(self, name, field, row):
        assert field == "displacement" and row == 0
        return self._moves[name]


def test_a_node_two_surfaces_share_moves_once_by_the_last_surface():
    nodes = np.arange(12, dtype=float).reshape(6, 2)
    a, b = np.array([0, 1, 2]), np.array([2, 3, 4])  # node 2: a's end, b's start
    geometry0 = types.SimpleNamespace(surfaces={"a": types.SimpleNamespace(nodes=a, points=a),
                                                "b": types.SimpleNamespace(nodes=b, points=b)})
    moves = {"a": np.full((3, 2), 0.5), "b": np.full((3, 2), -0.25)}
    out = _final_nodes(_History(nodes, moves), geometry0, 0)
    assert np.array_equal(out[[0, 1]], nodes[[0, 1]] + 0.5)
    assert np.array_equal(out[[2, 3, 4]], nodes[[2, 3, 4]] - 0.25)  # set by b, as move_surfaces does
    assert np.array_equal(out[5], nodes[5])
