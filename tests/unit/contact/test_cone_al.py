"""The augmented-Lagrangian fallback of the 3-D cone solver (:mod:`hipstab.engines.contact.cone_al`):
high-friction peak states of the plug (test_cone.py's rod in a tube) that the Alart–Curnier
Newton does not solve and the fallback does (cone law, rod equilibrium), agreement of the two
solvers where both converge, and the friction-capacity verdict of the augmented Lagrangian."""

import numpy as np
import pytest

from hipstab.engines.contact.cone import solve_cone
from hipstab.engines.contact.cone_al import solve_cone_al
from .test_cone import _top_load, build_plug, check_cone_law


@pytest.fixture(scope="module")
def plug():
    return build_plug()


def _scan_state(plug, trial):
    """Trial ``trial`` of bench/scan_cone_fallback.py (the reproduction's random peak states:
    μ 5–50 × U(0.2, 1) per pair, δ, axial / lateral / torsional load as fractions of Σμλ)."""
    rng = np.random.default_rng(0)
    m = len(plug["pairs"].area)
    for _ in range(trial + 1):
        mu = float(rng.choice([5.0, 8.0, 15.0, 30.0, 50.0]))
        mu_arr = mu * rng.uniform(0.2, 1.0, m)
        delta = float(rng.uniform(0.001, 0.02))
        load = rng.uniform(-1, 1, 3) * np.array([0.9, 0.6, 0.6])
    return mu_arr, delta, load


def _rest_and_load(plug, mu, delta, load):
    system, pairs = plug["system"], plug["pairs"]
    rest = solve_cone(system, np.zeros(plug["solid"].n_dofs), -delta, mu, pairs.area)
    assert rest.converged, rest.reason
    cap = float((np.broadcast_to(mu, rest.force_n.shape) * rest.force_n).sum())
    fz, fx, mz = load
    f = _top_load(plug, fz * cap, fx * cap, mz * cap * plug["R"])
    warm = dict(u_ref=rest.u, lam0=rest.force_n, z0=-rest.force_t, alpha0=rest.rigid)
    return f, warm, cap


def _rod_equilibrium(plug, state, f, cap):
    pairs = plug["pairs"]
    fb = -(state.force_n[:, None] * pairs.normal + state.force_t[:, :1] * pairs.t1
           + state.force_t[:, 1:] * pairs.t2)
    assert np.allclose(fb.sum(axis=0) + f.reshape(-1, 3).sum(axis=0), 0.0, atol=1e-6 * cap)


@pytest.mark.parametrize("trial", [90, 113])   # μ 15 and 30 (× 0.2–1 per pair)
def test_fallback_solves_what_the_newton_does_not(plug, trial):
    mu, delta, load = _scan_state(plug, trial)
    f, warm, cap = _rest_and_load(plug, mu, delta, load)
    peak = solve_cone(plug["system"], f, -delta, mu, plug["pairs"].area, **warm)
    assert peak.timings.get("fallback") == 1          # the Newton failed and handed it over
    assert peak.converged, peak.reason
    assert "fallback" in peak.reason
    assert (peak.status == "slip").any()
    check_cone_law(peak, mu)
    _rod_equilibrium(plug, peak, f, cap)
    alone = solve_cone(plug["system"], f, -delta, mu, plug["pairs"].area, fallback=False, **warm)
    assert not alone.converged and "fallback" not in alone.timings   # the Newton's own failure


def test_agrees_with_the_newton_where_both_converge(plug):
    mu, delta = 0.6, 0.01
    f, warm, cap = _rest_and_load(plug, mu, delta, (0.4, 0.2, 0.2))
    system, area = plug["system"], plug["pairs"].area
    newton = solve_cone(system, f, -delta, mu, area, **warm)
    assert newton.converged and "fallback" not in newton.timings, newton.reason
    al = solve_cone_al(system, f, -delta, mu, area, **warm)
    assert al.converged, al.reason
    check_cone_law(al, mu)
    scale = newton.force_n.max()
    assert np.abs(al.force_n - newton.force_n).max() <= 1e-4 * scale
    assert np.abs(al.force_t - newton.force_t).max() <= 1e-4 * scale
    assert np.abs(al.u - newton.u).max() <= 1e-5                   # mm
    # the same stick/slip split where the slip is clearly above the tolerances
    clear = (newton.slip_magnitude > 1e-4) | (newton.slip_magnitude == 0)
    assert np.array_equal(al.status_code[clear], newton.status_code[clear])


def test_load_beyond_the_capacity_is_reported(plug):
    mu, delta = 0.3, 0.01
    f, warm, cap = _rest_and_load(plug, mu, delta, (1.5, 0.0, 0.0))
    al = solve_cone_al(plug["system"], f, -delta, mu, plug["pairs"].area, **warm)
    assert not al.converged
    assert "friction capacity exceeded" in al.reason


def test_inner_jacobian_matches_finite_differences(plug):
    """The inner system's Jacobian (the disc projection's derivative (b/|w|)(I − ŵŵᵀ)ρ∂s
    outside the disc) against central differences, at a state where every pair lies outside."""
    system, pairs = plug["system"], plug["pairs"]
    mu, delta = 0.6, 0.01
    f, warm, cap = _rest_and_load(plug, mu, delta, (0.4, 0.2, 0.2))
    probe = {}
    solve_cone_al(system, f, -delta, mu, pairs.area, max_outer=0, _probe=probe, **warm)
    inner, jac, x = probe["inner"], probe["jacobian"], probe["x"]
    rng = np.random.default_rng(0)
    x = x + rng.standard_normal(len(x)) * 0.05 * np.abs(x).max()
    b = 0.5 * mu * warm["lam0"]
    F, aux = inner(x, b)
    assert (~aux[3]).sum() > 100 and aux[2].sum() > 50   # many outside their disc, many closed
    J = jac(aux, b)
    v = rng.standard_normal(len(x)) * np.abs(x).max()
    h = 1e-9
    for sign in (1, -1):                                   # no set change within ±h·v
        a2 = inner(x + sign * h * v, b)[1]
        assert np.array_equal(a2[2], aux[2]) and np.array_equal(a2[3], aux[3])
    fd = (inner(x + h * v, b)[0] - inner(x - h * v, b)[0]) / (2 * h)
    assert np.abs(fd - J @ v).max() < 1e-6 * np.abs(J @ v).max()
