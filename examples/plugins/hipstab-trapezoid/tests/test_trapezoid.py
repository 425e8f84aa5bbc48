"""The trapezoid plugin against hipstab's contract: the kit, properties, a short remodeling run."""

import numpy as np
import pytest
from hypothesis import given, settings

from hipstab.local import LocalSettings, simulate
from hipstab.registry import get_registry
from hipstab.testing import check_local_model
from hipstab.testing.strategies import cells, ingrowth_states, st
from hipstab_trapezoid.model import TrapezoidModel


def test_registered_through_the_entry_point():
    assert get_registry().local_model("trapezoid") is TrapezoidModel


def test_conformance():
    check_local_model(TrapezoidModel())      # incl. the corners of the declared ranges


@settings(max_examples=10, deadline=None)
@given(model=cells(TrapezoidModel), data=st.data())
def test_s_max_grows_with_pressure_and_ingrowth(model, data):
    h = data.draw(ingrowth_states(model))
    f = 0.5 * model.max_coulomb_f
    assert model.s_max(h, 10.0, f) >= model.s_max(h, 5.0, f) >= 0.0
    assert model.s_max(min(h + 0.01, model.h_max), 5.0, f) >= model.s_max(h, 5.0, f)


def test_s_max_rejects_self_locking_f():
    with pytest.raises(ValueError):
        TrapezoidModel(flank_angle_deg=20.0).s_max(0.2, 5.0, 0.4)


def test_compression_grows_bone_down_the_flank():
    m = TrapezoidModel()
    r = simulate(m, 0.0, -25.0, 0.1, settings=LocalSettings(max_steps=5, max_step_mm=0.01))
    assert r.status == "step_limit" and r.h_b[-1] > 0.1
    assert np.allclose(m.slide_to_wall(r.fronts[-1][-1]), r.fronts[-1][-1])
