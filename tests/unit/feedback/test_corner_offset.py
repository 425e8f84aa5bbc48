"""Kinks of a moving free surface with [remodeling] offset_corners (src/hipstab/feedback/iteration.py)."""

import types

import numpy as np
import pytest

from hipstab.feedback.iteration2d import corner_factors
from hipstab.globalmodel.geometry import chain_normals


def _corner_angle(xy, i):
    a, b = xy[i - 2] - xy[i], xy[i + 2] - xy[i]
    return np.degrees(np.arccos(a @ b / np.linalg.norm(a) / np.linalg.norm(b)))


def _l_chain():
    """Along +x to (4, 0), then along +y: a convex 90° corner (bone on the left) at node 8."""
    s = np.linspace(0.0, 4.0, 9)
    return np.vstack([np.column_stack([s, 0 * s]), np.column_stack([4 + 0 * s[1:], s[1:]])])


@pytest.mark.parametrize("offset", [False, True])
def test_a_resorbing_convex_corner_keeps_its_angle_only_when_offset(offset):
    xy = _l_chain()
    move = np.full(len(xy), -0.05)  # uniform resorption, 0.05 mm
    if offset:
        move = move * corner_factors(xy, move)
    xy = xy + move[:, None] * chain_normals(xy)
    if offset:  # the corner of the offset outline, 0.05 mm in from both faces
        assert xy[8] == pytest.approx([3.95, 0.05], abs=1e-12)
        assert _corner_angle(xy, 8) == pytest.approx(90.0, abs=1e-9)
    else:  # the corner lags behind its faces: the outline sharpens there
        assert xy[8] == pytest.approx([4.0 - 0.05 / np.sqrt(2.0), 0.05 / np.sqrt(2.0)], abs=1e-12)
        assert _corner_angle(xy, 8) < 89.0


def test_factors_only_at_kinks_whose_front_stays_sharp():
    xy = _l_chain()
    out = np.ones(len(xy))
    assert corner_factors(xy, out).tolist() == out.tolist()  # a convex corner growing: rounds
    reflex = xy[::-1].copy()  # the same corner, bone on the other side
    f = corner_factors(reflex, out)
    assert f[8] == pytest.approx(np.sqrt(2.0)) and np.delete(f, 8).tolist() == [1.0] * 16
    smooth = np.column_stack([np.cos(np.linspace(0, 1, 17)), np.sin(np.linspace(0, 1, 17))])
    assert (corner_factors(smooth, -out) == 1.0).all()  # no kink
    sharp = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.5, 0.2], [1.0, 0.4]])  # a 158° turn
    assert corner_factors(sharp, -np.ones(5))[2] == 2.0  # capped


def test_the_joint_of_two_resorbing_surfaces_moves_to_their_offsets_meeting_point():
    from hipstab.feedback.iteration2d import joint_move as _joint_move

    # a surface along -x (bone below) ends at the outer top corner, the next runs down (bone
    # to its right, +x): a convex corner; both faces resorb 0.1 mm
    t_in, t_out = np.array([-1.0, 0.0]), np.array([0.0, -1.0])
    n_in, n_out = np.array([0.0, 1.0]), np.array([-1.0, 0.0])
    d = _joint_move(t_in, t_out, n_in, n_out, -0.1, -0.1)
    assert d == pytest.approx([0.1, -0.1])  # 0.1 mm in from both faces
    assert _joint_move(t_in, t_out, n_in, n_out, 0.1, 0.1) is None  # growing: rounds off
    assert _joint_move(t_in, t_in, n_in, n_in, -0.1, -0.1) is None  # straight on: no corner
    assert _joint_move(t_in, np.array([-1.0, -0.1]), n_in, n_in, -0.1, -0.1) is None  # 6° turn


def test_a_node_two_surfaces_share_moves_once():
    """The joint of two surfaces moves once, by the last surface's move (the one the mesh
    motion applies last), and both rows record it: the history says what the node did; other
    nodes keep their own moves."""
    from hipstab.feedback.iteration2d import free_moves

    a, b = np.array([0, 1, 2]), np.array([2, 3, 4])
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0]])
    surfaces = {"a": types.SimpleNamespace(nodes=a, normals=np.tile([0.0, -1.0], (3, 1))),
                "b": types.SimpleNamespace(nodes=b, normals=np.tile([1.0, 0.0], (3, 1)))}
    g = types.SimpleNamespace(surfaces=surfaces, mesh=types.SimpleNamespace(nodes=xy))
    d = free_moves(g, {"a": np.full(3, 0.1), "b": np.full(3, -0.2)}, 1.0)
    assert np.array_equal(d["a"][-1], d["b"][0])
    assert np.allclose(d["a"][-1], [-0.2, 0.0])                  # b is the last surface
    assert np.allclose(d["a"][0], [0.0, -0.1]) and np.allclose(d["b"][-1], [-0.2, 0.0])
