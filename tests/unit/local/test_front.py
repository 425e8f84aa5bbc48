"""Front geometry helpers: arcs through three nodes, re-seeding, smoothing."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.engines.bem import Arc, Line
from hipstab.local.front import arc_through, element_curves, resample, smooth_increments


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


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 17), st.integers(0, 2**32 - 1))
def test_compiled_natural_spline_equals_scipy(k, seed):
    """The re-seeding spline is scipy's natural CubicSpline (a straight line for 2 points)."""
    from scipy.interpolate import CubicSpline

    from hipstab.local.front import _natural_spline_dense

    rng = np.random.default_rng(seed)
    s = np.r_[0.0, np.cumsum(rng.uniform(0.05, 1.0, k - 1))]
    pts = rng.normal(size=(k, 2))
    q = np.linspace(0.0, s[-1], 97)
    ref = (CubicSpline(s, pts, axis=0, bc_type="natural")(q) if k > 2
           else pts[0] + (q / s[-1])[:, None] * (pts[1] - pts[0]))
    assert np.allclose(_natural_spline_dense(pts, s, 97), ref, rtol=0, atol=1e-12 * (1 + np.abs(ref).max()))
