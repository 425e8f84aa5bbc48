"""Properties of the remodeling law (eq. 5), micromotion factor (eq. 6) and stimulus."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from hipstab.science.remodeling import RemodelingLaw, effective_rate, micromotion_factor, rate
from hipstab.science.stimuli import plane_strain_from_stress, strain_trace, volumetric

LAW = RemodelingLaw()
stim = st.floats(0.0, 0.01, allow_nan=False)


@given(stim, stim)
def test_rate_monotone(a, b):
    lo, hi = sorted((a, b))
    assert rate(lo, LAW) <= rate(hi, LAW)


@given(st.floats(0.0, 0.01), st.floats(1e-12, 1e-6))
def test_rate_continuous(s, eps):
    # Lipschitz with constant K: continuity with an explicit modulus
    assert abs(rate(s + eps, LAW) - rate(s, LAW)) <= LAW.rate_K * eps * (1 + 1e-9) + 1e-15


@given(stim)
def test_rate_zero_exactly_on_lazy_zone(s):
    inside = LAW.s0_minus <= s <= LAW.s0_plus
    assert (rate(s, LAW) == 0.0) == inside
    if s < LAW.s0_minus:
        assert rate(s, LAW) < 0
    if s > LAW.s0_plus:
        assert rate(s, LAW) > 0


def test_rate_values():
    assert rate(0.0, LAW) == -0.00044
    assert np.isclose(rate(0.00232, LAW), 0.001)


@given(st.floats(0.0, 1.0), st.floats(1e-3, 1.0))
def test_micromotion_factor_bounds(m, mc):
    f = micromotion_factor(m, mc)
    assert 0.0 <= f <= 1.0
    if m >= mc:
        assert f == 0.0


def test_micromotion_factor_endpoints():
    assert micromotion_factor(0.0, 0.1) == 1.0
    assert micromotion_factor(0.1, 0.1) == 0.0
    assert micromotion_factor(0.05, 0.1) == 0.5


@given(st.floats(-0.01, 0.01), st.floats(0.0, 1.0))
def test_micromotion_reduces_deposition_only(u, m):
    ue = effective_rate(u, m, 0.1)
    if u <= 0:
        assert ue == u
    else:
        assert 0.0 <= ue <= u


angles = st.floats(0.0, 2 * np.pi)
comp = st.floats(-1e-2, 1e-2)


@given(comp, comp, comp, angles)
def test_stimulus_rotation_invariant(exx, eyy, exy, phi):
    e = np.array([[exx, exy], [exy, eyy]])
    c, s = np.cos(phi), np.sin(phi)
    r = np.array([[c, -s], [s, c]])
    er = r @ e @ r.T
    a = volumetric([exx, eyy, exy], None, 1.0)
    b = volumetric([er[0, 0], er[1, 1], er[0, 1]], None, 1.0)
    assert np.isclose(a, b, rtol=1e-9, atol=1e-15)


@given(comp, comp, comp, comp, angles)
def test_axisymmetric_stimulus_rotation_invariant_in_rz(err, ezz, erz, ett, phi):
    e = np.array([[err, erz], [erz, ezz]])
    c, s = np.cos(phi), np.sin(phi)
    r = np.array([[c, -s], [s, c]])
    er = r @ e @ r.T
    a = volumetric([err, ezz, erz, ett], None, 1.0)
    b = volumetric([er[0, 0], er[1, 1], er[0, 1], ett], None, 1.0)
    assert np.isclose(a, b, rtol=1e-9, atol=1e-15)


def test_plane_strain_trace_matches_closed_form():
    E, nu = 18000.0, 0.28
    eps = plane_strain_from_stress(np.array([-10.0, -5.0, 3.0]), E, nu)
    assert np.isclose(strain_trace(eps), (1 + nu) * (1 - 2 * nu) / E * (-15.0))
