"""The local cell is linear in the applied stresses and S = λ|tr Δε| is sign-invariant, so
(−σx, −σy) gives the same trajectory bit for bit; the database build copies such points
(hipstab.database.build.mirror_symmetric) and must give the same bytes as computing them."""

import numpy as np
import pytest
import zarr

from hipstab.database.build import build_database, mirror_symmetric
from hipstab.database.grid import StressGrid
from hipstab.local import LocalSettings, simulate
from hipstab.plugins.bead.model import BeadModel
from hipstab.plugins.screw.model import ScrewModel


@pytest.mark.parametrize("model, sx, sy, h0, wall", [
    (ScrewModel(), -5.0, -15.0, 0.02, "roller"),
    (ScrewModel(), 10.0, -5.0, 0.3, "fixed"),
    (BeadModel(), -30.0, 25.0, 0.25, "roller"),
])
def test_negated_stresses_give_the_same_trajectory(model, sx, sy, h0, wall):
    settings = LocalSettings(max_steps=25)
    a = simulate(model, sx, sy, h0, wall, settings)
    b = simulate(model, -sx, -sy, h0, wall, settings)
    assert a.status == b.status and a.steps == b.steps
    for x, y in ((a.t, b.t), (a.h_b, b.h_b), (a.h_m, b.h_m), (a.stimulus, b.stimulus)):
        assert np.array_equal(x, y)


def _real_simulate(*args, **kwargs):  # not hipstab.local.simulate itself: no mirror copies
    return simulate(*args, **kwargs)


def test_mirror_copies_give_the_same_database(tmp_path, monkeypatch):
    model = ScrewModel()
    grid = StressGrid(step=10.0, sigma_min=-10.0, sigma_max=10.0)
    settings = LocalSettings(max_steps=30)
    assert mirror_symmetric(model, simulate, grid)
    assert not mirror_symmetric(model, _real_simulate, grid)
    assert not mirror_symmetric(model, simulate, StressGrid(step=10.0, sigma_min=-10.0, sigma_max=20.0))
    ref = tmp_path / "ref.zarr"
    build_database(model, ref, settings=settings, grid=grid, workers=0,
                   simulate=_real_simulate, progress=False, chunk_y=2)
    import hipstab.local

    calls = []

    def counted(*args, **kwargs):
        calls.append(args[1:4])
        return simulate(*args, **kwargs)

    monkeypatch.setattr(hipstab.local, "simulate", counted)  # the default, counted
    for chunk_y in (1, 3):  # mirror in another chunk / in the same chunk (centre row)
        out = tmp_path / f"mirror{chunk_y}.zarr"
        calls.clear()
        build_database(model, out, settings=settings, grid=grid, workers=0, progress=False,
                       chunk_y=chunk_y)
        assert len(calls) == 5 * 2  # σx = −10 row, (0, −10), (0, 0); both starts
        a, b = zarr.open_group(str(ref), mode="r"), zarr.open_group(str(out), mode="r")
        assert b["done"][:].all()
        for name in ("h_b", "h_m", "t_end", "status", "steps"):
            assert np.array_equal(a[name][:], b[name][:]), name
