"""Helpers to declare model parameters as attrs fields with unit, doc and range."""

from __future__ import annotations

from typing import Any

import attrs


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


def param(default: Any, unit: str, doc: str, *, gt=None, ge=None, lt=None, le=None) -> Any:
    """An attrs field for a model parameter: default, unit, one-line doc, optional range.

    The range is enforced on construction and kept in ``metadata["bounds"]`` (the
    conformance kit checks a model at the corners of the ranges declared on both sides).
    """
    validators = []
    if any(b is not None for b in (gt, ge, lt, le)):
        validators.append(_range_validator(gt, ge, lt, le))
    return attrs.field(default=default, validator=validators or None,
                       metadata={"unit": unit, "doc": doc,
                                 "bounds": {"gt": gt, "ge": ge, "lt": lt, "le": le}})
