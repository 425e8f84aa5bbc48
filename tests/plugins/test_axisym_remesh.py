"""Remeshing the axisymmetric model's bone (issue 17): what is kept, determinism, quality, and
the two-state analysis on the new mesh."""

import hashlib
import subprocess
import sys

import numpy as np
import pytest

from hipstab.config.case import loads
from hipstab.engines.fem.quality import check_quality, scaled_jacobian_of
from hipstab.feedback.metrics import element_areas
from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.config.resolve import resolve
from hipstab.testing.kit import check_remeshed
from hipstab.plugins.global_axisym.model import FOCUS_SURFACES, AxisymModel

MODEL = AxisymModel()
AXIAL_N = 10000.0


def _bone_area(mesh) -> float:
    """r–z area (mm²) of the bone elements."""
    return float(element_areas(mesh.nodes, mesh.elements[mesh.region_mask("bone")]).sum())


def _edges(geometry, name):
    xy = geometry.mesh.nodes[geometry.surfaces[name].nodes[0::2]]
    return np.linalg.norm(np.diff(xy, axis=0), axis=1)


@pytest.fixture(scope="module")
def built():
    return MODEL.build("default", M["steel"])


@pytest.fixture(scope="module")
def remeshed(built):
    return built, MODEL.remeshed(built, 4.0)


def test_interface_stem_surfaces_and_supports_are_kept(remeshed):
    g, r = remeshed
    check_remeshed(MODEL, g, r)  # the interface and the stem bit for bit, surfaces, supports, sets


def test_stem_mesh_is_kept_and_bone_is_new(remeshed):
    g, r = remeshed
    stem0 = g.mesh.nodes[g.mesh.elements[g.mesh.region_mask("stem")]]
    stem1 = r.mesh.nodes[r.mesh.elements[r.mesh.region_mask("stem")]]
    assert np.array_equal(stem0, stem1)
    # the bone is new: its periosteal surface resampled evenly (built: 2.5 mm below the
    # stem tip, 3.25 mm along the interface), the nodes inside gmsh's
    assert np.allclose(_edges(r, "periosteal"), 80.0 / 26) and not np.allclose(_edges(g, "periosteal"), 80.0 / 26)
    inner = lambda geo: {tuple(p) for p in geo.mesh.nodes[geo.mesh.region_nodes("bone")].round(9)}  # noqa: E731
    assert len(inner(r) & inner(g)) < 0.5 * len(inner(g))
    assert r.info["remesh_count"] == 1 and r.info["elements"]["bone"] == r.mesh.count("bone")


def test_bone_area_is_kept_and_every_element_valid(remeshed):
    g, r = remeshed
    # a straight outline, resampled along straight edges: the same tube to round-off
    assert _bone_area(r.mesh) == pytest.approx(_bone_area(g.mesh), rel=1e-12)
    assert _bone_area(g.mesh) == pytest.approx(5.0 * 80.0, rel=1e-12)
    assert scaled_jacobian_of(r.mesh.nodes[r.mesh.elements]).min() > 0.3
    bone = r.mesh.nodes[r.mesh.region_nodes("bone")]
    assert bone[:, 0].min() == 10.0 and bone[:, 0].max() == 15.0
    assert bone[:, 1].min() == 0.0 and bone[:, 1].max() == 80.0


def test_surfaces_supports_and_loads_carry_over(remeshed):
    g, r = remeshed
    outward = {"periosteal": (1.0, 0.0), "bone_top": (0.0, 1.0), "endosteal": (-1.0, 0.0)}
    for name, t in r.surfaces.items():
        assert np.allclose(t.normals, outward[name]), name  # the bone still on the left
    # every node at z = 0 is held (the bottom edge's nodes are the built ones)
    bottom = np.flatnonzero(np.isclose(r.mesh.nodes[:, 1], 0.0))
    assert set((2 * bottom + 1).tolist()) <= set(r.fixed_dofs.tolist())
    assert len(bottom) == len(g.load_sets["bottom"])
    f0, f1 = MODEL.loads(g, axial_N=AXIAL_N), MODEL.loads(r, axial_N=AXIAL_N)
    assert np.allclose(f0.sum(0), f1.sum(0)) and f1.sum(0)[1] == pytest.approx(-AXIAL_N)


def test_remeshing_is_deterministic(built):
    a, b = MODEL.remeshed(built, 3.0), MODEL.remeshed(built, 3.0)
    assert np.array_equal(a.mesh.nodes, b.mesh.nodes) and np.array_equal(a.mesh.elements, b.mesh.elements)
    assert np.array_equal(a.fixed_dofs, b.fixed_dofs)


_HASH = """
import hashlib
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel
m = AxisymModel()
g = m.remeshed(m.build("default", M["steel"]), 3.0, refine=True)
print(hashlib.sha256(g.mesh.nodes.tobytes() + g.mesh.elements.tobytes()).hexdigest())
"""


def test_remeshing_is_bit_identical_across_processes(built):
    # with gmsh's HighOrderElastic optimisation this remesh moved 93 of its 509 nodes by up
    # to 1.3e-9 mm from one process to the next (three processes, three hashes)
    g = MODEL.remeshed(built, 3.0, refine=True)
    here = hashlib.sha256(g.mesh.nodes.tobytes() + g.mesh.elements.tobytes()).hexdigest()
    others = {subprocess.run([sys.executable, "-c", _HASH], capture_output=True, text=True,
                             check=True).stdout.strip() for _ in range(2)}
    assert others == {here}


def test_remeshing_an_unmoved_outline_again_keeps_its_size(remeshed):
    _, r = remeshed
    again = MODEL.remeshed(r, 4.0)
    check_remeshed(MODEL, r, again)
    assert again.mesh.n_nodes == r.mesh.n_nodes and again.info["remesh_count"] == 2


def test_remeshing_restores_the_quality_of_a_distorted_bone(built):
    g = MODEL.remeshed(built, 3.0, refine=True)  # bone top: 3 edges
    k = len(g.surfaces["bone_top"].nodes)
    down = np.column_stack([np.zeros(k), -3.5 * np.sin(np.linspace(0.0, np.pi, k))])
    moved = MODEL.moved(g, {"bone_top": down})  # a 3.5 mm pit in the 5 mm wide top: elements fold
    assert check_quality(moved.mesh, "bone", 0.2)[1] < 0
    r = MODEL.remeshed(moved, 3.0)
    ok, worst = check_quality(r.mesh, "bone", 0.2)
    assert ok, worst
    # the new mesh fills the moved outline: resampled along its quadratic edges, whose new
    # parabolas through the pit's steep walls differ from the old by ≈ 0.15 mm² (4e-4)
    assert _bone_area(r.mesh) == pytest.approx(_bone_area(moved.mesh), rel=1e-3)
    check_remeshed(MODEL, moved, r)


def test_surface_size_puts_small_elements_on_the_bone_top(built):
    assert FOCUS_SURFACES == ("bone_top",)
    counts = {}
    for size in (0.625, 0.3125):
        r = MODEL.remeshed(built, 4.0, refine=True, surface_size_mm=size)
        e = _edges(r, "bone_top")  # 5 mm wide
        assert len(e) >= 5.0 / size and e.max() <= 1.01 * size, size
        top = set(r.surfaces["bone_top"].nodes.tolist())
        bone = np.flatnonzero(r.mesh.region_mask("bone"))
        on = [e for e in bone if len(top & set(r.mesh.elements[e].tolist())) >= 3]  # an edge on it
        assert np.sqrt(element_areas(r.mesh.nodes, r.mesh.elements[on])).max() < 3 * size, size
        per = _edges(r, "periosteal")  # z 0 → L: graded from the bone top's end down
        assert per[-1] <= 1.1 * size and per[0] > 4 * per[-1], size
        assert check_quality(r.mesh, "bone", 0.3)[0], size
        check_remeshed(MODEL, built, r, refined=True)
        counts[size] = r.mesh.count("bone")
    assert counts[0.3125] > counts[0.625]


def test_analysis_on_the_remeshed_bone_agrees_with_the_built_one(built):
    g = built
    r = MODEL.remeshed(g, 2.0, refine=True)
    a, b = (two_state_analysis(geo, 1.0, 0.01, MODEL.loads(geo, axial_N=AXIAL_N), compiled=False)
            for geo in (g, r))
    assert a.equilibrium and b.equilibrium, (a.reason, b.reason)
    mid = int(np.argmin(np.abs(g.interface.s - 0.5)))  # the same pair in both (kept exactly)
    p0, p1 = a.rest.pressure[mid], b.rest.pressure[mid]
    assert p0 > 0 and p1 == pytest.approx(p0, rel=0.03)
    assert b.peak.pressure[mid] == pytest.approx(a.peak.pressure[mid], rel=0.05)
    assert set(b.stimulus) == set(a.stimulus) and all(np.isfinite(v).all() for v in b.stimulus.values())


def test_a_case_may_remesh_the_axisymmetric_model():
    case = loads('[global]\nmodel = "global_axisym"\nimplant_material = "steel"\n'
                 '[[interface.segments]]\nmodel = "screw"\ninitial_ingrowth_mm = 0.25\n'
                 '[run]\nremesh = true\nremesh_surface_size_mm = 1.0\n')
    assert resolve(case).global_model.name == "global_axisym"
