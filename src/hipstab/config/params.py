"""Helpers to declare model parameters as attrs fields with unit, doc and range.

Every numeric parameter of a plugin model declares its range (``gt``/``ge``/``lt``/``le``) or
says explicitly that it has none (``unbounded=True``); :func:`undeclared_ranges` lists the
ones that do neither, which the registry refuses and the conformance kit reports.

>>> import attrs
>>> @attrs.frozen
... class Groove:
...     depth_mm: float = param(0.1, "mm", "groove depth", gt=0, le=1.0)
...     width_mm: float = param(0.2, "mm", "groove width")
>>> undeclared_ranges(Groove)
['width_mm']
>>> Groove(depth_mm=0)
Traceback (most recent call last):
...
ValueError: depth_mm must be > 0 and <= 1.0 (mm), got 0
"""

from __future__ import annotations

import numbers
from typing import Any

import attrs

BOUNDS = ("gt", "ge", "lt", "le")


def _range_validator(gt=None, ge=None, lt=None, le=None):
    def check(instance, attribute, value):
        bad = ((gt is not None and not value > gt) or (ge is not None and not value >= ge)
               or (lt is not None and not value < lt) or (le is not None and not value <= le))
        if bad:
            bounds = " and ".join(f"{op} {b}" for op, b in ((">", gt), (">=", ge), ("<", lt), ("<=", le))
                                  if b is not None)
            raise ValueError(f"{attribute.name} must be {bounds} ({attribute.metadata.get('unit', '')}), "
                             f"got {value!r}")
    return check


def param(default: Any, unit: str, doc: str, *, gt=None, ge=None, lt=None, le=None,
          unbounded: bool = False, converter=None) -> Any:
    """An attrs field for a model parameter: default, unit, one-line doc and its range.

    The range (any of ``gt``, ``ge``, ``lt``, ``le``) is enforced on construction and kept
    in ``metadata["bounds"]``; a parameter that takes every value says so with
    ``unbounded=True`` (``metadata["unbounded"]``). A numeric parameter with neither is
    refused when its plugin registers (:func:`undeclared_ranges`). The conformance kit
    checks a model at the corners of the parameters declared with both bounds. ``converter``
    is attrs' (e.g. ``float``, so that ``Model(length=80)`` stores 80.0).
    """
    bounds = {"gt": gt, "ge": ge, "lt": lt, "le": le}
    declared = any(b is not None for b in bounds.values())
    if unbounded and declared:
        raise TypeError(f"param({default!r}, {unit!r}, {doc!r}): unbounded=True contradicts the "
                        f"declared range {', '.join(f'{k}={v}' for k, v in bounds.items() if v is not None)}")
    validators = [_range_validator(gt, ge, lt, le)] if declared else None
    return attrs.field(default=default, validator=validators, converter=converter,
                       metadata={"unit": unit, "doc": doc, "bounds": bounds, "unbounded": bool(unbounded)})


def has_declared_range(field: attrs.Attribute) -> bool:
    """Whether ``field`` declares a range (a bound in ``metadata["bounds"]``) or ``unbounded``."""
    bounds = field.metadata.get("bounds") or {}
    return bool(field.metadata.get("unbounded")) or any(bounds.get(k) is not None for k in BOUNDS)


def _numeric(field: attrs.Attribute) -> bool:
    """A numeric parameter: annotated int or float, or with a number (not a bool) as default."""
    if field.type in (int, float, "int", "float"):
        return True
    d = field.default
    return isinstance(d, numbers.Real) and not isinstance(d, bool)


def undeclared_ranges(cls: type) -> list[str]:
    """Names of the numeric init parameters of the attrs class ``cls`` that declare neither a
    range nor ``unbounded=True`` (in field order)."""
    return [f.name for f in attrs.fields(cls) if f.init and _numeric(f) and not has_declared_range(f)]
