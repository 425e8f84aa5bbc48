"""Plugin ``bead``: conformance, Table 3 meshes and a short run."""

import numpy as np

from hipstab.local import LocalSettings, simulate
from hipstab.testing.kit import check_local_model
from hipstab.plugins.bead.model import BeadModel


def test_conformance():
    check_local_model(BeadModel())


def test_table_3_meshes():
    plans = BeadModel().mesh_plans()
    assert [(p.h_lo, p.h_hi) for p in plans] == [(0.005, 0.02), (0.02, 0.10), (0.10, 0.25)]
    nodes = [[2 * n + 1 for _, n in p.counts] for p in plans]
    assert nodes == [[9, 5, 13, 5, 13], [7, 9, 13, 5, 13], [5, 13, 13, 5, 15]]


def test_front_stays_outside_the_bead():
    m = BeadModel()
    r = simulate(m, -10.0, -20.0, 0.05, settings=LocalSettings(max_steps=5))
    for f in r.fronts:
        assert np.allclose(m.clip_to_cell(f), f, atol=1e-12)
        assert np.allclose(m.slide_to_wall(f[-1]), f[-1])


def test_s_max_locks_towards_the_equator():
    m = BeadModel()
    assert np.isinf(m.s_max(0.24, 5.0, 0.3))
    assert np.isfinite(m.s_max(0.01, 5.0, 0.3))
