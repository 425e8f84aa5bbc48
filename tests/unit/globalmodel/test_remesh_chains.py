"""Outline resampling for remeshing (core/globalmodel/remesh.py)."""

import numpy as np

from hipstab.core.globalmodel.remesh import resample_chain


def test_resampling_a_straight_chain_spaces_it_evenly_and_keeps_its_ends():
    x = np.array([0.0, 0.25, 0.5, 1.25, 2.0, 6.0, 10.0])  # mids at their edges' middles
    xy = np.column_stack([x, np.zeros_like(x)])
    out = resample_chain(xy)
    assert np.array_equal(out[[0, -1]], xy[[0, -1]])
    assert np.allclose(np.diff(out[:, 0]), 10.0 / 6) and (out[:, 1] == 0).all()


def test_resampling_keeps_kinks_and_pinned_nodes():
    # an L: along x to (4, 0), then up to (4, 4); the kink is corner node 4
    xy = np.array([[0, 0], [0.5, 0], [1, 0], [3, 0], [4, 0], [4, 1], [4, 2], [4, 3], [4, 4]], float)
    out = resample_chain(xy)
    assert np.array_equal(out[4], xy[4])
    assert np.allclose(out[:5, 0], [0, 1, 2, 3, 4])
    pinned = np.zeros(len(xy), bool)
    pinned[2] = True
    out = resample_chain(xy, pinned)
    assert np.array_equal(out[2], xy[2]) and np.allclose(out[:3, 0], [0, 0.5, 1])


def test_resampling_follows_the_quadratic_edges():
    t = np.linspace(0, np.pi / 2, 9)  # nodes on a quarter circle, unevenly moved along it
    t = t + 0.05 * np.sin(4 * t)
    xy = np.column_stack([np.cos(t), np.sin(t)])
    out = resample_chain(xy)
    # still on the circle up to the quadratic edges' own error (≈ 6e-4 for π/8 edges)
    assert np.allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-3)
    ang = np.arctan2(out[:, 1], out[:, 0])
    assert np.allclose(np.diff(ang), np.pi / 16, atol=2e-3)
