"""Front geometry helpers: arcs through three nodes, re-seeding, smoothing."""

import math

import numpy as np

from core.bem import Arc, Line
from core.local.front import arc_through, element_curves, resample, smooth_increments


def test_arc_through_three_points_passes_through_them_in_order():
    for pts in ([(1, 0), (0, 1), (-1, 0)], [(-1, 0), (0, 1), (1, 0)], [(0, -1), (1, 0), (0, 1)]):
        a = arc_through(*pts)
        assert isinstance(a, Arc)
        assert np.allclose(a.start, pts[0]) and np.allclose(a.end, pts[2])
        assert np.allclose(a.point(0.5), pts[1])


def test_collinear_nodes_give_a_line():
    assert isinstance(arc_through((0, 0), (1, 0), (2, 0)), Line)
    assert len(element_curves(np.array([[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]]))) == 2


def test_resample_equal_arc_length_on_a_circle():
    th = np.linspace(0, math.pi / 2, 7) ** 1.5 / (math.pi / 2) ** 0.5
    pts = np.stack([np.cos(th), np.sin(th)], -1)
    out = resample(pts, 9)
    seg = np.linalg.norm(np.diff(out, axis=0), axis=1)
    assert np.allclose(seg, seg.mean(), rtol=3e-3)
    assert np.allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-2)  # natural-spline ends: ~0.6 % here
    assert np.allclose(out[[0, -1]], pts[[0, -1]])


def test_smoothing_keeps_ends_and_uniform_moves():
    d = np.ones((5, 2))
    assert np.allclose(smooth_increments(d, 0.25), d)
    z = np.array([[0, 0], [0, 1], [0, -1], [0, 1], [0, 0]], float)
    s = smooth_increments(z, 0.25)
    assert np.abs(s[1:-1]).max() < 1 and np.allclose(s[[0, -1]], z[[0, -1]])
