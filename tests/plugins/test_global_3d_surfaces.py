"""global_3d's remodeling surfaces (periosteal, endosteal, calcar cut, flat lateral top): areas
against the idealised geometry's, roles, outward normals, a partition of the bone's free
boundary; and a demonstration of the 3-D geometry layer: the calcar face and the periosteal
surface moved in by a smoothed 0.2 mm field, the bone's points following."""

import numpy as np
import pytest

from hipstab.engines.fem import solid3d as S
from hipstab.engines.fem.motion3d import move_points
from hipstab.engines.fem.quality3d import check_quality3d, scaled_jacobian3d
from hipstab.globalmodel.surface3d import joint_moves, point_areas, smooth_on_surface, surface_neighbours
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_3d.model import Global3DModel


@pytest.fixture(scope="module")
def femur():
    m = Global3DModel()
    g = m.build("coarse", M["titanium"])
    return m, g, m.remodeling_surfaces(g)


def _phi(n=200_001):
    return np.linspace(0.0, 2 * np.pi, n)


def _trapz(y, x):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def idealised_areas(m: Global3DModel) -> dict[str, float]:
    """The areas (mm²) of the idealised circular variant-A geometry: cylinders in closed form,
    the taper's frustum and the cut faces as integrals over the angle φ about the axis (the
    cut plane z = z0 + s x, z0 = L − drop/2, s = drop / 2R, met by radius a + b z)."""
    R, r, L, drop = m.outer_radius, m.canal_radius, m.bone_length, m.calcar_drop
    zt, b = L - m.taper_length, m.taper / m.taper_length
    tip = L - m.embedded_length
    z0, s = L - drop / 2, drop / (2 * R)
    phi = _phi()
    c = np.cos(phi)
    # the cut plane meets radius ρ(z) = ρ(zt) + b (z − zt) at z = (z0 + s c (ρ(zt) − b zt)) / (1 − s b c)
    z_out = np.minimum(L, (z0 + s * c * (R - b * zt)) / (1 - s * b * c))
    assert z_out.min() > zt                       # the cut lies in the tapered region
    frustum = np.sqrt(1 + b * b) * _trapz(R * (z_out - zt) + 0.5 * b * (z_out - zt) ** 2, phi)
    # the cut face projected on z = const: ρ between the canal's and the outer surface's
    # intersections, and x ≤ R (where the plane stays below L)
    rho_hi = (R + b * (z0 - zt)) / (1 - b * s * c)
    rho_lo = (r + b * (z0 - zt)) / (1 - b * s * c)
    x_lim = np.where(c > 1e-12, R / np.maximum(c, 1e-12), np.inf)
    hi = np.minimum(rho_hi, x_lim)
    calcar = np.sqrt(1 + s * s) * _trapz(0.5 * np.clip(hi**2 - rho_lo**2, 0, None), phi)
    # the flat top z = L lateral of x = R, inside the outer radius at L
    ro_L, rc_L = R + m.taper, r + m.taper
    lo = np.maximum(rc_L, x_lim)
    lateral = _trapz(0.5 * np.clip(ro_L**2 - lo**2, 0, None), phi)
    return {"periosteal": 2 * np.pi * R * zt + frustum, "endosteal": 2 * np.pi * r * tip,
            "calcar": calcar, "lateral_corner": lateral}


def test_surfaces_match_the_idealised_geometry(femur):
    m, g, surf = femur
    exact = idealised_areas(m)
    assert set(surf) == set(exact)
    assert {k: s.role for k, s in surf.items()} == {k: k for k in exact}
    assert list(g.surfaces) == list(surf)            # build puts them into the geometry
    for k, s in surf.items():
        area = point_areas(g.mesh, s).sum()
        print(f"{k}: mesh {area:.1f} mm², idealised {exact[k]:.1f} mm²")
        assert area == pytest.approx(exact[k], rel=0.03), k
    # the segment beyond x = R: 361 acos(15/19) − 15 √136 ≈ 64.3 mm² (a check of the integral)
    R, Rt = m.outer_radius, m.outer_radius + m.taper
    assert exact["lateral_corner"] == pytest.approx(Rt**2 * np.arccos(R / Rt) - R * np.sqrt(Rt**2 - R**2), rel=1e-6)


def test_normals_point_out_of_the_bone(femur):
    m, g, surf = femur
    P = g.mesh.points
    for k, s in surf.items():
        assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
        q = P[s.points]
        er = q[:, :2] / np.hypot(q[:, 0], q[:, 1])[:, None]
        radial = np.einsum("ij,ij->i", s.normals[:, :2], er)
        if k == "periosteal":
            assert (radial > 0.95).all()
        elif k == "endosteal":
            assert (radial < -0.95).all() and (q[:, 2] <= m.bone_length - m.embedded_length + 1e-6).all()
        elif k == "calcar":
            tilt = np.array([-m.calcar_drop / (2 * m.outer_radius), 0.0, 1.0])
            assert np.allclose(s.normals, tilt / np.linalg.norm(tilt), atol=1e-6)
        else:
            assert np.allclose(s.normals, [0.0, 0.0, 1.0], atol=1e-9)


def test_surfaces_partition_the_free_bone_boundary(femur):
    m, g, surf = femur
    solid = g.mesh
    bf = solid.mesh.boundary_facets()
    bf = bf[solid.region_mask("bone")[solid.mesh.f2t[0, bf]]]
    bottom = bf[solid.points[solid.mesh.facets[:, bf], 2].max(axis=0) < 1e-6]
    parts = [s.facets for s in surf.values()] + [np.asarray(g.info["interface_facets"]), bottom]
    allf = np.concatenate(parts)
    assert len(allf) == len(np.unique(allf)) and np.array_equal(np.sort(allf), np.sort(bf))
    # the calcar face meets the interface on the canal's top ring, not the periosteal surface
    itf = set(g.interface.pairs.bone.tolist())
    assert itf & set(surf["calcar"].points.tolist()) and not itf & set(surf["periosteal"].points.tolist())


def test_variant_b_and_no_cut():
    mb = Global3DModel(variant="B")
    gb = mb.build("coarse", M["titanium"])
    sb = mb.remodeling_surfaces(gb)
    assert {s.role for s in sb.values()} == {"periosteal", "endosteal", "calcar", "lateral_corner"}
    # the flat top now holds the trochanter block's top too
    P = gb.mesh.points[sb["lateral_corner"].points]
    assert P[:, 0].max() > mb.outer_radius + 0.9 * mb.trochanter_width
    assert np.allclose(P[:, 2], mb.bone_length)
    # no taper: the cut plane meets z = L at x = R only, and there is no flat lateral top
    m0 = Global3DModel(taper=0.0)
    g0 = m0.build("coarse", M["titanium"], {"around": 10, "along": 14})   # along 10 folds a tet10
    assert g0.info["inverted_elements"] == 0
    s0 = m0.remodeling_surfaces(g0)
    assert set(s0) == {"periosteal", "endosteal", "calcar"}


def test_demonstration_move_calcar_and_periosteal_in(femur):
    """The geometry layer end to end: a smooth inward field of 0.2 mm on the calcar face, the
    flat lateral top beside it (left alone, the crease between the two, 18°, deepens and its
    slivers thin) and the periosteal surface, zero on the interface and the bottom face (both
    kept; the bottom is the support), smoothed on each surface, joined where surfaces meet,
    the bone's points moved with the unmoved canal held; quality, unmoved interface and stem,
    and the volume lost against Σ move · area."""
    m, g, surf = femur
    solid = g.mesh
    bone = solid.region_mask("bone")
    itf = g.interface.pairs.bone
    P = solid.points
    bottom = solid.region_nodes("bone")[P[solid.region_nodes("bone"), 2] < 1e-6]
    keep = np.union1d(itf, bottom)
    moves, expected = {}, 0.0
    for name in ("calcar", "lateral_corner", "periosteal"):
        s = surf[name]
        field = np.where(np.isin(s.points, keep), 0.0, -0.2)
        graph = surface_neighbours(solid, s)
        field = smooth_on_surface(s, graph, field)
        field[np.isin(s.points, keep)] = 0.0               # kept points stay exactly
        moves[name] = field
        expected += float(field @ point_areas(solid, s))
    prescribed = joint_moves(surf, moves)
    held = np.setdiff1d(np.union1d(keep, surf["endosteal"].points), np.fromiter(prescribed, int))
    new = move_points(solid, prescribed, bone, held=held)
    # the coarse mesh as gmsh curves it has tet10s near inversion on the canal (worst ≈ 0.014:
    # a curved canal face bulging toward its element's inner vertex; 36 elements below 0.2), so
    # the check is relative: no element falls below 90 % of its own quality or of 0.2,
    # whichever is lower (the wall, 5 mm thick, is compressed by 4 %: the elements through it
    # lose up to 9 %)
    q0, q1 = scaled_jacobian3d(solid, bone), scaled_jacobian3d(new, bone)
    _, worst = check_quality3d(new, "bone", 0.2)
    lost = solid.volume(bone) - new.volume(bone)
    print(f"quality {q0.min():.3f} -> {q1.min():.3f} (below 0.2: {(q0 < 0.2).sum()} -> {(q1 < 0.2).sum()}, "
          f"least change {np.min(q1 - q0):+.3f}); volume lost {lost:.2f} mm³, Σ move·area {-expected:.2f} mm³")
    assert worst == q1.min() >= 0.9 * q0.min() > 0
    assert np.all(q1 >= 0.9 * np.minimum(q0, 0.2))
    assert np.array_equal(new.points[itf], P[itf])
    stem = solid.region_nodes("stem")
    assert np.array_equal(new.points[stem], P[stem])
    d = new.points - P
    for p, v in prescribed.items():
        assert np.abs(d[p] - v).max() < 1e-12
    assert lost == pytest.approx(-expected, rel=0.05)
    assert lost > 0.9 * 0.2 * (point_areas(solid, surf["periosteal"]).sum() * 0.9)
