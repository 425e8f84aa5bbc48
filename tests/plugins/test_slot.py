"""Plugin ``slot``: conformance of every corner variant, cavity geometry, Table 1 tendencies."""

import math

import numpy as np
import pytest

from hipstab.core.local import LocalSettings, simulate
from hipstab.core.testing import check_local_model
from hipstab.plugins.slot.model import SlotModel


CAVITY_ENDS = pytest.mark.xfail(
    strict=True, reason="known defect (issue 12, slot geometry): for h below the cavity's lower "
    "end on the wall, the wall segment B→C runs down past the cavity start and the outline crosses "
    "itself; the kit's [inside] check finds it. Remove this mark with the cavity-ends fix.")


@pytest.mark.parametrize("corner", ["none", pytest.param("sharp", marks=CAVITY_ENDS),
                                    pytest.param("rounded", marks=CAVITY_ENDS)])
def test_conformance(corner):
    check_local_model(SlotModel(corner=corner))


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
