"""The dissertation's interface resorption (lost ingrowth) and the smooth interlock blend:
hand-computed interfaces and properties (docs/spec.md §9.1 amendments of 2026-12-25)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hipstab.feedback import metrics as M
from hipstab.science.friction import capped_s_max, interlock_weight, wedge_s_max

TH = np.pi / 6


def _line(n: int, length: float, side: str = "medial"):
    """n sites evenly spaced on a straight interface of ``length`` mm."""
    y = np.linspace(0.0, -length, n)
    return np.full(n, side), np.linspace(0.0, 1.0, n), np.zeros(n), y


def test_hand_computed_interface():
    """Five sites 1 mm apart (tributary lengths ½, 1, 1, 1, ½): lost ingrowth 0.1 mm on the
    middle three and none elsewhere → area 0.3 mm², resorbed length 3 mm; the site at h_min
    counts as detached (no interlock), the one above it does not."""
    side, s, x, y = _line(5, 4.0)
    group = np.zeros(5, int)
    h_init = np.full(5, 0.48)
    h = np.array([0.48, 0.38, 0.38, 0.38, 0.48])
    out = M.interface_metrics(side, s, x, y, group, h, h_init, np.full(5, 0.02), np.zeros(5),
                              axisymmetric=False)
    assert out["interface_resorption_area_mm2"] == {"medial": pytest.approx(0.3)}
    assert out["interface_resorbed_length_mm"] == {"medial": pytest.approx(3.0)}
    assert out["interface_detached_length_mm"] == {"medial": 0.0}
    h[2] = 0.01
    out = M.interface_metrics(side, s, x, y, group, h, h_init, np.full(5, 0.02), np.zeros(5), False)
    assert out["interface_resorption_area_mm2"]["medial"] == pytest.approx(0.2 + 0.47)
    assert out["interface_detached_length_mm"]["medial"] == pytest.approx(1.0)


def test_smooth_sites_and_growth_lose_nothing():
    side, s, x, y = _line(4, 3.0)
    group = np.array([-1, -1, 0, 0])      # two smooth sites (h ≡ 0 < their h_init would be a bug)
    h_init = np.array([0.3, 0.3, 0.2, 0.2])
    h = np.array([0.0, 0.0, 0.25, 0.2])   # growth beyond h_init, and a site at rest
    out = M.interface_metrics(side, s, x, y, group, h, h_init, np.zeros(4), np.zeros(4), False)
    assert out["interface_resorption_area_mm2"]["medial"] == 0.0
    assert out["interface_resorbed_length_mm"]["medial"] == 0.0


def test_axisymmetric_interface_reported_for_both_sides():
    side, s, x, y = _line(3, 2.0)
    out = M.interface_metrics(side, s, x, y, np.zeros(3, int), np.full(3, 0.4), np.full(3, 0.5),
                              np.full(3, 0.02), np.zeros(3), axisymmetric=True)
    assert out["interface_resorption_area_mm2"] == {"medial": pytest.approx(0.2), "lateral": pytest.approx(0.2)}


sites = st.integers(2, 30)


@given(sites, st.floats(1.0, 200.0), st.data())
def test_area_nonnegative_zero_at_start_and_additive(n, length, data):
    side, s, x, y = _line(n, length)
    group = np.zeros(n, int)
    h_init = np.array(data.draw(st.lists(st.floats(0.02, 0.48), min_size=n, max_size=n)))
    h = np.array(data.draw(st.lists(st.floats(0.0, 0.48), min_size=n, max_size=n)))
    area = M.interface_integral(side, s, x, y, M.lost_ingrowth(group, h, h_init))["medial"]
    assert area >= 0.0
    assert M.interface_integral(side, s, x, y, M.lost_ingrowth(group, h_init, h_init))["medial"] == 0.0
    # additive over segments: the sites split in two sets give the two parts of the whole
    cut = data.draw(st.integers(0, n))
    first = np.arange(n) < cut
    parts = [M.interface_integral(side, s, x, y, M.lost_ingrowth(np.where(m, 0, -1), h, h_init))["medial"]
             for m in (first, ~first)]
    assert sum(parts) == pytest.approx(area, rel=1e-12, abs=1e-12)
    # never more than the whole initial ingrowth, never more than the interface length × h_init
    assert area <= float(np.max(h_init)) * length * (1 + 1e-12)


@given(st.floats(0.0, 0.6), st.floats(1e-4, 0.05), st.floats(1e-9, 1e-3))
def test_interlock_weight_is_continuous(h, band, eps):
    """|w(h + ε) − w(h)| ≤ 1.5 ε / band (the smoothstep's largest slope), w ∈ [0, 1]."""
    a, b = interlock_weight(h, 0.02, band), interlock_weight(h + eps, 0.02, band)
    assert 0.0 <= a <= 1.0 and 0.0 <= b <= 1.0
    assert abs(float(b - a)) <= 1.5 * eps / band + 1e-12


@given(st.floats(0.0, 0.48), st.floats(0.0, 30.0), st.floats(0.0, 0.5), st.floats(1e-3, 0.05),
       st.floats(1e-9, 1e-4))
def test_blended_s_max_is_continuous_in_h(h, p, f, band, eps):
    """S_max(h) is Lipschitz: no jump at h_min (the old switch jumped by (P + k·h_min)·c − f·P)."""
    def s(hh):
        return float(capped_s_max(wedge_s_max(hh, p, f, TH, 600.0), hh, 0.02, p, f, np.inf, band))

    slope = 600.0 * 5.0 + 1.5 / band * wedge_s_max(0.02 + band, p, f, TH, 600.0)  # dS/dh bound
    assert abs(s(h + eps) - s(h)) <= slope * eps + 1e-9


def test_blend_ends_and_hard_switch():
    h = np.array([0.0, 0.02, 0.03, 0.2])
    full = wedge_s_max(h, 10.0, 0.3, TH, 600.0)
    blended = capped_s_max(full, h, 0.02, 10.0, 0.3, np.inf, 0.01)
    assert blended[:2].tolist() == pytest.approx([3.0, 3.0])   # f·P at and below h_min
    assert blended[2:].tolist() == pytest.approx(full[2:].tolist())  # eq. 7 from h_min + band
    hard = capped_s_max(full, h, 0.02, 10.0, 0.3, np.inf, 0.0)
    assert hard.tolist() == pytest.approx([3.0, full[1], full[2], full[3]])  # the old rule


def test_blend_converges_as_the_band_shrinks():
    """As the band shrinks, the blended S_max converges to eq. 7 everywhere above h_min (the
    gap between two small bands is bounded by the smaller band's region)."""
    h = np.linspace(0.0, 0.48, 2001)
    full = wedge_s_max(h, 5.0, 0.3, TH, 600.0)
    cap = {b: capped_s_max(full, h, 0.02, 5.0, 0.3, 50.0, b) for b in (0.004, 0.002, 0.001)}
    outside = h >= 0.02 + 0.004
    assert np.array_equal(cap[0.004][outside], cap[0.001][outside])
    d1 = np.abs(cap[0.004] - cap[0.002]).sum() * (h[1] - h[0])
    d2 = np.abs(cap[0.002] - cap[0.001]).sum() * (h[1] - h[0])
    assert d2 < 0.75 * d1  # the L1 difference halves with the band
