"""Contact: Lamé shrink fit, contact laws at every node (property test), push-out failure."""

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel

STEEL, BONE = M["steel"], M["bone"]


def shrink_fit_pressure(delta, a, b, Es, nus, Et, nut):
    """Closed-form interference pressure of a solid shaft in a tube (plane stress)."""
    return delta / (a * ((1 / Et) * ((b**2 + a**2) / (b**2 - a**2) + nut) + (1 - nus) / Es))


def _ps(E, nu):  # plane-strain effective constants
    return E / (1 - nu**2), nu / (1 - nu)


@pytest.fixture(scope="module")
def coarse():
    m = AxisymModel()
    return m, m.build("coarse", STEEL)


def test_lame_shrink_fit_pressure():
    m = AxisymModel()
    g = m.build("default", STEEL)
    r = two_state_analysis(g, 1.0, 0.01, np.zeros((g.mesh.n_nodes, 2)))
    assert r.equilibrium, r.reason
    p_stress = shrink_fit_pressure(0.01, 10, 15, STEEL.E_MPa, STEEL.nu, BONE.E_MPa, BONE.nu)
    p_strain = shrink_fit_pressure(0.01, 10, 15, *_ps(STEEL.E_MPa, STEEL.nu), *_ps(BONE.E_MPa, BONE.nu))
    s = g.interface.s
    mid = np.abs(s - 0.5) < 0.15
    p = r.rest.pressure[mid].mean()
    lo, hi = sorted([p_stress, p_strain])
    assert 0.97 * lo < p < 1.03 * hi, (p, p_stress, p_strain)


def check_laws(state, mu, tol_gap=1e-6):
    c = state.contact
    p, tau, gap = c.pressure, c.shear, c.gap
    assert np.all(gap >= -tol_gap)                         # no penetration
    assert np.all(p >= 0)                                  # no tension
    assert np.all(np.abs(tau) <= mu * p * (1 + 1e-6) + 1e-6)  # Coulomb cone
    slip = c.status == "slip"
    # slip only on the friction bound (to the solver tolerance ρ·tol_gap ≈ 0.05 MPa)
    assert np.allclose(np.abs(tau[slip]), mu[slip] * p[slip], rtol=1e-3, atol=0.05)
    assert np.all(p[c.status == "open"] == 0)


@settings(max_examples=6, deadline=None, phases=[Phase.explicit, Phase.generate], suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(P=st.floats(0.0, 8000.0), mu=st.floats(0.2, 1.5), delta=st.floats(0.002, 0.02),
       seed=st.integers(0, 1000))
def test_contact_laws_hold_at_every_node(coarse, P, mu, delta, seed):
    m, g = coarse
    n = len(g.interface)
    mus = mu * np.random.default_rng(seed).uniform(0.5, 1.0, n)
    r = two_state_analysis(g, mus, delta, m.loads(g, axial_N=P))
    for state in (r.rest, r.peak):
        if state is not None and state.contact.converged:
            check_laws(state, mus)
    if r.equilibrium:
        # stick means no relative tangential motion in the peak step
        stick = r.peak.status == "stick"
        assert np.all(np.abs(r.micromotion[stick]) < 1e-6)
    else:
        assert "friction capacity" in r.reason or "slip" in r.reason


def test_push_out_failure_near_friction_capacity():
    m = AxisymModel()
    g = m.build("coarse", STEEL)
    mu, delta = 0.3, 0.01
    rest = two_state_analysis(g, mu, delta, np.zeros((g.mesh.n_nodes, 2)))
    a, L = m.bone_inner_radius, m.bone_length - m.stem_tip_z
    p = rest.rest.pressure[np.abs(g.interface.s - 0.5) < 0.2].mean()
    capacity = 2 * np.pi * a * L * mu * p
    lo, hi = 0.5 * capacity, 1.5 * capacity  # bisection on the failure load
    assert two_state_analysis(g, mu, delta, m.loads(g, axial_N=lo)).equilibrium
    failed = two_state_analysis(g, mu, delta, m.loads(g, axial_N=hi))
    assert not failed.equilibrium and "friction capacity" in failed.reason
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        if two_state_analysis(g, mu, delta, m.loads(g, axial_N=mid)).equilibrium:
            lo = mid
        else:
            hi = mid
    last = two_state_analysis(g, mu, delta, m.loads(g, axial_N=lo))
    # failure load vs the classical estimate (rest pressure) and vs the loaded capacity μΣλ
    assert 0.75 * capacity < hi < 1.05 * capacity, (hi, capacity)
    assert abs(hi / (mu * last.peak.contact.force_n.sum()) - 1) < 0.03
