"""Metrics at equal remodeling time, and the interface end-zone stresses."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.feedback.ends import apply_end_zone, end_zone_map
from hipstab.feedback.metrics import SERIES, at_times, resorbed_area, surface_change


def test_at_times_interpolates_in_time_not_rows():
    times = np.array([10.0, 30.0, 100.0])
    series = {"calcar_resorption_mm2": np.array([1.0, 3.0, 10.0]),
              "interface_shear_capacity_N": np.array([500.0, 400.0, 300.0])}
    rows = at_times(times, series, [120.0, 5.0, 65.0])
    assert [r["time"] for r in rows] == [5.0, 65.0, 120.0]
    early, mid, late = rows
    assert early["calcar_resorption_mm2"] == pytest.approx(0.5)  # areas start from 0 at t = 0
    assert early["interface_shear_capacity_N"] == 500.0          # others hold their first row
    assert mid["calcar_resorption_mm2"] == pytest.approx(6.5)
    assert mid["interface_shear_capacity_N"] == pytest.approx(350.0)
    assert mid["iteration"] == 3
    assert late == {"time": 120.0, "reached": False}


def test_series_names_are_history_scalars():
    from hipstab.feedback.history import SCALARS

    assert set(SERIES) | {"load_factor"} <= set(SCALARS)


def _sides(n, spacing):
    side = np.array(["medial"] * n + ["lateral"] * n)
    y = -np.arange(n) * spacing
    xy = np.column_stack([np.r_[np.full(n, -10.0), np.full(n, 10.0)], np.r_[y, y]])
    s = np.r_[np.linspace(0, 1, n), np.linspace(0, 1, n)]
    return side, s, xy


@pytest.mark.parametrize("n", [21, 41, 161])
def test_end_zone_value_is_mesh_independent(n):
    """A field with a 1/√d singularity at both ends of each side: nodal end values grow
    with refinement, the end-zone values do not."""
    length = 100.0
    side, s, xy = _sides(n, length / (n - 1))
    d = s * length
    field = 1.0 / np.sqrt(np.maximum(d, 1e-3)) + 1.0 / np.sqrt(np.maximum(length - d, 1e-3)) + 0.01 * d
    zmap = end_zone_map(side, s, xy, 5.0)
    out = apply_end_zone(zmap, field)
    exact_at_5 = 1 / np.sqrt(5) + 1 / np.sqrt(95) + 0.05
    first = np.flatnonzero(side == "medial")[0]
    assert out[first] == pytest.approx(exact_at_5, rel=0.06)
    far = (d >= 5.0) & (d <= length - 5.0)
    assert np.array_equal(out[far], field[far])


def test_end_zone_never_uses_the_end_node():
    side, s, xy = _sides(11, 10.0)  # node spacing 10 mm > zone 5 mm
    field = np.arange(22.0) ** 2
    out = apply_end_zone(end_zone_map(side, s, xy, 5.0), field)
    assert out[0] == field[1] and out[10] == field[9]
    assert out[11] == field[12] and out[21] == field[20]


def test_end_zone_zero_keeps_nodal_values():
    side, s, xy = _sides(5, 1.0)
    assert end_zone_map(side, s, xy, 0.0) is None
    v = np.arange(10.0)
    assert np.array_equal(apply_end_zone(None, v), v)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 40), length=st.floats(0.5, 50.0), move=st.floats(-0.5, 0.5),
       angle=st.floats(0.0, 6.283))
def test_surface_change_of_a_uniform_normal_move_is_move_times_length(n, length, move, angle):
    """A straight chain moved by ``move`` along its normal sweeps |move|·length, on the
    resorbed side for an inward move and on the deposited side for an outward one, whatever
    its orientation and node count; a tangential move changes nothing."""
    t = np.array([np.cos(angle), np.sin(angle)])
    normal = np.array([-t[1], t[0]])
    p0 = np.linspace(0.0, length, n)[:, None] * t
    normals = np.tile(normal, (n, 1))
    resorbed, deposited = surface_change(p0, p0 + move * normal, normals)
    assert resorbed == pytest.approx(max(-move, 0.0) * length, abs=1e-12)
    assert deposited == pytest.approx(max(move, 0.0) * length, abs=1e-12)
    assert resorbed_area(p0, p0 + move * normal, normals) == resorbed
    assert surface_change(p0, p0 + 0.3 * t, normals) == pytest.approx((0.0, 0.0), abs=1e-12)
