"""Sharp tips at the joint of two outline surfaces, rebuilt before remeshing
(src/hipstab/globalmodel/bone_remesh.py: tip_angle, rebuild_tip, _ring)."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hipstab.engines.fem.quality import scaled_jacobian_of
from hipstab.engines.fem.remesh import mesh_rings
from hipstab.globalmodel.bone_remesh import (TIP_DEG, Chain, _ring, rebuild_tip, straighten_tip,
                                             tip_angle)

GATE = 0.2  # the distortion threshold a remeshed bone must pass ([run] min_scaled_jacobian)


def _line(p, q, edges):
    t = np.linspace(0.0, 1.0, 2 * edges + 1)[:, None]
    return np.asarray(p, float) + t * (np.asarray(q, float) - np.asarray(p, float))


def _wall(d, lag, ramp=2.0, w=5, h=10):
    """Chains bottom, right, top, left of a w × h mm wall (1 mm quadratic edges, the bone on
    the left) whose top-left corner resorbed by ``d`` mm into both faces (growing linearly
    over ``ramp`` mm toward the corner) while the joint of the top and left surfaces moved by
    ``lag`` mm only: the spike remodeling leaves where a joint moves with one surface."""
    g = lambda s: d * np.clip(1.0 - s / ramp, 0.0, 1.0)  # noqa: E731
    top = _line([w, h], [0, h], w)
    top[:, 1] -= g(top[:, 0])
    left = _line([0, h], [0, 0], h)
    left[:, 0] += g(h - left[:, 1])
    top[-1] = left[0] = [lag, h - lag]
    return [_line([0, 0], [w, 0], w), _line([w, 0], [w, h], h), top, left]


def _worst(ring_xy, size=1.0):
    xy, el, _ = mesh_rings([ring_xy], size)
    return float(scaled_jacobian_of(xy[el]).min())


def _placed_ring(chains, pin_joint=False, held_left=False):
    """The ring `_ring` builds from the wall's chains as outline chains of one node array."""
    nodes, ids, start = [], [], 0
    total = sum(len(c) - 1 for c in chains)
    for c in chains:
        nodes.append(c[:-1])
        ids.append(np.arange(start, start + len(c)) % total)
        start += len(c) - 1
    nodes = np.vstack(nodes)
    pinned = np.zeros(len(nodes), bool)
    pinned[ids[2][-1]] = pin_joint
    outline = [Chain(i, resample=not (held_left and k == 3), surface=f"s{k}") for k, i in enumerate(ids)]
    xy, _ = _ring(outline, nodes, pinned, None)
    return xy


def test_tip_angle_of_a_corner_and_of_curved_edges_bending_into_it():
    corner = _wall(0.0, 0.0)
    assert tip_angle(corner[2], corner[3]) == pytest.approx(90.0)
    spiky = _wall(0.35, 0.05)
    assert tip_angle(spiky[2], spiky[3]) < 10.0  # the straight chords alone make 64°
    folded = _wall(0.5, 0.0)
    assert tip_angle(folded[2], folded[3]) < 0.0  # the edges' tangents crossed: folded


def test_a_spiky_joint_that_failed_the_gate_is_rebuilt_and_meshes_well():
    chains = _wall(0.35, 0.05)
    raw = np.vstack([c[:-1] for c in chains])
    assert _worst(raw) < GATE  # what a remesh of this outline gave (0.16)
    a, b = rebuild_tip(chains[2], chains[3])
    # the joint moved to where the two faces (the lines through the next two corners) meet
    for face in (a[-5:-2:2], b[2:5:2]):
        u, v = face[1] - face[0], a[-1] - face[0]
        assert abs(u[0] * v[1] - u[1] * v[0]) < 1e-12
    assert tip_angle(a, b) > 90.0
    assert rebuild_tip(a, b) is None  # nothing left to rebuild
    assert _worst(_placed_ring(chains)) > 0.7


def test_a_held_joint_and_a_plain_corner_are_left_as_they_are():
    chains = _wall(0.35, 0.05)
    held = _placed_ring(chains, pin_joint=True)
    assert np.array_equal(held[np.flatnonzero((held == chains[3][0]).all(axis=1))], chains[3][:1])
    square = _wall(0.0, 0.0)
    assert rebuild_tip(square[2], square[3]) is None
    assert tip_angle(square[2], square[3]) >= TIP_DEG


@settings(max_examples=25, deadline=None)
@given(d=st.floats(0.02, 0.5), lag=st.floats(0.0, 0.1), ramp=st.floats(1.25, 3.0))
def test_the_remeshed_ragged_corner_passes_the_remesh_threshold(d, lag, ramp):
    """Over resorption depths up to half an element spread over more than one element
    edge, and joint lags: the outline `_ring` gives meshes to a worst scaled Jacobian above
    the remesh threshold (0.3), the rebuilt tip (if any) lies within one edge of the old
    joint and is no sharper than 45°. (Resorption confined to the joint's own edge is a
    groove, not a spike beyond the faces, and is left as it is: d 0.5, lag 0.0625, ramp 1
    meshes to 0.15 — docs/remeshing.md.)"""
    chains = _wall(d, lag, ramp)
    xy = _placed_ring(chains)
    assert _worst(xy) >= 0.3
    joint = xy[sum(len(c) - 1 for c in chains[:3])]
    assert np.linalg.norm(joint - chains[3][0]) <= 1.0 + 1e-9
    rebuilt = rebuild_tip(chains[2], chains[3])
    if rebuilt is not None:
        assert tip_angle(*rebuilt) >= TIP_DEG


def test_at_an_interface_end_the_free_edge_is_straightened_and_the_interface_kept():
    """The joint stays (an interface end: the left chain is not resampled); the top
    surface's last edge, resorbed 0.5 mm and curved down into the joint, is made straight."""
    chains = _wall(0.5, 0.0)
    chains[3] = _line([0, 10], [0, 0], 10)  # the interface, straight and kept
    chains[2][-1] = [0.0, 10.0]
    before = tip_angle(chains[2], chains[3])
    a, b = straighten_tip(chains[2], chains[3], True, False)
    assert before < TIP_DEG < tip_angle(a, b)
    assert np.array_equal(b, chains[3]) and np.array_equal(a[-1], chains[2][-1])
    assert a[-2] == pytest.approx(0.5 * (a[-3] + a[-1]))
    raw = np.vstack([c[:-1] for c in chains])
    xy = _placed_ring(chains, held_left=True)
    n_left = len(chains[3]) - 1
    assert np.array_equal(xy[-n_left:], chains[3][:-1])  # the interface nodes, exactly
    assert _worst(raw) < 0.65 < 0.7 < _worst(xy)  # 0.625 → 0.756


def test_a_pit_beside_a_corner_is_the_outline_s_own_shape_and_kept():
    """A 3 mm pit in a 5 mm top of two edges: steep faces run into both joints (a sharp tip)
    but the joints do not stand out beyond them, so nothing is rebuilt or straightened."""
    top = np.array([[5, 10], [3.75, 10 - 3 * np.sin(np.pi / 4)], [2.5, 7], [1.25, 10 - 3 * np.sin(np.pi / 4)],
                    [0, 10]], float)
    left = _line([0, 10], [0, 0], 10)
    right = _line([5, 0], [5, 10], 10)
    assert tip_angle(top, left) < TIP_DEG and tip_angle(right, top) < TIP_DEG
    assert rebuild_tip(top, left) is None and straighten_tip(top, left, True, False) is None
    assert straighten_tip(right, top, False, True) is None
