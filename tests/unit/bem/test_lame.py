"""Thick-walled cylinder (Lamé), plane strain: accuracy and convergence with refinement."""

import numpy as np
import pytest

from hipstab.engines.bem import solve
from hipstab.engines.bem.benchmarks import E, NU, lame_exact, lame_hoop_bore, lame_quarter


def _hoop(sol, rows):
    th = np.arctan2(sol.nodes[rows, 1], sol.nodes[rows, 0])
    s = sol.boundary_stress[rows]
    c, sn = np.cos(th), np.sin(th)
    return s[:, 0] * sn * sn + s[:, 1] * c * c - 2 * s[:, 2] * sn * c


def _errors(n):
    sol = solve(lame_quarter(n), E, NU)
    ur_ex, _ = lame_exact(sol.nodes)
    r = np.linalg.norm(sol.nodes, axis=1)
    ur = np.einsum("ki,ki->k", sol.displacement, sol.nodes) / r
    bore = sol.segment_slices[3]
    hoop = _hoop(sol, bore)
    e_u = np.abs(ur - ur_ex).max() / np.abs(ur_ex).max()
    e_s = np.abs(hoop - lame_hoop_bore()).max() / lame_hoop_bore()
    return sol, e_u, e_s


@pytest.fixture(scope="module")
def lame8():
    return _errors(4)  # 4 elements per straight side, 8 per arc


def test_bore_hoop_stress_and_radial_displacement(lame8):
    sol, e_u, e_s = lame8
    assert e_s < 5e-3, f"bore hoop stress error {e_s:.2e}"
    assert e_u < 5e-3, f"radial displacement error {e_u:.2e}"


def test_boundary_conditions_hold(lame8):
    sol, _, _ = lame8
    tr = sol.traction
    assert np.allclose(tr[sol.segment_slices[1]], 0.0, atol=1e-12)  # free outside
    bore = sol.segment_slices[3]
    assert np.allclose(tr[bore], 10.0 * sol.nodes[bore], atol=1e-12)  # −p·n, n = −x/a
    assert np.allclose(sol.displacement[sol.segment_slices[0], 1], 0.0, atol=1e-15)  # rollers
    assert np.allclose(sol.displacement[sol.segment_slices[2], 0], 0.0, atol=1e-15)


def test_interior_stress_including_near_boundary():
    """Somigliana stress down to 1 % of an element length from either arc.

    Close to the boundary the interior stress tends to the stress implied by the element
    interpolation of the boundary data (error O(h²)), hence the finer ring here.
    """
    sol = solve(lame_quarter(8), E, NU)
    elem_bore = (np.pi / 2) / 16 * 1.0  # bore element length (a = 1)
    elem_out = (np.pi / 2) / 16 * 2.0
    r = np.array([1.5, 1.0 + 0.01 * elem_bore, 2.0 - 0.01 * elem_out, 1.0 + 0.1 * elem_bore])
    for th in (0.3, np.pi / 4 + 0.05, 1.2):
        pts = np.stack([r * np.cos(th), r * np.sin(th)], -1)
        _, exact = lame_exact(pts)
        err = np.abs(sol.stress_at(pts) - exact).max(axis=1) / lame_hoop_bore()
        assert err.max() < 1e-3, f"theta={th}: {err}"


def test_convergence_rate():
    """Fit log(error) against log(h): displacement ~O(h³), boundary stress ~O(h²).

    Quadratic interpolation of a smooth field has nodal-value error O(h³) and derivative
    error O(h²); the boundary stress takes the tangential derivative of the displacement,
    so it converges about one order lower.  The maximum stress error sits at the corner
    rows (the one-sided derivative at a corner); measured slopes 2.89 and 1.81 for
    h = 1/4 … 1/32, rising towards 3 and 2 on the finer pairs.  The bounds leave margin
    for the pre-asymptotic range of the coarsest meshes.
    """
    ns = np.array([4, 8, 16, 32])
    errs = np.array([_errors(n)[1:] for n in ns])
    h = 1.0 / ns
    slope_u = np.polyfit(np.log(h), np.log(errs[:, 0]), 1)[0]
    slope_s = np.polyfit(np.log(h), np.log(errs[:, 1]), 1)[0]
    assert slope_u >= 2.7, f"displacement convergence slope {slope_u:.2f}"
    assert slope_s >= 1.6, f"stress convergence slope {slope_s:.2f}"
