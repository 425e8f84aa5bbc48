"""Properties of the assembled H and G matrices."""

import numpy as np
import pytest

from hipstab.engines.bem import solve
from hipstab.engines.bem.assembly import assemble
from hipstab.engines.bem.benchmarks import E, NU, kirsch_quarter, lame_quarter, rectangle, thread_cell


@pytest.mark.parametrize("mesh", [
    rectangle(2.0, 1.0, 1.0, 1.0, n=(1, 3, 2, 4)), lame_quarter(3), kirsch_quarter(), thread_cell(),
], ids=["rectangle", "lame", "kirsch", "thread"])
def test_rigid_body_row_sums_vanish(mesh):
    H, G = assemble(mesh, E, NU)
    n = H.shape[1] // 2
    sums = H.reshape(2 * n, n, 2).sum(axis=1)  # H times a unit translation in x, y
    assert np.abs(sums).max() < 1e-9 * np.abs(H).max()
    assert np.all(np.isfinite(G)) and np.all(np.isfinite(H))


def test_bie_satisfied_by_exact_uniform_field():
    """H u = G t for the nodal values of an exact solution (checks every block, not just sums)."""
    sx, sy, sxy = 3.0, -1.0, 2.0
    mesh = rectangle(1.5, 1.0, sx, sy, n=(2, 3, 2, 1))
    H, G = assemble(mesh, E, NU)
    sol = solve(mesh, E, NU)  # only for the node coordinates and normals
    nu, mu = NU, E / (2 * (1 + NU))
    exx = ((1 - nu**2) * sx - nu * (1 + nu) * sy) / E
    eyy = ((1 - nu**2) * sy - nu * (1 + nu) * sx) / E
    grad = np.array([[exx, sxy / (2 * mu)], [sxy / (2 * mu), eyy]])
    u = sol.nodes @ grad.T
    t = sol.normals @ np.array([[sx, sxy], [sxy, sy]]).T
    res = H @ u.ravel() - G @ t.ravel()
    assert np.abs(res).max() < 1e-9 * np.abs(G @ t.ravel()).max()


def test_lame_rows_consistent_with_exact_solution():
    """On curved boundaries H u − G t is a discretisation residual that shrinks like h³."""
    from hipstab.engines.bem.benchmarks import lame_exact

    res = []
    for n in (2, 4):
        mesh = lame_quarter(n)
        H, G = assemble(mesh, E, NU)
        sol = solve(mesh, E, NU)
        ur, stress = lame_exact(sol.nodes)
        r = np.linalg.norm(sol.nodes, axis=1)
        u = sol.nodes * (ur / r)[:, None]
        s = stress
        t = np.stack([s[:, 0] * sol.normals[:, 0] + s[:, 2] * sol.normals[:, 1],
                      s[:, 2] * sol.normals[:, 0] + s[:, 1] * sol.normals[:, 1]], -1)
        res.append(np.abs(H @ u.ravel() - G @ t.ravel()).max())
    assert res[1] < res[0] / 4


def _resultants(sol):
    from hipstab.engines.bem.discretisation import shape
    from hipstab.engines.bem.quadrature import gauss

    d = sol.disc
    xg, wg = gauss(6)
    e = np.repeat(np.arange(len(d.elem_nodes)), 6)
    xi = np.tile(xg, len(d.elem_nodes))
    x, _, _ = d.geometry(e, xi)
    t = np.einsum("ka,kai->ki", shape(xi), sol.traction[d.elem_nodes[e]])
    w = np.tile(wg, len(d.elem_nodes)) * d.jac[e]
    return (w[:, None] * t).sum(0), np.sum(w * (x[:, 0] * t[:, 1] - x[:, 1] * t[:, 0]))


@pytest.mark.parametrize("bonded", [False, True])
def test_thread_cell_equilibrium(bonded):
    """Resultant force and moment of the boundary tractions vanish, to discretisation error.

    The flank corner B is a stress singularity (free surface against a support), so the
    tractions near it converge slowly; the imbalance is small and shrinks with refinement.
    """
    plan = np.array((4, 2, 6, 2, 6))
    load = 3.0 * 1.0 + 10.0 * 0.5 * np.tan(np.pi / 6)  # |σx|·side + |σy|·top, N/mm
    errors = []
    for k in (1, 2):
        sol = solve(thread_cell(n=tuple(k * plan), bonded=bonded, sx=-3.0, sy=-10.0), E, NU)
        force, moment = _resultants(sol)
        errors.append(np.abs(force).max() / load)
        assert abs(moment) < 1e-3 * load
    assert errors[0] < 5e-3 and errors[1] < 0.6 * errors[0], errors


def test_unsupported_problem_rejected():
    from hipstab.engines.bem import Free, Line, Mesh, NormalStress, Segment

    c = [(0, 0), (1, 0), (1, 1), (0, 1)]
    mesh = Mesh([Segment(Line(c[k], c[(k + 1) % 4]), 1, NormalStress(1.0) if k % 2 else Free()) for k in range(4)])
    with pytest.raises(ValueError, match="rigid-body"):
        solve(mesh, E, NU)


def test_rigid_body_check_fast_path_agrees_with_the_singular_value():
    """The Cholesky test that settles clear margins agrees with the SVD margin it skips."""
    from hipstab.engines.bem.solution import CLEARLY_SUPPORTED, _positive_definite_3, _rigid_body_supported

    rng = np.random.default_rng(0)
    for _ in range(200):
        m = rng.normal(size=(6, 3)) * rng.uniform(0.0, 2.0, 3)
        gram = m.T @ m / 6
        clear = np.linalg.svd(m, compute_uv=False)[-1] / np.sqrt(6) > CLEARLY_SUPPORTED * (1 + 1e-9)
        assert _positive_definite_3(gram, CLEARLY_SUPPORTED ** 2) == clear or abs(
            np.linalg.svd(m, compute_uv=False)[-1] / np.sqrt(6) - CLEARLY_SUPPORTED) < 1e-9
    # rollers on a square (off the midpoints, so the rotation is blocked): supported (fast
    # path); a roller point on one side only: not (SVD)
    nrm = np.array([[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    tan = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    pts = np.array([[0.2, 0.0], [1.0, 0.3], [0.7, 1.0], [0.0, 0.6]])  # off the side midpoints
    rollers = np.array([[True, False]] * 4)
    assert _rigid_body_supported(rollers, nrm, tan, pts, 1e-8)
    one_side = np.zeros((4, 2), bool)
    one_side[0, 0] = True
    assert not _rigid_body_supported(one_side, nrm, tan, pts, 1e-8)


def test_material_validated():
    with pytest.raises(ValueError):
        solve(rectangle(1, 1, 1, 1), -1.0, 0.3)
    with pytest.raises(ValueError):
        solve(rectangle(1, 1, 1, 1), 1.0, 0.5)


def test_compiled_somigliana_integrand_matches_kernels():
    from hipstab.engines.bem.integration import somigliana_point
    from hipstab.engines.bem.kernels import kelvin_D, kelvin_S

    rng = np.random.default_rng(0)
    r = rng.normal(size=(50, 2))
    n = rng.normal(size=(50, 2))
    n /= np.linalg.norm(n, axis=1)[:, None]
    t, u = rng.normal(size=(50, 2)), rng.normal(size=(50, 2))
    mu = E / (2 * (1 + NU))
    ref = np.einsum("kcm,kc->km", kelvin_D(r, NU), t) - np.einsum("kcm,kc->km", kelvin_S(r, n, NU, mu), u)
    got = np.array([somigliana_point(*r[k], *n[k], *t[k], *u[k], NU, mu) for k in range(50)])
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_compiled_ut_kernel_matches_kernels():
    from hipstab.engines.bem.integration import kelvin_ut_point
    from hipstab.engines.bem.kernels import kelvin_T, kelvin_U

    rng = np.random.default_rng(1)
    r = rng.normal(size=(50, 2))
    n = rng.normal(size=(50, 2))
    n /= np.linalg.norm(n, axis=1)[:, None]
    mu = E / (2 * (1 + NU))
    ref = np.concatenate([kelvin_U(r, NU, mu).reshape(50, 4), kelvin_T(r, n, NU).reshape(50, 4)], 1)
    got = np.array([kelvin_ut_point(*r[k], *n[k], NU, mu) for k in range(50)])
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())
