"""Gruen-zone areas by clipping (the metric of remeshed runs) and padded history rows."""

import numpy as np
import pytest

from hipstab.engines.fem.mesh import block
from hipstab.feedback.metrics import gruen_zone_areas


def test_zone_areas_of_a_block_are_its_clipped_pieces():
    # bone x in [-5, 5], y in [0, 90]; stem tip at 30, top 90: thirds of 20 mm
    nodes, el = block(np.linspace(-5, 5, 3), np.linspace(0, 90, 7))  # rows of 15 mm: not on zone lines
    z = gruen_zone_areas(nodes, el, 30.0, 90.0, axisym=False)
    assert z[4] == pytest.approx(10 * 30)
    for k in (1, 2, 3, 5, 6, 7):
        assert z[k] == pytest.approx(5 * 20)
    assert sum(z.values()) == pytest.approx(10 * 90)


def test_zone_areas_axisymmetric_count_every_element_as_lateral():
    nodes, el = block(np.linspace(10, 15, 2), np.linspace(0, 90, 4))
    z = gruen_zone_areas(nodes, el, 30.0, 90.0, axisym=True)
    assert [z[k] for k in (1, 2, 3, 4)] == pytest.approx([100.0, 100.0, 100.0, 150.0])
    assert z[5] == z[6] == z[7] == 0.0


def test_remesh_plan_triggers():
    from hipstab.feedback.iteration import RETRY_MARGIN, RemeshPlan

    plan = RemeshPlan(below=0.3, every=0, size_mm=4.0, max_nodes=10)
    assert plan.due(5, 0.25) and not plan.due(5, 0.35)
    # tried again only once the mesh is worse than the last attempt gave
    assert not plan.due(5, 0.25, last_attempt=0.25 + RETRY_MARGIN / 2)
    assert plan.due(5, 0.25, last_attempt=0.25 + 2 * RETRY_MARGIN)
    every = RemeshPlan(below=0.3, every=4, size_mm=4.0, max_nodes=10)
    assert every.due(8, 0.9) and not every.due(9, 0.9)
    assert plan.accept(0.25, 0.26) and plan.accept(0.5, 0.31) and not plan.accept(0.28, 0.27)
