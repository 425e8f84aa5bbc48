"""FEM verification: patch test, cantilever, thick cylinder (Lamé), convergence rate."""

import numpy as np

from hipstab.engines.fem import (MeshBuilder, boundary_edges, nodal_fields, pressure_load, solve_linear, stiffness)


def _rect(nx, ny, Lx, Ly, x0=0.0):
    b = MeshBuilder()
    b.add_block("bone", np.linspace(x0, x0 + Lx, nx + 1), np.linspace(0, Ly, ny + 1))
    return b.build()


def test_patch_test_distorted_plane_strain():
    m = _rect(3, 3, 4.0, 3.0)
    rng = np.random.default_rng(1)
    p = m.nodes.copy()
    inner = (p[:, 0] > 0) & (p[:, 0] < 4) & (p[:, 1] > 0) & (p[:, 1] < 3)
    p[inner] += rng.uniform(-0.15, 0.15, (inner.sum(), 2))
    m = m.with_nodes(p)
    E, nu = np.full(m.n_elements, 1000.0), np.full(m.n_elements, 0.3)
    uex = np.column_stack([1e-3 * p[:, 0] + 2e-3 * p[:, 1], -1e-3 * p[:, 0] + 3e-3 * p[:, 1]]).ravel()
    bn = np.unique(boundary_edges(m).ravel())
    fixed = np.concatenate([2 * bn, 2 * bn + 1])
    u = solve_linear(stiffness(m, E, nu, False), np.zeros(2 * m.n_nodes), fixed, uex[fixed])
    assert np.abs(u - uex).max() < 1e-13
    nf = nodal_fields(m, u, E, nu, False, np.ones(m.n_elements, bool))
    assert np.allclose(nf.strain[:, :3], [1e-3, 3e-3, 1e-3], atol=1e-12)


def test_cantilever_against_timoshenko():
    L, h, P, E, nu = 100.0, 10.0, 100.0, 200000.0, 0.3
    m = _rect(40, 4, L, h)
    Ev, nv = np.full(m.n_elements, E), np.full(m.n_elements, nu)
    clamp = np.flatnonzero(np.isclose(m.nodes[:, 0], 0.0))
    tip = np.flatnonzero(np.isclose(m.nodes[:, 0], L))
    f = np.zeros((m.n_nodes, 2))
    f[tip, 1] = -P / len(tip)
    u = solve_linear(stiffness(m, Ev, nv, False), f.ravel(), np.concatenate([2 * clamp, 2 * clamp + 1]))
    Ep, nup = E / (1 - nu**2), nu / (1 - nu)  # plane strain
    I, G = h**3 / 12, Ep / (2 * (1 + nup))
    w = P * L**3 / (3 * Ep * I) + P * L / (5 / 6 * G * h)
    assert abs(-u[2 * tip + 1].mean() / w - 1) < 0.01


def _lame(n):
    a, b, p, E, nu = 10.0, 15.0, 10.0, 18000.0, 0.28
    blk = MeshBuilder()
    blk.add_block("bone", np.linspace(a, b, n + 1), np.linspace(0, 2.0, 2))
    m = blk.build()
    Ev, nv = np.full(m.n_elements, E), np.full(m.n_elements, nu)
    bore = boundary_edges(m)
    bore = bore[np.all(np.isclose(m.nodes[bore, 0], a), axis=1)]
    bore = bore[np.argsort(-m.nodes[bore[:, 1], 1])]  # descending z: body on the left of travel
    f = pressure_load(m, bore, p, axisym=True)
    ends = np.flatnonzero(np.isclose(m.nodes[:, 1], 0) | np.isclose(m.nodes[:, 1], 2.0))
    u = solve_linear(stiffness(m, Ev, nv, True), f.ravel(), 2 * ends + 1)  # plane strain ε_z = 0
    r = m.nodes[:, 0]
    A, B = p * a**2 / (b**2 - a**2), p * a**2 * b**2 / (b**2 - a**2)
    ur = (1 + nu) / E * ((1 - 2 * nu) * A * r + B / r)
    return np.abs(u[0::2] - ur).max() / np.abs(ur).max(), m, u, Ev, nv, A, B


def test_thick_cylinder_axisymmetric_lame():
    err, m, u, E, nu, A, B = _lame(4)
    assert err < 1e-4
    nf = nodal_fields(m, u, E, nu, True, np.ones(m.n_elements, bool))
    bore = np.isclose(m.nodes[:, 0], 10.0)
    hoop = A + B / 100.0
    assert np.abs(nf.stress[bore, 3] / hoop - 1).max() < 5e-3


def test_convergence_rate_quad8():
    hs, errs = [], []
    for n in (1, 2, 4, 8):
        errs.append(_lame(n)[0])
        hs.append(5.0 / n)
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert slope > 2.5, slope  # quadratic elements: displacement error O(h^3)


def test_compiled_stiffness_is_the_batched_numpy_one():
    """The compiled assembly (element loops, direct CSR) against the batched-numpy reference:
    the same pattern and values (plane strain with thickness per element, axisymmetric, a
    masked region), on a distorted mesh; an inverted element is refused by both."""
    import pytest

    from hipstab.engines.fem.assembly import stiffness_reference

    b = MeshBuilder()
    b.add_block("bone", np.linspace(1.0, 5.0, 5), np.linspace(0, 3, 4), thickness=2.0)
    b.add_block("stem", np.linspace(5.0, 7.0, 3), np.linspace(0, 3, 4), thickness=0.5)
    m = b.build()
    rng = np.random.default_rng(4)
    p = m.nodes.copy()
    inner = (p[:, 0] > 1) & (p[:, 0] < 7) & (p[:, 1] > 0) & (p[:, 1] < 3)
    p[inner] += rng.uniform(-0.1, 0.1, (inner.sum(), 2))
    m = m.with_nodes(p)
    E = rng.uniform(1e3, 2e5, m.n_elements)
    nu = rng.uniform(0.2, 0.4, m.n_elements)
    mask = np.arange(m.n_elements) % 3 != 0
    for axisym in (False, True):
        for sel in (None, mask):
            K1, K0 = stiffness(m, E, nu, axisym, mask=sel), stiffness_reference(m, E, nu, axisym, mask=sel)
            K0.sort_indices()
            assert K1.has_sorted_indices
            assert np.array_equal(K1.indptr, K0.indptr) and np.array_equal(K1.indices, K0.indices)
            assert abs(K1 - K0).max() <= 1e-13 * abs(K0).max()
    q = m.nodes.copy()
    q[m.elements[0, :4]] = q[m.elements[0, [1, 0, 3, 2]]]             # mirror element 0
    with pytest.raises(ValueError, match="non-positive Jacobian"):
        stiffness(m.with_nodes(q), E, nu, False)
