"""Plugin ``slot``: conformance of every corner variant, cavity geometry, Table 1 tendencies."""

import math

import numpy as np
import pytest

from hipstab.local import LocalSettings, simulate
from hipstab.testing.kit import check_local_model
from hipstab.plugins.slot.model import END_MARGIN, SlotModel


@pytest.mark.parametrize("corner", ["none", "sharp", "rounded"])
def test_conformance(corner):
    check_local_model(SlotModel(corner=corner))


def test_a_corner_variant_starts_its_range_below_the_cavity():
    """Issue 12: for h above the cavity's lower end on the wall the wall segment B→C ran
    down past the cavity and the outline crossed itself (the kit's [inside] check failed).
    A corner variant's range starts at the cavity's depth + END_MARGIN × its radius."""
    sharp, rounded = SlotModel(corner="sharp"), SlotModel(corner="rounded")
    assert SlotModel().h_min == 0.005 and SlotModel().cavity_floor == 0.0
    assert sharp.h_min == pytest.approx(0.02 * (1 + END_MARGIN))
    assert rounded.h_min == pytest.approx(0.005 + math.sqrt(0.02**2 - 0.005**2) + END_MARGIN * 0.02)
    assert SlotModel(corner="sharp", h_min=0.03).h_min == 0.03
    with pytest.raises(ValueError, match="corner cavity's lower end"):
        SlotModel(corner="sharp", h_min=0.01)


def test_mesh_plan_26_elements_like_the_dissertation():
    assert SlotModel().mesh_plans()[0].n_elements == 26
    assert SlotModel(corner="sharp").mesh_plans()[0].n_elements == 30


def test_sharp_cavity_is_three_quarter_circle_about_the_corner():
    arc = SlotModel(corner="sharp").cavity_arc()
    assert arc.center == (0.1, 0.0) and math.isclose(arc.length, 1.5 * math.pi * 0.02)
    rounded = SlotModel(corner="rounded").cavity_arc()
    assert np.isclose(rounded.start[0], 0.1) and np.isclose(rounded.end[1], 0.0)


def test_fixed_wall_keeps_bone_on_the_wall_and_resorbs_the_middle():
    r = simulate(SlotModel(), -20.0, -20.0, 0.01, "fixed", LocalSettings(max_step_mm=0.004))
    assert r.status == "equilibrium"
    assert r.h_b[-1] > r.h_m[-1] and r.h_m[-1] < 0.0
