"""The exported strategies draw what they promise: valid cells, states and resolvable cases."""

from hypothesis import HealthCheck, given, settings

from hipstab.config.case import structure, unstructure
from hipstab.config.resolve import resolve
from hipstab.testing.kit import check_local_model
from hipstab.plugins.bead.model import BeadModel
from hipstab.plugins.screw.model import ScrewModel
from hipstab.testing.strategies import cases, cells, ingrowth_states, loads, st

SLOW = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SLOW
@given(model=st.one_of(cells(ScrewModel), cells(BeadModel)))
def test_every_drawn_cell_conforms(model):
    check_local_model(model, n_h=2, solve_once=False, corners=False)


@settings(max_examples=30, deadline=None)
@given(model=cells(ScrewModel), data=st.data())
def test_states_and_loads_in_range(model, data):
    h = data.draw(ingrowth_states(model))
    sx, sy = data.draw(loads(20.0))
    assert model.h_min <= h <= model.h_max and abs(sx) <= 20 and abs(sy) <= 20


@SLOW
@given(case=cases())
def test_drawn_cases_resolve_and_round_trip(case):
    resolved = resolve(case, "<hypothesis>")
    assert len(resolved.segments) == len(case.interface.segments)
    assert structure(unstructure(case)) == case
