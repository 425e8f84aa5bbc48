"""The local remodeling loop: lazy zone, bounds, time limit, micromotion, cell invariants."""


import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from hipstab.local import LocalSettings, simulate
from hipstab.local.sampling import sample_points
from hipstab.plugins.bead.model import BeadModel
from hipstab.plugins.screw.model import ScrewModel

FAST = LocalSettings(max_step_mm=0.01, max_steps=4)


def test_lazy_zone_everywhere_nothing_moves():
    # σy = -5 MPa at h = 0.3: S ≈ 50 µε/MPa × 5 = 250 µε... below S0-: pick a stress in the
    # lazy zone instead: about 15 MPa at h = 0.4 gives S ≈ 45 × 15 ≈ 700 µε
    # (at d_s 5 µm: at the default 2.5 µm the node next to the B corner samples 2.5 µm
    # nearer its singularity and leaves the lazy zone)
    r = simulate(ScrewModel(), 0.0, -15.0, 0.4, settings=LocalSettings(max_step_mm=0.01, max_steps=4,
                                                                       sampling_depth_mm=0.005))
    assert r.status == "equilibrium" and r.steps == 0
    assert np.all((r.stimulus > 0.00044) & (r.stimulus < 0.00132))
    assert np.array_equal(r.fronts[-1], r.fronts[0])


def test_unloaded_cell_resorbs():
    r = simulate(ScrewModel(), 0.0, 0.0, 0.1, settings=LocalSettings(max_step_mm=0.02))
    assert r.status == "resorbed" and r.h_b[-1] < 0.02
    assert np.all(np.diff(r.h_b) <= 0)


def test_time_limit_stops_exactly():
    r = simulate(ScrewModel(), 0.0, -25.0, 0.2, settings=LocalSettings(max_step_mm=0.01), t_end=50.0)
    assert r.status == "time_limit" and r.t[-1] == 50.0
    assert r.h_b[-1] > 0.2


def test_micromotion_beyond_critical_stops_deposition():
    r = simulate(ScrewModel(), 0.0, -25.0, 0.2, settings=FAST, micromotion_mm=0.2)
    assert r.status == "equilibrium" and r.steps == 0


def test_bad_input():
    with pytest.raises(ValueError):
        simulate(ScrewModel(), 0, -10, 0.6)
    with pytest.raises(ValueError):
        simulate(ScrewModel(), 0, -10, 0.2, wall="glued")


def test_corner_sample_is_inside_at_distance_ds():
    nodes = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    normals = np.array([[0.0, -1.0]] * 3)
    p = sample_points(nodes, normals, 0.005)
    assert np.allclose(p, [[0.005, 0.005], [0.5, 0.005], [0.995, 0.005]])


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sx=st.floats(-30, 30), sy=st.floats(-30, 30), h0=st.floats(0.03, 0.45),
       bead=st.booleans())
def test_front_stays_in_cell_and_b_on_wall(sx, sy, h0, bead):
    model = BeadModel() if bead else ScrewModel()
    h0 = min(h0, model.h_max * 0.95)
    r = simulate(model, sx, sy, h0, settings=LocalSettings(max_step_mm=0.01, max_steps=3))
    assert r.status in ("equilibrium", "full", "resorbed", "step_limit")
    assert len(r.t) == r.steps + 1 and np.all(np.diff(r.t) > 0)
    for f in r.fronts:
        assert np.allclose(model.clip_to_cell(f), f, atol=1e-12)
        assert f[0, 0] == 0.0
        assert np.allclose(model.slide_to_wall(f[-1]), f[-1], atol=1e-12)


@pytest.mark.slow
def test_screw_final_ingrowth_non_decreasing_in_compression():
    coarse = LocalSettings(max_step_mm=0.01)
    finals = [simulate(ScrewModel(), 0.0, -s, 0.02, settings=coarse).h_b[-1] for s in (5, 12, 20, 28)]
    assert all(b >= a - 1e-3 for a, b in zip(finals, finals[1:])), finals
