"""The real screw cell (hipstab.local.simulate) through the database, on a 2 × 2 stress grid.

Slow (tens of seconds of BEM; marked ``slow``, which CI runs). The database error over the
full stress range is measured by ``bench/database.py error``.
"""

from __future__ import annotations

import numpy as np
import pytest

from hipstab.database.build import build_database
from hipstab.database.grid import StressGrid
from hipstab.database.lookup import DatabaseLookup, DirectLookup

pytestmark = pytest.mark.slow


def test_real_screw_database_against_direct_simulation(tmp_path, screw):
    import hipstab.local as local

    path = tmp_path / "screw.zarr"
    grid = StressGrid(step=10.0, sigma_min=-20.0, sigma_max=-10.0)
    build_database(screw, path, settings=local.LocalSettings(), grid=grid, workers=0,
                   progress=False)
    lookup = DatabaseLookup.open(path)
    assert lookup.final[1, 1, 0] > 0.02  # σx = σy = -10 MPa: grows from 0.02 mm
    # on a grid point, from a state on the stored growth trajectory: the stored trajectory
    i = j = 1
    h_b = lookup.mono[i, j, 0]
    k = int(np.argmax(h_b > 0.5 * (h_b[0] + h_b[-1])))
    dt = lookup.t[k + 20] - lookup.t[k]
    h_new, _ = lookup.increment(h_b[k], -10.0, -10.0, 0.0, dt)
    assert h_new == pytest.approx(h_b[k + 20], abs=1e-12)
    # direct simulation from the branch's own start (same flat initial front) = database
    direct = DirectLookup(screw, "roller", local.LocalSettings())
    h0 = float(lookup.h_init[0])
    d_start, _ = direct.increment(h0, -10.0, -10.0, 0.0, lookup.t[k])
    db_start, _ = lookup.increment(h0, -10.0, -10.0, 0.0, lookup.t[k])
    assert abs(d_start - db_start) < 2e-3
    # restarted mid-way from a flat front at h, the direct simulation moves the same way but
    # not by the same amount: the database remembers the evolved front shape (measured in
    # bench/database.py error --on-grid; here ~70% more growth for the flat restart)
    d_mid, _ = direct.increment(h_b[k], -10.0, -10.0, 0.0, dt)
    assert np.sign(d_mid - h_b[k]) == np.sign(h_new - h_b[k])
