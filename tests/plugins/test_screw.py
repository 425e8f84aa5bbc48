"""Plugin ``screw``: conformance, Table 2 meshes, geometry and a short remodeling run."""

import numpy as np
import pytest

from hipstab.local import LocalSettings, simulate
from hipstab.testing.kit import check_local_model
from hipstab.plugins.screw.model import ScrewModel


def test_conformance():
    check_local_model(ScrewModel())
    check_local_model(ScrewModel(block_height_mm=2.0), n_h=3, solve_once=False)


def test_table_2_meshes():
    plans = ScrewModel().mesh_plans()
    assert [(p.h_lo, p.h_hi) for p in plans] == [(0.02, 0.15), (0.15, 0.35), (0.35, 0.48)]
    nodes = [[2 * n + 1 for _, n in p.counts] for p in plans]
    assert nodes == [[9, 5, 13, 5, 13], [7, 13, 13, 5, 17], [3, 17, 13, 5, 19]]
    assert [2 * p.n_elements for p in plans] == [40, 50, 52]


def test_outline_conditions():
    m = ScrewModel()
    cell = m.outline(m.initial_front(0.1, 9), "fixed", -1.0, -2.0)
    names = [c.name for c in cell]
    assert names == ["AB"] * 4 + ["BC", "CD", "DE", "EA"]
    assert type(cell[4].bc).__name__ == "Fixed"
    assert type(m.outline(m.initial_front(0.1, 9), "roller", 0, 0)[4].bc).__name__ == "Roller"


def test_growth_run_moves_b_down_the_flank():
    m = ScrewModel()
    r = simulate(m, 0.0, -20.0, 0.1, settings=LocalSettings(max_steps=4, max_step_mm=0.01))
    assert r.status == "step_limit" and r.h_b[-1] > 0.1
    b = r.fronts[-1][-1]
    assert np.allclose(m.slide_to_wall(b), b)


def test_s_max_rejects_self_locking_f():
    with pytest.raises(ValueError):
        ScrewModel().s_max(0.2, 5.0, 0.6)


def test_range_and_plans_follow_the_tooth_height():
    """The issue's case: H = 0.3 mm gave h_max 0.48 (> H) and a meaningless run."""
    from hipstab.cli.cmd_local import run_local
    from hipstab.support.errors import InputError

    m = ScrewModel(tooth_height_mm=0.3)
    assert (m.h_min, m.h_max) == pytest.approx((0.012, 0.288))
    assert m.mesh_plans()[-1].h_hi == pytest.approx(0.288)
    check_local_model(m, n_h=3)
    with pytest.raises(InputError, match=r"--h0: 0.4 mm is outside \[0.012, 0.288\]"):
        run_local("screw", 0.0, -10.0, 0.4, "/nonexistent", params={"tooth_height_mm": 0.3})
