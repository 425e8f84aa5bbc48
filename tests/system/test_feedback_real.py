"""The feedback loop with the real local model: database mode against direct mode.

A small screw database (σ from −30 to 10 MPa in 10 MPa steps, covering the interface
stresses of this case) is built once; two iterations of Table 6 case 1 on the coarse
mesh then run with increments from the database and from direct local simulations.
"""

from pathlib import Path

import attrs
import numpy as np
import pytest

from hipstab.config.case import load_case
from hipstab.feedback import run
from hipstab.feedback.history import History
from hipstab.feedback.lookups import local_settings
from hipstab.feedback.timings import PARTS

CASE = Path(__file__).resolve().parents[2] / "cases" / "table6" / "case1.toml"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def case():
    c = load_case(CASE)
    return attrs.evolve(c, global_=attrs.evolve(c.global_, mesh="coarse", mesh_counts={}),
                        run=attrs.evolve(c.run, max_iterations=2))


@pytest.fixture(scope="module")
def database(case, tmp_path_factory):
    from hipstab.database import StressGrid, build_database
    from hipstab.config.resolve import resolve

    model = resolve(case).segments[0].model
    path = tmp_path_factory.mktemp("db") / "screw.zarr"
    build_database(model, path, wall="roller", settings=local_settings(case),
                   grid=StressGrid(step=10.0, sigma_min=-30.0, sigma_max=10.0), workers=2,
                   progress=False)
    return path


def test_database_and_direct_modes_agree(case, database, tmp_path):
    from hipstab.database import DatabaseLookup

    lookup = DatabaseLookup.open(database)

    def from_db(g, h, sx, sy, m, dt, dt_max=None):
        h_new, info = lookup.increment(h, sx, sy, m, dt)
        return h_new, info.clamped

    summaries = [run(case, tmp_path / "db", increment=from_db, quiet=True),
                 run(case, tmp_path / "direct", local="direct", quiet=True)]
    for s in summaries:  # the time breakdown names every part and adds up to the total
        t = s["timings"]
        assert list(t) == [*PARTS, "total"]
        assert sum(v for k, v in t.items() if k != "total") == pytest.approx(t["total"], rel=1e-9)
        assert min(t.values()) >= -1e-6 and t["global"] > 0 and t["plots"] > 0
    assert summaries[1]["timings"]["local"] > summaries[0]["timings"]["local"]  # simulations
    a = History.open(tmp_path / "db" / "history.zarr")
    b = History.open(tmp_path / "direct" / "history.zarr")
    h0 = load_case(CASE).interface.segments[0].initial_ingrowth_mm
    dh_a, dh_b = a.site("h")[-1] - h0, b.site("h")[-1] - h0
    moved = np.abs(dh_b).max()
    assert moved > 1e-3  # the case really remodels in two iterations
    err = np.abs(dh_a - dh_b)
    print(f"direct vs database (10 MPa grid): max |Δh| {moved:.4f} mm, "
          f"max error {err.max():.4f} mm, median {np.median(err):.4f} mm")
    # the database error against direct simulation, measured per increment on a 10 MPa grid
    # (docs/database.md): max 0.026 mm, median 0.009 mm — mostly because direct mode
    # restarts from a flat front at depth h while the database follows the grown front
    assert err.max() <= 0.026
    assert np.median(err) <= 0.009
    big = np.abs(dh_b) > 0.5 * moved
    assert (np.sign(dh_a[big]) == np.sign(dh_b[big])).all()
