"""Bone change per Gruen zone in per cent (hipstab.feedback.gruen) on hand-made meshes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.feedback.gruen import as_dict, pct_at, pct_rows, percent_change, zone_sums
from hipstab.feedback.metrics import element_areas, gruen_zone_areas, gruen_zones


def quad8_grid(xs, ys):
    """A structured quad8 mesh of the rectangle xs × ys (straight edges, mid nodes halfway)."""
    nodes, index = [], {}

    def node(p):
        key = (round(p[0], 9), round(p[1], 9))
        if key not in index:
            index[key] = len(nodes)
            nodes.append(p)
        return index[key]

    elements = []
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            c = [(xs[i], ys[j]), (xs[i + 1], ys[j]), (xs[i + 1], ys[j + 1]), (xs[i], ys[j + 1])]
            mids = [tuple((np.add(c[k], c[(k + 1) % 4]) / 2).tolist()) for k in range(4)]
            elements.append([node(p) for p in c + mids])
    return np.array(nodes, float), np.array(elements)


def two_walls(dy):
    """Medial wall x ∈ [-20, -10], lateral x ∈ [10, 20], both y ∈ [-15, 30], rows of height dy."""
    ys = np.arange(-15.0, 30.0 + 1e-9, dy)
    n1, e1 = quad8_grid(np.linspace(-20, -10, 3), ys)
    n2, e2 = quad8_grid(np.linspace(10, 20, 3), ys)
    return np.vstack([n1, n2]), np.vstack([e1, e2 + len(n1)])


@pytest.mark.parametrize("dy", [5.0, 7.5, 2.5])
def test_zone_areas_of_two_walls(dy):
    """Stem tip at y = 0, bone top 30: each of zones 1–3 and 7–5 is a 10 × 10 mm² square,
    zone 4 the two 10 × 15 walls below the tip — whether element rows align with the zone
    lines (dy = 5, 2.5) or straddle them (7.5: clipped)."""
    nodes, el = two_walls(dy)
    areas = gruen_zone_areas(nodes, el, 0.0, 30.0, axisym=False)
    assert areas == pytest.approx({1: 100, 2: 100, 3: 100, 4: 300, 5: 100, 6: 100, 7: 100})
    if dy != 7.5:  # rows aligned: the element-centroid zones give the same amounts
        zones = gruen_zones(nodes[el].mean(axis=1), 0.0, 30.0, axisym=False)
        assert zone_sums(element_areas(nodes, el), zones) == pytest.approx(areas)


def test_axisymmetric_zones_are_1_to_4():
    nodes, el = quad8_grid(np.linspace(10, 20, 3), np.arange(-15.0, 30.1, 5.0))
    areas = gruen_zone_areas(nodes, el, 0.0, 30.0, axisym=True)
    assert areas == pytest.approx({1: 100, 2: 100, 3: 100, 4: 150, 5: 0, 6: 0, 7: 0})
    pct = percent_change(areas, {1: -10.0, 4: 15.0})
    assert pct == pytest.approx({"1": -10.0, "2": 0.0, "3": 0.0, "4": 10.0})  # no 5-7: no bone


def test_resorbing_the_calcar_edge_is_a_loss_in_zone_7_only():
    """Moving the medial wall's top (y = 30) down by 1 mm removes 10 mm² of zone 7: −10 %."""
    nodes, el = two_walls(5.0)
    moved = nodes.copy()
    top = (nodes[:, 1] > 29.9) & (nodes[:, 0] < 0)
    moved[top, 1] -= 1.0
    zones = gruen_zones(nodes[el].mean(axis=1), 0.0, 30.0, axisym=False)
    a0 = element_areas(nodes, el)
    pct = percent_change(zone_sums(a0, zones), zone_sums(element_areas(moved, el) - a0, zones))
    assert pct["7"] == pytest.approx(-10.0)
    assert all(v == pytest.approx(0.0, abs=1e-12) for z, v in pct.items() if z != "7")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.1, 50.0), st.floats(-1.0, 3.0), st.integers(1, 7)),
                min_size=2, max_size=40), st.integers(1, 39))
def test_percent_change_is_additive_over_elements_and_bounded(elements, cut):
    """A zone's change is the sum of its elements' changes: the per cent of all elements is the
    area-weighted mean of the per cents of any split of them; an element loses at most its
    own area (the fraction −1 … 3 of it here), so no zone goes below −100 %."""
    a0 = np.array([e[0] for e in elements])
    d = np.array([e[1] for e in elements]) * a0
    zones = np.array([e[2] for e in elements])
    whole = percent_change(zone_sums(a0, zones), zone_sums(d, zones))
    cut = min(cut, len(a0) - 1)
    parts = [slice(0, cut), slice(cut, None)]
    for z, v in whole.items():
        z = int(z)
        num = den = 0.0
        for p in parts:
            a_p = zone_sums(a0[p], zones[p])[z]
            if a_p > 0:
                num += percent_change(zone_sums(a0[p], zones[p]), zone_sums(d[p], zones[p]))[str(z)] * a_p
                den += a_p
        assert v == pytest.approx(num / den, rel=1e-9, abs=1e-9)
        assert v >= -100.0 - 1e-9
        assert v <= 100.0 * 3 + 1e-9


def test_pct_at_starts_from_zero_and_ends_with_the_run():
    time = np.array([10.0, 20.0])
    pct = np.array([[-1.0] * 7, [-3.0] * 7])
    pct[:, 4:] = np.nan  # an axisymmetric run: no zones 5-7
    rows = pct_at(time, pct, [5.0, 15.0, 20.0, 25.0])
    assert rows[0, 0] == pytest.approx(-0.5) and rows[1, 0] == pytest.approx(-2.0)
    assert rows[2, 3] == -3.0 and np.isnan(rows[3]).all() and np.isnan(rows[:, 4:]).all()
    assert as_dict(rows[1]) == pytest.approx({"1": -2.0, "2": -2.0, "3": -2.0, "4": -2.0})
    assert pct_rows({1: 10.0}, [{1: 1.0}, {1: -2.0}])[:, 0].tolist() == [10.0, -20.0]
