"""Direct mode simulates each site once per iteration and reads shorter Δt off the trajectory."""

import numpy as np

from hipstab.database import DirectLookup
from hipstab.database.synthetic import SyntheticSettings, simulate


class Cell:
    name, version, h_min, h_max = "toy", "1", 0.02, 0.48


def test_one_simulation_per_site_while_dt_is_chosen():
    lk = DirectLookup(Cell(), "roller", SyntheticSettings(), simulate=simulate)
    h = np.array([0.1, 0.2, 0.3])
    sx, sy, m = np.zeros(3), np.array([-25.0, -5.0, -15.0]), np.zeros(3)
    for dt in (50.0, 400.0, 10.0, 200.0):       # the loop's Δt search asks repeatedly
        h_new, _ = lk.increment(h, sx, sy, m, dt, dt_max=1000.0)
        exact = [simulate(Cell(), 0.0, s, hh, settings=SyntheticSettings(), t_end=dt).h_b[-1]
                 for hh, s in zip(h, sy)]
        # linear reading between accepted steps of the trajectory (the synthetic front's
        # steps are its own; the error is bounded by one step's movement)
        assert np.allclose(h_new, exact, atol=5e-3)
    assert lk.simulations[0] == 3
    # the next iteration's sites are new inputs: simulated again, the old ones forgotten
    lk.increment(h + 0.01, sx, sy, m, 50.0, dt_max=1000.0)
    assert lk.simulations[0] == 6


def test_a_longer_dt_than_simulated_runs_again():
    lk = DirectLookup(Cell(), "roller", SyntheticSettings(), simulate=simulate)
    h, z = np.array([0.1]), np.zeros(1)
    a, _ = lk.increment(h, z, np.array([-25.0]), z, 10.0)       # dt_max defaults to dt
    b, _ = lk.increment(h, z, np.array([-25.0]), z, 500.0)
    assert lk.simulations[0] == 2 and b[0] > a[0]
