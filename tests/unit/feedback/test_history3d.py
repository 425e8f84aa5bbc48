"""The history store's 3-D layout: (k, 3) surface rows, (N, 3) mesh nodes, the sites' z and the
3-D series, written, verified and read back; a 2-D store keeps its layout (no ``dim``, no z)."""

import attrs
import numpy as np
import pytest

from hipstab.feedback.history import SCALARS, SCALARS_3D, History, site_fields
from hipstab.feedback.metrics3d import SERIES_3D
from hipstab.feedback.state import IterationRecord, LoopState


def _record(k, m, surfaces, n, dim):
    rng = np.random.default_rng(k)
    state = LoopState(iteration=k, time=float(k), h=np.zeros(m), f_eff=np.ones(m), detached=np.zeros(m, bool),
                      gap=np.zeros(m), dt_scale=1.0, last_dh=rng.standard_normal(m), dt=1.0)
    sites = {name: rng.standard_normal(m) for name in site_fields(dim)}
    sites["status"] = np.ones(m, np.int8)
    sites["detached"] = np.zeros(m, np.int8)
    surf = {s: {"position": rng.standard_normal((c, dim)), "stimulus": rng.standard_normal(c),
                "U": rng.standard_normal(c), "displacement": rng.standard_normal((c, dim))}
            for s, c in surfaces.items()}
    names = SCALARS_3D if dim == 3 else SCALARS
    return IterationRecord(iteration=k, time=float(k), dt=1.0, status="running", reason="", state=state,
                           sites=sites, surfaces=surf, mesh_nodes=rng.standard_normal((n, dim)),
                           scalars={name: float(k) for name in names})


@pytest.mark.parametrize("dim", [2, 3])
def test_layout_round_trip(tmp_path, dim):
    m, surfaces, n = 7, {"calcar": 5, "periosteal": 9}, 30
    h = History.create(tmp_path / "h.zarr", attrs={}, rows=4, n_sites=m, surfaces=surfaces, n_nodes=n, dim=dim)
    recs = [_record(k, m, surfaces, n, dim) for k in (1, 2)]
    for r in recs:
        h.write(r)
    h.flush()
    h = History.open(tmp_path / "h.zarr")
    assert h.verify() == 2 and h.dim == dim
    assert ("dim" in h.attrs) == (dim == 3) and ("sites/z" in h.group) == (dim == 3)
    assert h.group["mesh_nodes"].shape == (4, n, dim)
    assert np.array_equal(h.mesh_nodes(1), recs[1].mesh_nodes)
    for s, c in surfaces.items():
        for f in ("position", "displacement"):
            assert h.surface(s, f).shape == (2, c, dim)
            assert np.array_equal(h.surface(s, f)[0], recs[0].surfaces[s][f])
    for name in site_fields(dim):
        if name not in ("status", "detached", "dh"):   # dh is the state's last_dh
            assert np.array_equal(h.site(name)[1], recs[1].sites[name]), name
    assert np.array_equal(h.site("dh")[1], recs[1].state.last_dh)
    names = SCALARS_3D if dim == 3 else SCALARS
    assert {k.split("/")[-1] for k in h.array_names() if k.startswith("scalars/")} == set(names)
    assert set(SERIES_3D) <= set(SCALARS_3D) and "load_factor" in SCALARS_3D


def test_a_3d_store_keeps_the_warm_start_bit_for_bit(tmp_path):
    """The contact forces a 3-D row leaves for the next analysis (``warm/``) come back as
    the same WarmStart (rigid amplitudes unpadded); a row without one (a failed analysis)
    reads as None, and a resumed state carries what the row stored."""
    from hipstab.feedback.history import warm_start
    from hipstab.feedback.run import _state_from_row
    from hipstab.globalmodel.analysis3d import WarmStart

    m, surfaces, n = 7, {"calcar": 5}, 30
    rng = np.random.default_rng(3)
    warm = WarmStart(rng.random(m), rng.standard_normal((m, 2)), rng.standard_normal(6),
                     rng.random(m), rng.standard_normal((m, 2)), rng.standard_normal(6))
    h = History.create(tmp_path / "h.zarr", attrs={}, rows=4, n_sites=m, surfaces=surfaces, n_nodes=n, dim=3)
    r1, r2 = _record(1, m, surfaces, n, 3), _record(2, m, surfaces, n, 3)
    h.write(attrs.evolve(r1, state=attrs.evolve(r1.state, warm=warm)))
    h.write(r2)
    h.flush()
    h = History.open(tmp_path / "h.zarr")
    assert h.verify() == 2
    back = _state_from_row(h, 1).warm
    for f in attrs.fields(WarmStart):
        assert np.array_equal(getattr(back, f.name), getattr(warm, f.name)), f.name
    assert _state_from_row(h, 2).warm is None
    assert warm_start({k: np.full(1, np.nan) for k in ("warm/rest_force_n",)}) is None
    two_d = History.create(tmp_path / "h2.zarr", attrs={}, rows=2, n_sites=m, surfaces=surfaces, n_nodes=n)
    assert "warm" not in two_d.group
