"""``param``: a declared range is enforced with a one-line message, ``unbounded=True`` is an
explicit choice, and ``undeclared_ranges`` finds a numeric parameter with neither; the kit names
the shape a member returned (property tests)."""

import attrs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.config.params import param, undeclared_ranges
from hipstab.registry import get_registry
from hipstab.testing import kit

finite = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(lo=finite, width=st.floats(1e-3, 1e3), value=st.floats(-3e3, 3e3, allow_nan=False),
       closed=st.booleans())
def test_a_declared_range_is_enforced(lo, width, value, closed):
    hi = lo + width
    bounds = {"ge": lo, "le": hi} if closed else {"gt": lo, "lt": hi}
    Model = attrs.make_class("Model", {"x": param(0.5 * (lo + hi), "mm", "x", **bounds)}, frozen=True)
    inside = lo <= value <= hi if closed else lo < value < hi
    if inside:
        assert Model(x=value).x == value
    else:
        with pytest.raises(ValueError) as err:
            Model(x=value)
        ops = (">=", "<=") if closed else (">", "<")
        assert str(err.value) == f"x must be {ops[0]} {lo} and {ops[1]} {hi} (mm), got {value!r}"
    assert undeclared_ranges(Model) == []


def test_undeclared_ranges_finds_numeric_parameters_only():
    Model = attrs.make_class("Model", {
        "a": param(1.0, "mm", "ranged", gt=0),
        "b": param(1.0, "mm", "said so", unbounded=True),
        "c": param(1.0, "mm", "neither"),
        "d": attrs.field(default=2, metadata={"doc": "a plain attrs field"}),
        "e": attrs.field(default="A", validator=attrs.validators.in_("AB")),
        "f": attrs.field(default=True)}, frozen=True)
    assert undeclared_ranges(Model) == ["c", "d"]


def test_every_builtin_parameter_declares_its_range():
    reg = get_registry()
    assert {n: undeclared_ranges(c) for n, c in {**reg.local_models, **reg.global_models}.items()
            if undeclared_ranges(c)} == {}


@settings(max_examples=25, deadline=None)
@given(shape=st.lists(st.integers(1, 4), max_size=3).map(tuple).filter(lambda s: s != (4,)))
def test_the_kit_names_the_shape_s_max_returned(shape):
    Screw = get_registry().local_model("screw")
    wrong = attrs.make_class("Wrong", {}, bases=(Screw,), frozen=True)
    wrong.s_max = lambda self, h, pressure, f: np.ones(shape)
    model = wrong()
    with pytest.raises(AssertionError) as err:
        kit._check_s_max(model, np.linspace(model.h_min, model.h_max, 3))
    found = f"an array of shape {shape} (float64)"
    assert str(err.value) == (f"screw: [s-max] s_max(h={model.h_min:.4g}, pressure of shape (4,), "
                              f"f={min(0.3, 0.5 * model.max_coulomb_f):.3g}) returned {found}, expected "
                              "shape (4,)")
