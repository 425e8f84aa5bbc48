"""global_3d's ``moved``: no move gives the same geometry; a smoothed 0.2 mm inward move of the
calcar face and the periosteal surface moves exactly the given points, keeps the interface, the
stem, the support and the unmoved surfaces, renews the normals and keeps pairs, load sets and
loads, loses Σ move·area of bone volume; an interface point slides by ``node_displacements``;
(slow) the two-state analysis runs on the moved geometry with a finite stimulus ≥ 0."""

import numpy as np
import pytest

from hipstab.engines.fem.quality import check_quality
from hipstab.engines.fem.quality3d import scaled_jacobian3d
from hipstab.globalmodel import two_state_analysis
from hipstab.globalmodel.surface3d import (joint_moves, point_areas, renormalised, smooth_on_surface, surface_neighbours)
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_3d.model import Global3DModel

MOVED = ("calcar", "periosteal")


@pytest.fixture(scope="module")
def femur():
    m = Global3DModel()
    return m, m.build("coarse", M["titanium"])


def inward_move(g, depth=0.2):
    """(k, 3) rows per moved surface and the first-order volume Σ m·area (mm³, < 0 inward):
    −depth along the normals, 0 on the interface, the support and the unmoved surfaces' points,
    smoothed once on each surface (the kept points reset to 0), joints by ``joint_moves``."""
    solid, surf = g.mesh, g.surfaces
    keep = np.concatenate([g.interface.pairs.bone, g.load_sets["bottom"]]
                          + [s.points for k, s in surf.items() if k not in MOVED])
    fields, volume = {}, 0.0
    for name in MOVED:
        s = surf[name]
        kept = np.isin(s.points, keep)
        f = smooth_on_surface(s, surface_neighbours(solid, s), np.where(kept, 0.0, -depth))
        f[kept] = 0.0
        fields[name] = f
        volume += float(f @ point_areas(solid, s))
    d = joint_moves(surf, fields)
    return {k: np.array([d[p] for p in surf[k].points.tolist()]) for k in MOVED}, volume


@pytest.fixture(scope="module")
def moved(femur):
    m, g = femur
    rows, volume = inward_move(g)
    return rows, volume, m.moved(g, rows)


def test_no_move_gives_the_same_geometry(femur):
    m, g = femur
    assert m.moved(g, {}) is g
    zero = {k: np.zeros((len(s.points), 3)) for k, s in g.surfaces.items()}
    assert m.moved(g, zero) is g
    assert m.moved(g, {}, node_displacements={int(g.interface.pairs.bone[0]): np.zeros(3)}) is g


def test_inward_move_keeps_interface_stem_and_support_and_loses_its_volume(femur, moved):
    m, g = femur
    rows, volume, g2 = moved
    P0, P1 = g.mesh.points, g2.mesh.points
    for k in MOVED:                                        # the given points moved exactly
        assert np.abs(P1[g.surfaces[k].points] - P0[g.surfaces[k].points] - rows[k]).max() < 1e-12
    kept = np.concatenate([g.interface.pairs.bone, g.interface.pairs.stem, g.mesh.region_nodes("stem"),
                           g.load_sets["bottom"], g.surfaces["endosteal"].points,
                           g.surfaces["lateral_corner"].points])
    assert np.array_equal(P1[kept], P0[kept])
    moved_pts = np.flatnonzero(np.any(P1 != P0, axis=1))
    assert len(moved_pts) > len(g.surfaces["periosteal"].points)    # interior points followed
    bone = g.mesh.region_mask("bone")
    lost = g.mesh.volume(bone) - g2.mesh.volume(bone)
    print(f"volume lost {lost:.1f} mm³, Σ move·area {-volume:.1f} mm³ ({lost / -volume - 1:+.2%})")
    assert lost == pytest.approx(-volume, rel=0.05)
    assert lost > 0.2 * 0.8 * point_areas(g.mesh, g.surfaces["periosteal"]).sum()
    # connectivity, pairs, load sets, supports and loads as built; normals renewed
    assert np.array_equal(g2.mesh.tets, g.mesh.tets) and g2.interface is g.interface
    assert g2.load_sets is g.load_sets and np.array_equal(g2.fixed_dofs, g.fixed_dofs)
    assert np.array_equal(m.loads(g2, moment_Nmm=8e4, axial_N=1e3), m.loads(g, moment_Nmm=8e4, axial_N=1e3))
    for k, s in g2.surfaces.items():
        assert np.array_equal(s.points, g.surfaces[k].points) and np.array_equal(s.facets, g.surfaces[k].facets)
        assert np.array_equal(s.normals, renormalised(g2.mesh, s).normals)
        assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    tilt = g2.surfaces["calcar"].normals - g.surfaces["calcar"].normals
    assert 0 < np.abs(tilt).max() < 0.2                   # the smoothed field tilts the face a little
    # quality: no element below 90 % of min(its own, 0.2); check_quality dispatches to 3-D
    q0, q1 = scaled_jacobian3d(g.mesh, bone), scaled_jacobian3d(g2.mesh, bone)
    assert np.all(q1 >= 0.9 * np.minimum(q0, 0.2))
    assert check_quality(g2.mesh, "bone", 0.0) == (True, float(q1.min()))


def test_an_interface_point_slides_by_node_displacements(femur):
    m, g = femur
    pr = g.interface.pairs
    top = int(pr.bone[np.argmax(g.mesh.points[pr.bone, 2])])     # a point of the proximal end
    d = np.array([0.0, 0.0, -0.05])
    g2 = m.moved(g, {}, node_displacements={top: d})
    P0, P1 = g.mesh.points, g2.mesh.points
    assert np.array_equal(P1[top], P0[top] + d)
    others = np.setdiff1d(np.concatenate([pr.bone, g.mesh.region_nodes("stem")]), [top])
    assert np.array_equal(P1[others], P0[others])


@pytest.mark.slow
def test_two_state_analysis_runs_on_the_moved_geometry(femur, moved):
    m, g = femur
    g2 = moved[2]
    res = two_state_analysis(g2, 0.6, 0.01, m.loads(g2, moment_Nmm=8e4, axial_N=1e3))
    assert res.equilibrium, res.reason
    assert set(res.stimulus) == set(g2.surfaces)
    for k, s in g2.surfaces.items():
        v = res.stimulus[k]
        assert v.shape == (len(s.points),) and np.isfinite(v).all() and (v >= 0).all()
    print({k: float(np.median(v)) for k, v in res.stimulus.items()}, res.timings["total_s"])


def test_elastic_high_order_option_raises_the_worst_quality_and_keeps_the_mesh(femur):
    """``high_order = "elastic"`` keeps the elements, the interface and the bone's remodeling
    surfaces point for point (it moves interior points and some of the stem's free boundary);
    the bone's worst tet10 from 0.014 to ≈ 0.12 on the coarse mesh (the straight-sided
    tetrahedra's own worst, 0.151, bounds what curving can reach)."""
    m, g = femur
    g2 = Global3DModel(high_order="elastic").build("coarse", M["titanium"])
    assert np.array_equal(g2.mesh.tets, g.mesh.tets) and list(g2.surfaces) == list(g.surfaces)
    assert np.array_equal(g2.interface.pairs.bone, g.interface.pairs.bone)
    kept = np.concatenate([g.interface.pairs.bone, g.interface.pairs.stem] + [s.points for s in g.surfaces.values()])
    assert np.array_equal(g2.mesh.points[kept], g.mesh.points[kept])
    assert np.any(g2.mesh.points != g.mesh.points)
    _, w0 = check_quality(g.mesh, "bone", 0.2)
    _, w1 = check_quality(g2.mesh, "bone", 0.2)
    print(f"bone worst {w0:.3f} -> {w1:.3f}")
    assert w0 < 0.05 < 0.1 < w1 < 0.2
    with pytest.raises(ValueError):
        Global3DModel(high_order="magic")
