"""Published numbers hipstab reproduces (docs/reproduction.md), at the shipped defaults.

Table 1 (slot, σx = σy = −20 MPa, movement limit 2 µm): the rows that agree at the default
sampling depth must keep agreeing — same signs of X_m and X_b (|X| < 2 µm counts as 0) and
both within 10 µm of the dissertation (X_i 0.05 with the rounded corner also agrees, but stops
at the 400-step limit still creeping, so it is not pinned here). Fig. 13 (screw, σx = 0): almost complete ingrowth
(h_m/H ≥ 0.9) above 23 MPa, incomplete below 10 MPa.
"""

import pytest

from hipstab.local import LocalSettings, simulate
from hipstab.plugins.screw.model import ScrewModel
from hipstab.plugins.slot.model import SlotModel

T1 = LocalSettings(max_step_mm=0.002)
ZERO, TOL = 0.002, 0.010


def _sign(x):
    return 0 if abs(x) < ZERO else (1 if x > 0 else -1)


@pytest.mark.slow
@pytest.mark.parametrize("xi, wall, corner, xm, xb", [
    (0.01, "fixed", "none", -0.0249, 0.0247),
    (0.05, "fixed", "none", -0.0148, 0.0548),
    (0.05, "fixed", "sharp", -0.0080, 0.0571),
    (0.10, "fixed", "none", -0.0003, 0.1000),
])
def test_table1_row(xi, wall, corner, xm, xb):
    r = simulate(SlotModel(corner=corner), -20.0, -20.0, xi, wall, T1)
    got = (r.h_m[-1], r.h_b[-1])
    assert (_sign(got[0]), _sign(got[1])) == (_sign(xm), _sign(xb)), got
    assert abs(got[0] - xm) <= TOL and abs(got[1] - xb) <= TOL, got


@pytest.mark.slow
def test_table1_free_wall_pattern():
    # traction-free wall: bone grows in the middle and leaves the wall (published +0.0553 /
    # 0.0000); hipstab keeps 0.018 mm on the wall, so only the pattern and X_m are checked
    free = simulate(SlotModel(), -20.0, -20.0, 0.1, "free", T1)
    assert abs(free.h_m[-1] - 0.0553) <= TOL and free.h_m[-1] > free.h_b[-1] + 0.02
    roller = simulate(SlotModel(), -20.0, -20.0, 0.1, "roller", T1)
    assert roller.h_m[-1] < 0.0 < roller.h_b[-1]      # the roller gives the opposite pattern


@pytest.mark.slow
@pytest.mark.parametrize("sigma, complete", [(5.0, False), (25.0, True), (30.0, True)])
def test_fig13_thresholds(sigma, complete):
    m = ScrewModel()
    r = simulate(m, 0.0, -sigma, 0.02)
    assert (r.h_m[-1] / m.tooth_height_mm >= 0.9) == complete, r.h_m[-1]
