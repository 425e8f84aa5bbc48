"""Slot regressions for the two local-model defects of issue 12 (both failed on the old code)."""

import numpy as np
import pytest

from hipstab.local import LocalSettings, simulate
from hipstab.plugins.slot.model import END_MARGIN, SlotModel

DS_25 = LocalSettings(max_step_mm=0.002, sampling_depth_mm=0.0025)


def test_cavity_end_is_kept_between_b_and_the_corner():
    m = SlotModel(corner="sharp")
    front = m.initial_front(0.1, 9)
    margin = END_MARGIN * m.corner_cavity_radius_mm
    below_b = m.place_surface_end("CV", "BC", np.array([0.1, -0.297]), front)
    assert np.allclose(below_b, [0.1, -0.1 + margin])
    into_mouth = m.place_surface_end("CV", "CD", np.array([0.03, 0.0]), front)
    assert np.allclose(into_mouth, [0.1 + margin, 0.0])
    inside = m.place_surface_end("CV", "BC", np.array([0.1, -0.03]), front)
    assert np.allclose(inside, [0.1, -0.03])


@pytest.mark.slow
def test_sharp_corner_cavity_stays_on_its_segments():
    # old code: the wall end slid 0.116 mm below B and the surface end to x = 0.0285 (inside
    # the slot mouth); B then "resorbed" off a bonded wall (X_b 0.004, dissertation 0.100)
    m = SlotModel(corner="sharp")
    r = simulate(m, -20.0, -20.0, 0.1, "fixed", DS_25)
    for front, (cav,) in zip(r.fronts, r.surfaces):
        assert front[-1][1] < cav[0][1] < 0.0 and cav[0][0] == pytest.approx(0.1)
        assert cav[-1][0] >= 0.1 and cav[-1][1] == pytest.approx(0.0)
    assert r.status == "equilibrium" and r.h_b[-1] == pytest.approx(0.1, abs=0.002)


@pytest.mark.slow
def test_round_off_does_not_stop_the_slot_early():
    # old code: B at rest on the bonded wall, Δh_b = ±1e-17 read as oscillation, "equilibrium"
    # after 54 steps with X_m = +0.0335 while the middle was still resorbing
    r = simulate(SlotModel(), -20.0, -20.0, 0.05, "fixed", DS_25)
    assert r.status == "equilibrium"
    assert r.h_m[-1] < -0.005 and r.h_b[-1] > 0.05     # dissertation: −0.0148 / +0.0548
