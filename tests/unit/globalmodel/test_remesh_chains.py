"""Outline resampling for remeshing (src/hipstab/globalmodel/bone_remesh.py)."""

import numpy as np

import pytest

from hipstab.engines.fem.remesh import Grading
from hipstab.globalmodel.bone_remesh import refine_chain, resample_chain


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


def test_graded_resampling_follows_the_wanted_spacing():
    # a straight 10 mm chain of 5 edges; wanted edge length 0.5 mm at x = 0, growing 0.2 mm/mm
    x = np.linspace(0.0, 10.0, 11)
    xy = np.column_stack([x, np.zeros_like(x)])
    grading = Grading(near=[[0.0, 0.0]], fine_mm=0.5, size_mm=4.0)
    out = resample_chain(xy, spacing=grading)
    assert np.array_equal(out[[0, -1]], xy[[0, -1]]) and (out[:, 1] == 0).all()
    edges = np.diff(out[0::2, 0])
    assert (np.diff(edges) > 0).all()  # finer toward the focus point
    # refining: ⌈∫ ds / spacing⌉ edges (never fewer than before), graded alike
    new, where = refine_chain(xy, None, grading)
    wanted = np.log1p(0.2 * 10.0 / 0.5) / 0.2  # ∫₀¹⁰ dx / (0.5 + 0.2 x)
    assert (len(new) - 1) // 2 == int(np.ceil(wanted)) and where[0] == 0 and where[-1] == len(new) - 1
    assert np.diff(new[0::2, 0])[0] == pytest.approx(0.5, rel=0.25)


def test_a_grading_is_capped_at_the_inside_size():
    g = Grading(near=[[0.0, 0.0], [1.0, 0.0]], fine_mm=0.625, size_mm=4.0)
    assert g(np.array([[0.5, 0.0], [0.0, 5.0], [0.0, 100.0]])).tolist() == pytest.approx(
        [0.625 + 0.2 * 0.5, 0.625 + 0.2 * 5.0, 4.0])
    assert g.reach_mm == pytest.approx((4.0 - 0.625) / 0.2)
