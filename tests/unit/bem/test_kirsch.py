"""Square plate with a small circular hole under uniaxial tension (quarter model)."""

import numpy as np

from hipstab.engines.bem import solve
from hipstab.engines.bem.benchmarks import E, NU, heywood_gross_scf, kirsch_quarter


def test_stress_concentration_is_three_within_finite_width_correction():
    W, a = 20.0, 1.0
    sol = solve(kirsch_quarter(W=W, a=a, n_arc=16, n_near=10, n_far=8), E, NU)
    hole = sol.segment_slices[-1]
    top = sol.boundary_stress[hole][0]  # (0, a): σxx is the peak
    side = sol.boundary_stress[hole][-1]  # (a, 0): σyy = −σ for the infinite plate
    assert np.allclose(sol.nodes[hole][0], (0.0, a))
    kt = top[0]
    bound = heywood_gross_scf(2 * a / (2 * W))  # 3.008 for d/W = 0.05
    assert 3.0 <= kt <= bound * 1.01, kt
    assert abs(side[1] + 1.0) < 0.03, side


def test_hoop_stress_around_hole_follows_kirsch():
    sol = solve(kirsch_quarter(W=20.0, n_arc=16, n_near=10, n_far=8), E, NU)
    hole = sol.segment_slices[-1]
    p = sol.nodes[hole]
    th = np.arctan2(p[:, 1], p[:, 0])
    t = sol.tangents[hole]
    s = sol.boundary_stress[hole]
    hoop = s[:, 0] * t[:, 0] ** 2 + s[:, 1] * t[:, 1] ** 2 + 2 * s[:, 2] * t[:, 0] * t[:, 1]
    kirsch = 1.0 - 2.0 * np.cos(2 * th)
    assert np.abs(hoop - kirsch).max() < 0.03
