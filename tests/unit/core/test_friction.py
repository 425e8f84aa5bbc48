"""Properties of S_max (eq. 7) and the effective friction (eq. 8, §3.6)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hipstab.science.friction import capped_s_max, effective_friction, wedge_s_max

TH = math.pi / 6
h_ = st.floats(0.0, 0.5)
p_ = st.floats(0.0, 100.0)
f_ = st.floats(0.0, 0.5)


@given(h_, h_, p_, f_)
def test_wedge_increasing_in_h(h1, h2, p, f):
    lo, hi = sorted((h1, h2))
    assert wedge_s_max(lo, p, f, TH, 600.0) <= wedge_s_max(hi, p, f, TH, 600.0)


@given(h_, p_, p_, f_)
def test_wedge_increasing_in_p(h, p1, p2, f):
    lo, hi = sorted((p1, p2))
    assert wedge_s_max(h, lo, f, TH, 600.0) <= wedge_s_max(h, hi, f, TH, 600.0)


@given(st.floats(math.tan(TH), 5.0))
def test_wedge_rejects_self_locking_f(f):
    with pytest.raises(ValueError, match="tan"):
        wedge_s_max(0.1, 10.0, f, TH, 600.0)


def test_wedge_frictionless_value():
    # f = 0: S = (P + k h) cot θ
    assert np.isclose(wedge_s_max(0.1, 10.0, 0.0, TH, 600.0), 70.0 / math.tan(TH))


@given(st.floats(0.0, 500.0), st.floats(-50.0, 50.0))
def test_f_eff_nonnegative_and_zero_when_open(s, p):
    f = effective_friction(s, p)
    assert f >= 0.0
    if p <= 0.0:
        assert f == 0.0


@given(st.floats(0.0, 500.0), st.floats(1e-9, 1e-3))
def test_f_eff_continuous_at_1_mpa(s, eps):
    below, above = effective_friction(s, 1.0 - eps), effective_friction(s, 1.0 + eps)
    assert abs(below - above) <= s * 2 * eps + 1e-12


@given(h_, p_, f_, st.floats(1.0, 100.0))
def test_capped_s_max(h, p, f, cap):
    s = capped_s_max(wedge_s_max(h, p, f, TH, 600.0), h, 0.02, p, f, cap)
    assert 0.0 <= s <= cap
    if h < 0.02:
        assert np.isclose(s, min(f * p, cap))
