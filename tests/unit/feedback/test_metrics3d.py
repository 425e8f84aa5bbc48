"""3-D run metrics: the resorbed (deposited) volume of a surface against the exact volume change
of a cylinder moved uniformly along its normals, and against the tet10 element volumes; element
volumes exact; Gruen zones and quadrants."""

import numpy as np
import pytest

from hipstab.feedback import metrics3d as M3
from hipstab.engines.fem import solid3d as S
from hipstab.engines.fem.gmsh3d import rod_in_tube
from hipstab.globalmodel.surface3d import make_surface3d

A_IN, B_OUT, L = 5.0, 8.0, 6.0


@pytest.fixture(scope="module")
def tube():
    solid, _, _ = rod_in_tube(A_IN, B_OUT, (0.0, L), (0.0, L), size=2.0)
    mask = solid.region_mask("tube")
    bf = S.element_boundary_facets(solid, mask)
    c = solid.points[S.facet_points(solid, bf)].mean(axis=1)
    v = solid.points[solid.mesh.facets[:, bf].T]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    side = np.abs(n[:, 2]) < 0.5 * np.linalg.norm(n, axis=1)
    outer = bf[side & (np.hypot(c[:, 0], c[:, 1]) > 0.5 * (A_IN + B_OUT))]
    return solid, mask, make_surface3d(solid, "outer", outer, role="periosteal")


def test_element_volumes_add_up_to_the_solid_volume(tube):
    solid, mask, _ = tube
    vol = M3.element_volumes(solid.points, solid.tets[mask])
    assert vol.sum() == pytest.approx(solid.volume(mask), rel=1e-12)
    assert (vol > 0).all()


@pytest.mark.parametrize("m", [-0.3, -0.05, 0.2])
def test_uniform_normal_move_of_a_cylinder_gives_the_exact_volume(tube, m):
    solid, mask, surf = tube
    p1 = solid.points.copy()
    p1[surf.points] += m * surf.normals
    resorbed, deposited = M3.surface_volumes(solid, surf, p1[surf.points], p1)
    exact = np.pi * abs((B_OUT + m) ** 2 - B_OUT ** 2) * L
    elements = abs(M3.element_volumes(p1, solid.tets[mask]).sum() - M3.element_volumes(solid.points, solid.tets[mask]).sum())
    got = resorbed if m < 0 else deposited
    print(f"m {m}: metric {got:.4f}, element volumes {elements:.4f}, exact {exact:.4f} mm³")
    assert (deposited if m < 0 else resorbed) == 0.0
    assert got == pytest.approx(exact, rel=2e-3)
    assert got == pytest.approx(elements, rel=5e-3)
    first_order = abs(m) * 2 * np.pi * B_OUT * L            # Σ m·A⁰ alone is off by m/2R
    assert abs(got - exact) < 0.2 * abs(first_order - exact)


def test_no_move_gives_no_volume(tube):
    solid, _, surf = tube
    assert M3.surface_volumes(solid, surf, solid.points[surf.points]) == (0.0, 0.0)


def test_gruen_zones_and_quadrants():
    c = np.array([[5.0, 0, 95], [5.0, 0, 60], [5.0, 0, 45], [-5.0, 0, 95], [-5.0, 0, 45], [0.0, 0, 10]])
    assert M3.gruen_zones_3d(c, 30.0, 100.0).tolist() == [1, 2, 3, 7, 5, 4]
    xy = np.array([[1.0, 0.1], [-1.0, 0.2], [0.1, 1.0], [0.1, -1.0]])
    assert M3.quadrant(xy).tolist() == ["lateral", "medial", "anterior", "posterior"]


class _Renamed:
    """The tube as a femur: region ``bone`` is the tube, ``stem`` the rod."""

    def __init__(self, solid):
        self._s = solid
        self.tets = solid.tets
        self._names = {"bone": "tube", "stem": "rod"}

    def region_mask(self, name):
        return self._s.region_mask(self._names[name])

    def region_nodes(self, name):
        return self._s.region_nodes(self._names[name])


def test_gruen_percent_change_3d_of_a_uniformly_thickened_tube(tube):
    """The tube's outer surface moved out by m: the zones' volume changes add up to the element
    volumes' change, each zone's per cent is its change over its own initial volume, and
    their volume-weighted mean is the annulus's exact 100·((B+m)² − B²)/(B² − A²) (the rod
    spans the tube, so there is no zone 4)."""
    solid, mask, surf = tube
    geometry0 = type("G", (), {"mesh": _Renamed(solid)})()
    m = 0.2
    p1 = solid.points.copy()
    p1[surf.points] += m * surf.normals
    ref = M3.gruen_reference_3d(geometry0, solid.points)
    change = M3.gruen_volume_change(ref, p1)
    v0 = ref[2]
    assert v0[4] == 0.0 and sum(v0.values()) == pytest.approx(solid.volume(mask), rel=1e-12)
    total = M3.element_volumes(p1, solid.tets[mask]).sum() - M3.element_volumes(solid.points, solid.tets[mask]).sum()
    assert sum(change.values()) == pytest.approx(total, rel=1e-12)
    from hipstab.feedback.gruen import percent_change

    pct = percent_change(v0, change)
    assert set(pct) == {"1", "2", "3", "5", "6", "7"}
    for z, v in pct.items():
        assert v == pytest.approx(100 * change[int(z)] / v0[int(z)])
    mean = sum(pct[z] * v0[int(z)] for z in pct) / sum(v0.values())
    exact = 100 * ((B_OUT + m) ** 2 - B_OUT ** 2) / (B_OUT ** 2 - A_IN ** 2)
    assert mean == pytest.approx(exact, rel=5e-3)
