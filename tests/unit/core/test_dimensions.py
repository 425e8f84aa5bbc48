"""The two dimensions behind one interface each: the mesh protocol (quad8 Mesh, tet10 Solid),
the contact driver (the law the pairs name, bit for bit the law's own solve), the global
analysis and the feedback loop's dimension (docs: ARCHITECTURE.md, "One mesh, one contact
problem, one loop")."""

import inspect

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.engines.contact import driver
from hipstab.engines.contact.condensed import Condensation
from hipstab.engines.contact.cone import CONE, ConePairs, solve_cone
from hipstab.engines.contact.problem import Options, Problem, Start
from hipstab.engines.contact.solver import COULOMB, solve_contact
from hipstab.engines.fem import solid3d as S
from hipstab.engines.fem.assembly import boundary_edges, stiffness
from hipstab.engines.fem.gmsh3d import rod_in_tube
from hipstab.engines.fem.mesh import Mesh
from hipstab.engines.fem.protocol import FEMesh
from hipstab.engines.fem.quality import check_quality
from hipstab.feedback import dimension, iteration2d, iteration3d
from hipstab.globalmodel import analysis
from hipstab.plugins.global_axisym.model import AxisymModel


@pytest.fixture(scope="module")
def plane():
    model = AxisymModel()
    g = model.build("coarse", M["titanium"])
    return g, model.loads(g, axial_N=10000.0).ravel()


@pytest.fixture(scope="module")
def solid():
    solid, names, pp = rod_in_tube(5.0, 8.0, (0.0, 6.0), (0.0, 6.0), size=2.0)
    return solid, names, pp


def test_both_meshes_are_fe_meshes(plane, solid):
    mesh, tet = plane[0].mesh, solid[0]
    for m, dim, element, cell in ((mesh, 2, "quad8", "quad8"), (tet, 3, "tet10", "tetra10")):
        assert isinstance(m, FEMesh)
        assert (m.dim, m.element, m.vtk_cell) == (dim, element, cell)
        assert m.nodes.shape == (m.n_nodes, dim)
        assert m.connectivity.shape == (m.n_elements, 8 if dim == 2 else 10)
        q = m.scaled_jacobian()
        assert q.shape == (m.n_elements,) and np.all(q <= 1.0 + 1e-12) and np.all(q > 0)
        name = m.region_names[0]
        ok, worst = check_quality(m, name, 0.0)
        assert ok and worst == pytest.approx(m.scaled_jacobian(m.region_mask(name)).min())


@settings(max_examples=10, deadline=None)
@given(st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3))
def test_a_rigid_move_of_a_region_boundary_moves_its_nodes_rigidly(plane, solid, d):
    """``moved`` in either dimension: every node of a region whose boundary moves by one vector
    moves by it (the pseudo-elastic extension reproduces rigid modes)."""
    g, tet = plane[0], solid[0]
    tube = tet.region_mask("tube")
    cases = ((g.mesh, g.mesh.region_mask("bone"), np.unique(boundary_edges(g.mesh, g.mesh.region_mask("bone"))),
              np.asarray(d[:2])),
             (tet, tube, np.unique(S.facet_points(tet, S.element_boundary_facets(tet, tube))), np.asarray(d)))
    for mesh, mask, boundary, vec in cases:
        nodes = np.unique(mesh.connectivity[mask])
        assert len(np.setdiff1d(nodes, boundary)) > 0             # interior nodes follow
        moved = mesh.moved({int(i): vec for i in boundary}, mask)
        assert type(moved) is type(mesh)
        assert np.allclose(moved.nodes[nodes] - mesh.nodes[nodes], vec, atol=1e-10)


def test_with_nodes_keeps_the_connectivity(plane):
    mesh = plane[0].mesh
    shifted = mesh.with_nodes(mesh.nodes + 1.0)
    assert isinstance(shifted, Mesh) and shifted.connectivity is mesh.connectivity
    assert np.allclose(shifted.scaled_jacobian(), mesh.scaled_jacobian())   # a translation


def test_the_driver_solves_by_the_law_of_the_pairs_bit_for_bit(plane):
    g, f = plane
    E, nu = g.element_materials()
    pairs = g.interface.pairs
    system = Condensation(stiffness(g.mesh, E, nu, g.axisymmetric), g.fixed_dofs, pairs, g.mesh.nodes)
    assert driver.law_of(system) is COULOMB and pairs.law == "coulomb"
    rest = driver.solve(Problem(system, np.zeros_like(f), -0.01, 1.0, pairs.area))
    peak = driver.solve(Problem(system, f, -0.01, 1.0, pairs.area), Start.of(rest, rest.u))
    ref_rest = solve_contact(system, np.zeros_like(f), -0.01, 1.0, pairs.area)
    ref_peak = solve_contact(system, f, -0.01, 1.0, pairs.area, u_ref=ref_rest.u, lam0=ref_rest.force_n,
                             z0=-ref_rest.force_t, alpha0=ref_rest.rigid)
    for a, b in ((rest, ref_rest), (peak, ref_peak)):
        assert a.converged and b.converged
        for name in ("u", "force_n", "force_t", "gap", "slip"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
    # without the fallback a state the Newton cannot reach (no steps allowed) comes back failed
    failed = driver.solve(Problem(system, f, -0.01, 1.0, pairs.area), Start.of(rest, rest.u),
                          Options(max_newton=0, fallback=False))
    assert not failed.converged and "fallback" not in failed.timings


def test_the_cone_law_is_the_3d_pairs_law(solid):
    """A rod pressed into a tube held at its outer surface (the cone tests' shrink fit)."""
    tet, names, pp = solid
    P = tet.points
    bp, rp = pp[:, 0], pp[:, 1]
    r = np.hypot(P[bp, 0], P[bp, 1])
    side = np.abs(r - r.max()) < 1e-6                       # the cylindrical face
    bp, rp = bp[side], rp[side]
    normal = np.column_stack([P[bp, 0], P[bp, 1], np.zeros(len(bp))]) / r[side, None]
    _, lumped = S.facet_area_weights(tet, S.boundary_facets(tet, bp))
    pairs = ConePairs.from_normals(bp, rp, normal, lumped[bp])
    tube = np.unique(tet.tets[tet.region == names.index("tube")])
    fixed = tet.dofs(tube[np.abs(np.hypot(P[tube, 0], P[tube, 1]) - 8.0) < 1e-6]).ravel()
    E = np.where(tet.region == names.index("tube"), 17000.0, 110000.0)
    system = Condensation(S.stiffness(tet, E, 0.3), fixed, pairs, P)
    assert driver.law_of(system) is CONE and pairs.law == "cone"
    f = np.zeros(system.n)
    a = driver.solve(Problem(system, f, -0.005, 0.3, pairs.area))
    b = solve_cone(system, f, -0.005, 0.3, pairs.area)
    assert a.converged and np.array_equal(a.u, b.u) and np.array_equal(a.force_t, b.force_t)


def test_each_dimension_implements_the_loop_interface(plane):
    members = [n for n, v in vars(dimension.LoopDimension).items() if callable(v) and not n.startswith("_")]
    assert len(members) >= 8
    for impl in (iteration2d, iteration3d):
        for name in members:
            spec = inspect.signature(getattr(dimension.LoopDimension, name))
            got = inspect.signature(getattr(impl, name))
            assert list(got.parameters) == list(spec.parameters)[1:], (impl.__name__, name)
    assert dimension.of(plane[0]) is iteration2d


def test_the_analysis_is_written_once_with_one_kind_per_element(plane):
    from hipstab.globalmodel import analysis2d, analysis3d, two_state

    assert analysis.KINDS == {"quad8": analysis2d.PLANE, "tet10": analysis3d.SOLID}
    assert analysis.kind_of(plane[0]) is analysis2d.PLANE
    spec = list(inspect.signature(analysis.two_state_analysis).parameters)
    assert list(inspect.signature(two_state.two_state).parameters)[1:] == spec
    for impl in (analysis2d.two_state_analysis_2d, analysis3d.two_state_analysis_3d):
        assert list(inspect.signature(impl).parameters) == spec, impl.__name__
