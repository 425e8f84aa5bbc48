"""3-D mesh motion: no move is no change, rigid boundary moves move the region rigidly,
prescribed moves are honoured exactly, edge points follow their prescribed ends, a small
inward move of a tube's outer surface keeps the elements good, other regions stay."""

import numpy as np
import pytest

from hipstab.engines.fem import solid3d as S
from hipstab.engines.fem.gmsh3d import rod_in_tube
from hipstab.engines.fem.motion3d import boundary_edge_points, move_points
from hipstab.engines.fem.quality3d import scaled_jacobian3d

A_IN, B_OUT, L = 5.0, 8.0, 6.0


@pytest.fixture(scope="module")
def tube():
    solid, names, _ = rod_in_tube(A_IN, B_OUT, (0.0, L), (0.0, L), size=2.0)
    mask = solid.region_mask("tube")
    bf = S.element_boundary_facets(solid, mask)
    fp = S.facet_points(solid, bf)
    r = np.hypot(*solid.points[fp].mean(axis=1)[:, :2].T)
    outer_f = bf[r > 0.5 * (A_IN + B_OUT)]
    outer_f = outer_f[np.abs(_flat_normals(solid, outer_f)[:, 2]) < 0.5]
    outer = np.unique(S.facet_points(solid, outer_f))
    return solid, mask, np.unique(fp), outer, outer_f


def _flat_normals(solid, facets):
    v = solid.points[solid.mesh.facets[:, facets].T]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def test_no_move_is_no_change(tube):
    solid, mask, bnd, outer, _ = tube
    for pres in ({}, {int(i): np.zeros(3) for i in outer}):
        new = move_points(solid, pres, mask)
        assert np.array_equal(new.points, solid.points)
        assert np.array_equal(new.mesh.doflocs.T, solid.points)


def test_rigid_translation_of_the_boundary_translates_every_region_point(tube):
    solid, mask, bnd, outer, _ = tube
    d = np.array([0.3, -0.2, 0.1])
    new = move_points(solid, {int(i): d for i in bnd}, mask)
    tube_pts = solid.region_nodes("tube")
    rod_pts = solid.region_nodes("rod")
    assert np.abs(new.points[tube_pts] - solid.points[tube_pts] - d).max() < 1e-10
    assert np.array_equal(new.points[rod_pts], solid.points[rod_pts])
    assert new.volume(mask) == pytest.approx(solid.volume(mask), rel=1e-12)


def test_prescribed_moves_are_honoured_and_other_regions_stay(tube):
    solid, mask, bnd, outer, _ = tube
    rng = np.random.default_rng(3)
    moves = {int(i): 0.05 * rng.standard_normal(3) for i in outer}
    inner = np.setdiff1d(bnd, outer)
    new = move_points(solid, moves, mask, held=inner)
    for i, d in moves.items():
        assert np.array_equal(new.points[i] - solid.points[i], d) or \
            np.abs(new.points[i] - solid.points[i] - d).max() < 1e-14
    assert np.array_equal(new.points[inner], solid.points[inner])
    rod_pts = solid.region_nodes("rod")
    assert np.array_equal(new.points[rod_pts], solid.points[rod_pts])
    free = np.setdiff1d(solid.region_nodes("tube"), bnd)
    assert np.abs(new.points[free] - solid.points[free]).max() > 1e-4   # the interior followed
    # a prescribed move wins over holding the point
    p = int(outer[0])
    both = move_points(solid, {p: np.array([0.0, 0.0, 0.05])}, mask, held=outer)
    assert np.allclose(both.points[p] - solid.points[p], [0.0, 0.0, 0.05], rtol=0, atol=1e-15)
    assert np.array_equal(both.points[outer[1:]], solid.points[outer[1:]])
    with pytest.raises(ValueError, match="cannot be moved"):
        move_points(solid, {int(rod_pts[0]): np.ones(3)}, mask)


def test_edge_points_follow_their_prescribed_ends(tube):
    solid, mask, bnd, outer, outer_f = tube
    corners = np.unique(solid.mesh.facets[:, outer_f])
    moves = {int(i): np.array([0.0, 0.0, 0.01 * solid.points[i, 2]]) for i in corners}   # a stretch
    new = move_points(solid, moves, mask)
    e = boundary_edge_points(solid, mask)
    on = np.isin(e[:, 0], corners) & np.isin(e[:, 1], corners)
    assert on.sum() > 10
    d = new.points - solid.points
    assert np.abs(d[e[on, 2]] - 0.5 * (d[e[on, 0]] + d[e[on, 1]])).max() < 1e-14


def test_a_small_inward_move_of_the_outer_surface_keeps_quality(tube):
    solid, mask, bnd, outer, outer_f = tube
    n = S.point_normals(solid, outer_f)
    inner = np.setdiff1d(bnd, outer)
    ends = bnd[(solid.points[bnd, 2] < 1e-9) | (solid.points[bnd, 2] > L - 1e-9)]
    moves = {int(i): -0.2 * n[i] for i in outer}
    new = move_points(solid, moves, mask, held=np.setdiff1d(np.union1d(inner, ends), outer))
    before = scaled_jacobian3d(solid, mask).min()
    after = scaled_jacobian3d(new, mask).min()
    assert after >= 0.9 * before
    r_new = np.hypot(*new.points[outer, :2].T)
    assert np.abs(r_new - (B_OUT - 0.2)).max() < 0.05          # the outer surface moved in
    # volume lost ≈ the moved ring's area × 0.2 mm (2π b L − the shrink's second order)
    lost = solid.volume(mask) - new.volume(mask)
    expected = np.pi * (B_OUT**2 - (B_OUT - 0.2) ** 2) * L
    assert lost == pytest.approx(expected, rel=0.02)
