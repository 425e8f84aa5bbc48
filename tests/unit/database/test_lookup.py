"""The increment lookup of docs/spec.md §4 on a synthetic screw database (exact 1-D trajectories)."""

from __future__ import annotations

import numpy as np
import pytest
import zarr
from hypothesis import given, settings as hsettings, strategies as st

from hipstab.database.build import build_database
from hipstab.database.lookup import DatabaseLookup, DirectLookup, IngrowthLookup
from hipstab.database.synthetic import simulate


def test_both_lookups_follow_the_protocol(lookup, screw, settings):
    assert isinstance(lookup, IngrowthLookup)
    assert isinstance(DirectLookup(screw, settings=settings, simulate=simulate), IngrowthLookup)


def test_reproduces_stored_trajectories_on_grid_points(built, lookup):
    root = zarr.open_group(str(built), mode="r")
    h_b, t, sig = root["h_b"][:], root["t"][:], root["sigma_x"][:]
    final = h_b[..., -1]
    rows = []
    for i in range(sig.size):
        for j in range(sig.size):
            for b in (0, 1):
                grows, start = final[i, j, b] - h_b[i, j, b, 0], h_b[i, j, b, 0]
                covering = (b == 0 and grows > 0) or (b == 1 and grows < 0)
                for k in (40, 150, 260):
                    if covering and abs(h_b[i, j, b, k] - final[i, j, b]) > 1e-9 \
                            and h_b[i, j, b, k] != start:
                        for jj in (k + 1, k + 37, 400):
                            rows.append((sig[i], sig[j], h_b[i, j, b, k], t[jj] - t[k],
                                         h_b[i, j, b, jj]))
    rows = np.array(rows)
    assert len(rows) > 50
    h_new, info = lookup.increment(rows[:, 2], rows[:, 0], rows[:, 1], 0.0, rows[:, 3])
    np.testing.assert_allclose(h_new, rows[:, 4], rtol=0, atol=1e-12)
    assert info.clamped == 0 and not info.equilibrium.any()


def test_zero_increment_in_the_lazy_zone(lookup):
    # synthetic (-10, -10): growth stops at 0.0984, resorption branch never leaves 0.48
    i = j = 2
    lo, hi = lookup.final[i, j, 0], lookup.final[i, j, 1]
    assert lo < 0.2 < hi
    h = np.linspace(lo + 1e-6, hi - 1e-6, 9)
    h_new, info = lookup.increment(h, -10.0, -10.0, 0.0, 1e4)
    assert np.array_equal(h_new, h) and info.equilibrium.all()
    assert (info.branch[:, 0] == -1).all()
    # off the grid, where all four neighbours are in equilibrium at that h
    h_new, info = lookup.increment(0.3, -7.0, -13.0, 0.0, 500.0)
    assert h_new == 0.3 and info.equilibrium


def test_micromotion_stops_growth_but_not_resorption(lookup):
    grow = dict(h=0.05, sigma_x=-20.0, sigma_y=-30.0, dt=200.0)
    resorb = dict(h=0.3, sigma_x=0.0, sigma_y=-5.0, dt=200.0)
    free_g, _ = lookup.increment(micromotion=0.0, **grow)
    stopped, _ = lookup.increment(micromotion=0.1, **grow)
    beyond, _ = lookup.increment(micromotion=0.5, **grow)
    half, _ = lookup.increment(micromotion=0.05, **grow)
    half_dt, _ = lookup.increment(micromotion=0.0, **{**grow, "dt": 100.0})
    assert free_g > 0.06 and stopped == 0.05 and beyond == 0.05
    assert half == pytest.approx(half_dt, abs=1e-12)  # factor 1 - M/Mc scales deposition time
    free_r, _ = lookup.increment(micromotion=0.0, **resorb)
    moved_r, _ = lookup.increment(micromotion=0.5, **resorb)
    assert free_r < 0.29 and moved_r == free_r


def test_stresses_outside_the_grid_are_clamped_and_counted(lookup):
    h_out, info = lookup.increment([0.1, 0.1, 0.1], [-45.0, -20.0, 5.0], [-30.0, -20.0, 31.0],
                                   0.0, 100.0)
    h_in, info_in = lookup.increment([0.1, 0.1, 0.1], [-30.0, -20.0, 5.0], [-30.0, -20.0, 30.0],
                                     0.0, 100.0)
    assert info.clamped == 2 and info.clamped_mask.tolist() == [True, False, True]
    assert info_in.clamped == 0
    np.testing.assert_array_equal(h_out, h_in)


def test_vectorised_shapes(lookup):
    h = np.full((4, 16), 0.1)
    h_new, info = lookup.increment(h, np.linspace(-30, 30, 16), -12.0, 0.0, 50.0)
    assert h_new.shape == (4, 16) and info.branch.shape == (4, 16, 4)
    assert info.equilibrium.shape == (4, 16)
    with pytest.raises(ValueError):
        lookup.increment(0.1, 0.0, 0.0, 0.0, -1.0)


sites = st.tuples(st.floats(0.02, 0.48), st.floats(-30, 30), st.floats(-30, 30),
                  st.floats(0, 400), st.floats(0, 400))


@hsettings(max_examples=100, deadline=None)
@given(sites)
def test_flow_map_property(lookup, site):
    """Two increments equal one of the summed Δt: exactly on grid points (up to the time
    interpolation), within the bilinear interpolation error between them."""
    h, sx, sy, d1, d2 = site
    two, _ = lookup.increment(lookup.increment(h, sx, sy, 0.0, d1)[0], sx, sy, 0.0, d2)
    one, _ = lookup.increment(h, sx, sy, 0.0, d1 + d2)
    # 10 MPa grid: the interpolation error, measured up to 0.0300 mm (a hypothesis example of
    # 2026-12-15 gave 0.030007); that it shrinks with the grid is
    # test_flow_map_error_shrinks_with_the_grid
    assert abs(two - one) < 0.035
    gx, gy = 10.0 * round(sx / 10), 10.0 * round(sy / 10)
    two, _ = lookup.increment(lookup.increment(h, gx, gy, 0.0, d1)[0], gx, gy, 0.0, d2)
    one, _ = lookup.increment(h, gx, gy, 0.0, d1 + d2)
    assert abs(two - one) < 1e-8


@hsettings(max_examples=100, deadline=None)
@given(st.floats(0.02, 0.48), st.floats(-30, 30), st.floats(-30, 30),
       st.lists(st.floats(0, 2e4), min_size=2, max_size=6))
def test_monotone_in_dt(lookup, h, sx, sy, dts):
    """Where all contributing grid points move the same way, h(Δt) is monotone; on grid
    points always."""
    dts = np.sort(dts)
    h_new, info = lookup.increment(h, sx, sy, 0.0, dts)
    moving = info.branch[0][info.weights[0] > 0]
    steps = np.diff(np.concatenate(([h], h_new)))
    if (moving != 1).all():
        assert (steps >= -1e-15).all()
    if (moving != 0).all():
        assert (steps <= 1e-15).all()


def test_flow_map_error_shrinks_with_the_grid(tmp_path, screw, settings, lookup):
    path = tmp_path / "screw5.zarr"
    build_database(screw, path, settings=settings, step=5, workers=0, simulate=simulate,
                   progress=False)
    fine = DatabaseLookup.open(path)
    rng = np.random.default_rng(3)
    n = 4000
    h, sx, sy = rng.uniform(0.02, 0.48, n), rng.uniform(-30, 30, n), rng.uniform(-30, 30, n)
    d1, d2 = rng.uniform(0, 300, n), rng.uniform(0, 300, n)
    direct = DirectLookup(screw, settings=settings, simulate=simulate)
    truth, _ = direct.increment(h[:400], sx[:400], sy[:400], 0.0, d1[:400])
    errors = []
    for lk in (lookup, fine):
        two, _ = lk.increment(lk.increment(h, sx, sy, 0.0, d1)[0], sx, sy, 0.0, d2)
        one, _ = lk.increment(h, sx, sy, 0.0, d1 + d2)
        got, _ = lk.increment(h[:400], sx[:400], sy[:400], 0.0, d1[:400])
        errors.append((np.percentile(np.abs(two - one), 99), np.median(np.abs(got - truth))))
    assert errors[1][0] < errors[0][0] and errors[1][1] < 0.6 * errors[0][1]


def test_database_matches_direct_simulation(lookup, screw, settings):
    """On grid points from a state of the stored trajectory the database is the direct
    simulation (the synthetic front is 1-D); off the grid the error is the interpolation."""
    direct = DirectLookup(screw, settings=settings, simulate=simulate)
    rng = np.random.default_rng(7)
    n = 300
    h = rng.uniform(0.02, 0.48, n)
    gx, gy = 10.0 * rng.integers(-3, 4, n), 10.0 * rng.integers(-3, 4, n)
    dt = rng.uniform(0, 500, n)
    a, ia = lookup.increment(h, gx, gy, 0.0, dt)
    b, ib = direct.increment(h, gx, gy, 0.0, dt)
    assert np.median(np.abs(a - b)) < 1e-5 and np.abs(a - b).max() < 5e-3
    sx, sy = rng.uniform(-30, 30, n), rng.uniform(-30, 30, n)
    a, _ = lookup.increment(h, sx, sy, 0.0, dt)
    b, _ = direct.increment(h, sx, sy, 0.0, dt)
    assert np.median(np.abs(a - b)) < 5e-3 and np.abs(a - b).max() < 0.06
