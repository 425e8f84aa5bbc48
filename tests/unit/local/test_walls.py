"""Wall conditions roller | fixed | free for every bundled local plugin (issue 12)."""

import pytest

from hipstab.engines.bem import Fixed, Free, Roller
from hipstab.local import WALLS, LocalSettings, simulate, wall_condition
from hipstab.plugins.bead.model import BeadModel
from hipstab.plugins.screw.model import ScrewModel
from hipstab.plugins.slot.model import SlotModel


@pytest.mark.parametrize("model", [ScrewModel(), BeadModel(), SlotModel()], ids=lambda m: m.name)
@pytest.mark.parametrize("wall, bc", [("roller", Roller), ("fixed", Fixed), ("free", Free)])
def test_outline_wall_carries_the_condition(model, wall, bc):
    h = 0.5 * (model.h_min + model.h_max)
    cell = model.outline(model.initial_front(h, 9), wall, -10.0, -10.0)
    assert isinstance(next(c for c in cell if c.role == "wall").bc, bc)


def test_free_wall_runs_on_the_slot_and_is_refused_where_unsupported():
    r = simulate(SlotModel(), -20.0, -20.0, 0.1, "free", LocalSettings(max_steps=2))
    assert r.steps == 2
    assert WALLS == ("roller", "fixed", "free")
    with pytest.raises(ValueError, match="screw takes wall roller | fixed"):
        simulate(ScrewModel(), 0.0, -20.0, 0.2, "free")
    with pytest.raises(ValueError, match="roller, fixed, free"):
        wall_condition("glued")
