"""The groove plugin (``tests/plugins/hipstab_groove``, written from docs/plugins.md alone) passes
the kit, and each breakage issue 34 found by writing it is reported in one clear message
naming the member, what it returned and what was expected."""

from __future__ import annotations

import doctest
import sys
from pathlib import Path

import attrs
import numpy as np
import pytest

from hipstab.config.case import loads
from hipstab.config.resolve import resolve
from hipstab.plugin import LocalModelBase, param
from hipstab.registry import BUILTIN_PLUGINS, Registry, create_plugin_manager
from hipstab.support.errors import InputError
from hipstab.testing import check_local_model

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import hipstab_groove.model as groove_module  # noqa: E402
from hipstab_groove.model import GrooveModel  # noqa: E402

QUICK = dict(n_h=2, solve_once=False, corners=False)


def _kit_says(model, **options) -> str:
    with pytest.raises(AssertionError) as err:
        check_local_model(model, **{**QUICK, **options})
    return str(err.value)


def test_the_groove_passes_the_kit():
    check_local_model(GrooveModel(), n_h=3, corners=False)
    assert doctest.testmod(groove_module).failed == 0


@pytest.fixture
def registry():
    pm = create_plugin_manager(builtins=BUILTIN_PLUGINS + ("hipstab_groove",), entry_points=False)
    return Registry.from_plugin_manager(pm)


CASE = """
[global]
model = "global_axisym"
mesh = "coarse"
[[interface.segments]]
model = "groove"
initial_ingrowth_mm = 0.1
params = {{ depth_mm = {depth} }}
"""


# 1. a parameter declared without a range: the kit and the registry refuse it, and a value
#    out of the declared range is one line naming file and key (it was accepted at −0.2 and 0,
#    and 0 ended in a 29-line traceback "Line: p0 and p1 coincide")

@attrs.frozen
class Unranged(GrooveModel):
    depth_mm: float = param(0.2, "mm", "groove depth D")


def test_1_a_parameter_without_a_range_is_reported():
    assert _kit_says(Unranged()) == ("groove: [params] parameter(s) depth_mm = 0.2 declare no range: give "
                                     "param(..., gt=/ge=/lt=/le=) or param(..., unbounded=True)")


@pytest.mark.parametrize("depth", ["0.0", "-0.2"])
def test_1_a_value_outside_the_range_is_one_line(registry, depth):
    with pytest.raises(InputError) as err:
        resolve(loads(CASE.format(depth=depth), "c.toml"), "c.toml", registry=registry)
    assert str(err.value) == (f"c.toml: interface.segments[0].params.depth_mm: depth_mm must be >= 0.05 "
                              f"and <= 1.0 (mm), got {float(depth)}")


def test_1_unbounded_must_be_said():
    @attrs.frozen
    class Said(GrooveModel):
        depth_mm: float = param(0.2, "mm", "groove depth D", unbounded=True)

    check_local_model(Said(), **QUICK)                                # declared: no complaint
    assert _kit_says(Said(depth_mm=0.0)) == "groove: [range] needs 0 < h_min < h_max, got 0.0, 0.0"
    with pytest.raises(TypeError, match="unbounded=True contradicts the declared range ge=0.05"):
        param(0.2, "mm", "groove depth D", ge=0.05, unbounded=True)


# 2. s_max returning shape (1, n) passed the kit

@attrs.frozen
class RowSMax(GrooveModel):
    def s_max(self, h, pressure, f):
        return np.atleast_2d(GrooveModel.s_max(self, h, pressure, f))


def test_2_s_max_of_the_wrong_shape_is_reported():
    assert _kit_says(RowSMax()) == ("groove: [s-max] s_max(h=0.008, pressure of shape (4,), f=0.3) returned "
                                    "an array of shape (1, 4) (float64), expected shape (4,)")


# 3. slide_to_wall returning (1, 2) passed the kit

@attrs.frozen
class RowWall(GrooveModel):
    def slide_to_wall(self, point):
        return GrooveModel.slide_to_wall(self, point)[None, :]


def test_3_slide_to_wall_of_the_wrong_shape_is_reported():
    assert _kit_says(RowWall()) == ("groove: [front-ends] slide_to_wall(B) returned an array of shape (1, 2) "
                                    "(float64), expected shape (2,)")


# 4. s_max returning a float crashed inside the kit with a raw TypeError

@attrs.frozen
class FloatSMax(GrooveModel):
    def s_max(self, h, pressure, f):
        return float(np.max(GrooveModel.s_max(self, h, pressure, f)))


def test_4_s_max_returning_a_float_is_reported():
    message = _kit_says(FloatSMax())
    assert message.startswith("groove: [s-max] s_max(h=0.008, pressure of shape (4,), f=0.3) returned a float (")
    assert message.endswith("), expected shape (4,)")


def test_4_a_member_returning_nothing_is_named():
    @attrs.frozen
    class NoDepth(GrooveModel):
        def depth_at_wall(self, point):
            -float(point[1])                         # the return forgotten

    assert _kit_says(NoDepth()) == ("groove: [front-ends] depth_at_wall(B) returned None, expected a number "
                                    "(shape ())")


# 5. a closed chain of the wrong orientation was reported as "not a closed chain"

def _reversed(curve):
    return type(curve)(curve.p1, curve.p0)          # the groove's outline has straight segments only


@attrs.frozen
class Clockwise(GrooveModel):
    """The outline traversed backwards: B→A first, then A→E→D→F→C→B (closed, clockwise)."""

    def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
        cell = GrooveModel.outline(self, front, wall, sigma_x, sigma_y)
        n = len(front) // 2
        back = tuple(attrs.evolve(c, curve=_reversed(c.curve)) for c in cell[::-1])
        return back[-n:] + back[:-n]


@attrs.frozen
class Open(GrooveModel):
    def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
        cell = GrooveModel.outline(self, front, wall, sigma_x, sigma_y)
        top = cell[-2]
        return cell[:-2] + (attrs.evolve(top, curve=type(top.curve)(top.curve.p0, (0.0, 0.4))), cell[-1])


def test_5_orientation_and_closure_are_told_apart():
    clockwise, gap = _kit_says(Clockwise()), _kit_says(Open())
    assert clockwise.startswith("groove: [outline] a closed chain, but clockwise (signed area -")
    assert clockwise.endswith("list the segments counter-clockwise, the bone on their left, starting "
                              "with the front A→B")
    assert "not a closed chain" not in clockwise
    assert gap == ("groove: [outline] not a closed chain at h=0.008 mm, wall=roller: segment DE ends at "
                   "[0.0, 0.4], the next, EA, starts at [0.0, 0.5] (gap 0.1 mm)")


# 6. LocalModelBase was said to supply wall_point: without it, a raw AttributeError

def test_6_a_base_class_model_without_wall_point_is_refused_when_defined():
    with pytest.raises(TypeError) as err:
        @attrs.frozen
        class NoWall(LocalModelBase):
            name = "nowall"
            version = "0"

    assert str(err.value) == ("NoWall: LocalModelBase's initial_front draws the front from A = (0, -h) to "
                              "wall_point(h); define wall_point(h) -> (2,) (the wall point at depth h, mm) "
                              "or an own initial_front")
