"""Hypothesis strategies for property tests of plugins and cases.

>>> from hypothesis import given, settings
>>> from hipstab.registry import get_registry
>>> Screw = get_registry().local_model("screw")
>>> @settings(max_examples=5)
... @given(model=cells(Screw), data=st.data())
... def test_h_range(model, data):
...     h = data.draw(ingrowth_states(model))
...     assert model.h_min <= h <= model.h_max
>>> test_h_range()
"""

from __future__ import annotations

from typing import Any

from hypothesis import assume
from hypothesis import strategies as st

from hipstab.config.case import structure
from hipstab.protocols import local_member
from hipstab.registry import get_registry
from hipstab.testing.kit import declared_corners

__all__ = ["loads", "ingrowth_states", "cells", "cases", "st"]


def loads(max_MPa: float = 30.0) -> st.SearchStrategy[tuple[float, float]]:
    """(σx, σy) stress amplitudes in MPa, each in [−max_MPa, max_MPa] (compression < 0)."""
    s = st.floats(-max_MPa, max_MPa, allow_nan=False, allow_infinity=False)
    return st.tuples(s, s)


def ingrowth_states(model) -> st.SearchStrategy[float]:
    """Ingrowths h (mm) in [model.h_min, model.h_max]."""
    return st.floats(float(model.h_min), float(model.h_max), allow_nan=False)


def parameters(cls, names=None) -> st.SearchStrategy[dict[str, float]]:
    """Parameter tables for ``cls``: every parameter declared with both bounds (or those in
    ``names``) drawn from its range; the others keep their defaults."""
    ranges = declared_corners(cls)
    if names is not None:
        ranges = {k: v for k, v in ranges.items() if k in names}
    return st.fixed_dictionaries({k: st.floats(lo, hi, allow_nan=False) for k, (lo, hi) in ranges.items()})


def _build(cls, kw):
    try:
        return cls(**kw)
    except (TypeError, ValueError):
        assume(False)       # a combination the class's own validators refuse


def cells(cls, names=None) -> st.SearchStrategy[Any]:
    """Instances of the model class ``cls`` over its declared parameter ranges."""
    return parameters(cls, names).map(lambda kw: _build(cls, kw))


@st.composite
def cases(draw, local_models: tuple[str, ...] = ("screw", "bead"), global_model: str = "global_axisym",
          max_segments: int = 3, params: bool = True):
    """Valid :class:`hipstab.config.case.Case` objects: the interface split into up to
    ``max_segments`` segments (side "both"), each a model of ``local_models`` or "smooth",
    with ``params`` drawn from the model's ranges, an initial ingrowth in its range and a
    Coulomb f its S_max accepts; every drawn case passes ``hipstab.config.resolve.resolve``."""
    reg = get_registry()
    n = draw(st.integers(1, max_segments))
    cuts = sorted(draw(st.lists(st.integers(1, 99), min_size=n - 1, max_size=n - 1, unique=True)))
    bounds = [0.0] + [c / 100 for c in cuts] + [1.0]
    segments = []
    for a, b in zip(bounds, bounds[1:]):
        name = draw(st.sampled_from(tuple(local_models) + ("smooth",)))
        seg: dict[str, Any] = {"from": a, "to": b, "model": name}
        if name != "smooth":
            cls = reg.local_model(name)
            kw = draw(parameters(cls)) if params else {}
            model = _build(cls, kw)
            if kw:
                seg["params"] = {k: getattr(model, k) for k in kw}
            seg["initial_ingrowth_mm"] = draw(ingrowth_states(model))
            f_max = float(local_member(model, "max_coulomb_f"))
            seg["coulomb_f"] = draw(st.floats(0.0, min(0.6, 0.9 * f_max), allow_nan=False))
        segments.append(seg)
    data = {"global": {"model": global_model, "mesh": "coarse"},
            "interface": {"segments": segments,
                          "interference_mm": draw(st.floats(0.0, 0.05, allow_nan=False))}}
    return structure(data, "<hypothesis>")
