"""Remeshing the side-plate model's bone (issue 17): what is kept, determinism, quality."""

import numpy as np
import pytest

from hipstab.config.materials import BONE, BUILTIN_MATERIALS
from hipstab.engines.fem.quality import check_quality, scaled_jacobian_of
from hipstab.feedback.metrics import element_areas
from hipstab.testing.kit import check_remeshed
from hipstab.plugins.global_sideplate.model import SideplateModel

TITANIUM = BUILTIN_MATERIALS["titanium"]


def _area(mesh, region, own=True):
    """Area of a region's elements, from their own geometry (plates) or their nodes."""
    m = mesh.region_mask(region)
    geom = mesh.geom[m] if own else mesh.nodes[mesh.elements[m]]
    return float(element_areas(geom.reshape(-1, 2), np.arange(8 * m.sum()).reshape(-1, 8)).sum())


@pytest.fixture(scope="module", params=["A", "B"])
def remeshed(request):
    model = SideplateModel(variant=request.param)
    g = model.build("default", TITANIUM)
    return model, g, model.remeshed(g, 4.0)


def test_interface_nodes_and_pairs_are_kept_exactly(remeshed):
    model, g, r = remeshed
    check_remeshed(model, g, r)  # the interface and the stem bit for bit, surfaces, supports, sets


def test_stem_mesh_is_kept_and_bone_is_new(remeshed):
    _, g, r = remeshed
    stem0 = g.mesh.nodes[g.mesh.elements[g.mesh.region_mask("stem")]]
    stem1 = r.mesh.nodes[r.mesh.elements[r.mesh.region_mask("stem")]]
    assert np.array_equal(stem0, stem1)
    assert r.mesh.count("bone") != g.mesh.count("bone")
    assert r.info["remesh_count"] == 1


def test_bone_and_side_plate_areas_are_kept(remeshed):
    model, g, r = remeshed
    assert _area(r.mesh, "bone", own=False) == pytest.approx(_area(g.mesh, "bone", own=False), rel=1e-12)
    # the plates keep their own (reference) geometry; variant B's plate edge at the
    # trochanter is followed to within the elements that straddle it
    tol = 1e-9 if model.variant == "A" else 5e-3
    assert _area(r.mesh, "plate") == pytest.approx(_area(g.mesh, "plate"), rel=tol)
    plate = r.mesh.region_mask("plate")
    for region in r.mesh.region_names:  # every element valid, the plates' own geometry too
        assert scaled_jacobian_of(r.mesh.geom[r.mesh.region_mask(region)]).min() > 0.05, region
    assert r.mesh.own_geometry[plate].all() and not r.mesh.own_geometry[r.mesh.region_mask("bone")].any()
    # every plate element over the bone shares the new bone nodes (its DOFs)
    bone_nodes = set(r.mesh.region_nodes("bone").tolist())
    over = [e for e in np.flatnonzero(plate) if set(r.mesh.elements[e].tolist()) <= bone_nodes]
    assert len(over) >= 0.9 * r.mesh.count("bone") if model.variant == "A" else len(over) > 0


def test_surfaces_supports_and_loads_carry_over(remeshed):
    model, g, r = remeshed
    for name, s in g.surfaces.items():
        assert len(r.surfaces[name].nodes) == len(s.nodes)
        assert np.array_equal(r.mesh.nodes[r.surfaces[name].nodes[[0, -1]]], g.mesh.nodes[s.nodes[[0, -1]]])
    assert len(r.fixed_dofs) == len(g.fixed_dofs)
    assert np.array_equal(np.sort(r.mesh.nodes[r.fixed_dofs // 2], axis=0), np.sort(g.mesh.nodes[g.fixed_dofs // 2], axis=0))
    kw = dict(moment_Nmm=80000.0, axial_N=100.0)
    if model.variant == "B":
        kw |= dict(abductor_axial_N=2100.0, abductor_moment_Nmm=15000.0)
    f0, f1 = model.loads(g, **kw), model.loads(r, **kw)
    for k, ids in g.load_sets.items():  # the load points themselves stay
        assert np.array_equal(g.mesh.nodes[ids], r.mesh.nodes[r.load_sets[k]]), k
    # same resultant and moment about the origin
    m = lambda f, x: np.sum(x[:, 0] * f[:, 1] - x[:, 1] * f[:, 0])  # noqa: E731
    assert np.allclose(f0.sum(0), f1.sum(0)) and m(f0, g.mesh.nodes) == pytest.approx(m(f1, r.mesh.nodes))


def test_remeshing_is_deterministic():
    model = SideplateModel()
    g = model.build("default", BONE)
    a, b = model.remeshed(g, 3.0), model.remeshed(g, 3.0)
    assert np.array_equal(a.mesh.nodes, b.mesh.nodes) and np.array_equal(a.mesh.elements, b.mesh.elements)
    assert np.array_equal(a.mesh.geom, b.mesh.geom)


def test_remeshing_restores_the_quality_of_a_distorted_bone():
    model = SideplateModel()
    g = model.remeshed(model.build("default", BONE), 3.0, refine=True)  # calcar: 2 edges
    k = len(g.surfaces["calcar"].nodes)
    down = np.column_stack([np.zeros(k), -3.0 * np.sin(np.linspace(0.0, np.pi, k))])
    moved = model.moved(g, {"calcar": down})  # a 3 mm pit in the 5 mm calcar: elements fold
    ok, worst = check_quality(moved.mesh, "bone", 0.2)
    assert worst < 0
    r = model.remeshed(moved, 3.0)
    ok, worst_new = check_quality(r.mesh, "bone", 0.2)
    assert ok, worst_new
    # the new mesh fills the moved outline (resampled along its quadratic edges)
    assert _area(r.mesh, "bone", own=False) == pytest.approx(_area(moved.mesh, "bone", own=False), rel=1e-4)


def test_every_node_belongs_to_an_element(remeshed):
    _, _, r = remeshed
    again = SideplateModel(variant=r.info["variant"]).remeshed(r, 4.0)
    for geo in (r, again):
        assert np.array_equal(np.unique(geo.mesh.elements), np.arange(geo.mesh.n_nodes))
    assert again.mesh.n_nodes == r.mesh.n_nodes  # remeshing an unmoved outline: same size


def _edges(geometry, name):
    xy = geometry.mesh.nodes[geometry.surfaces[name].nodes[0::2]]
    return np.linalg.norm(np.diff(xy, axis=0), axis=1)


@pytest.fixture(scope="module")
def surface_sized():
    model = SideplateModel()
    g = model.build("default", BONE)
    return model, g, {s: model.remeshed(g, 4.0, refine=True, surface_size_mm=s) for s in (0.625, 0.3125)}


def test_surface_size_puts_small_elements_on_the_calcar_and_corner(surface_sized):
    model, g, by_size = surface_sized
    for size, r in by_size.items():
        for name in ("calcar", "lateral_corner"):  # 5 mm each
            e = _edges(r, name)
            assert len(e) >= 5.0 / size and e.max() <= 1.01 * size, (size, name)
        # the bone elements on the calcar are about that small, and the inside grades to 4 mm
        calcar = set(r.surfaces["calcar"].nodes.tolist())
        bone = np.flatnonzero(r.mesh.region_mask("bone"))
        on = [e for e in bone if len(calcar & set(r.mesh.elements[e].tolist())) >= 3]  # an edge on it
        side = np.sqrt(element_areas(r.mesh.nodes, r.mesh.elements[on]))
        assert side.max() < 3 * size, size
        per = _edges(r, "periosteal_medial")  # from the calcar's end down the wall: graded
        assert per[0] <= 1.01 * size and per[-1] > 4 * per[0] and (np.diff(per) >= -1e-9).all()
        assert check_quality(r.mesh, "bone", 0.3)[0]
        itf = g.interface.pairs.bone
        assert np.array_equal(g.mesh.nodes[itf], r.mesh.nodes[r.interface.pairs.bone])
    assert by_size[0.3125].mesh.count("bone") > by_size[0.625].mesh.count("bone")


def test_surface_size_is_kept_by_later_remeshes_and_deterministic(surface_sized):
    model, _, by_size = surface_sized
    r = by_size[0.625]
    a = model.remeshed(r, 4.0, surface_size_mm=0.625)
    b = model.remeshed(r, 4.0, surface_size_mm=0.625)
    assert np.array_equal(a.mesh.nodes, b.mesh.nodes) and np.array_equal(a.mesh.elements, b.mesh.elements)
    for name, s in r.surfaces.items():  # same node counts, the graded spacing kept
        assert len(a.surfaces[name].nodes) == len(s.nodes)
        assert np.allclose(_edges(a, name), _edges(r, name), rtol=0.05), name


def test_no_surface_size_leaves_remeshing_as_it_was():
    model = SideplateModel()
    g = model.build("default", BONE)
    plain = model.remeshed(g, 4.0, refine=True)
    for same in (model.remeshed(g, 4.0, refine=True, surface_size_mm=None),
                 model.remeshed(g, 4.0, refine=True, surface_size_mm=4.0)):
        assert np.array_equal(plain.mesh.nodes, same.mesh.nodes)
        assert np.array_equal(plain.mesh.elements, same.mesh.elements)
