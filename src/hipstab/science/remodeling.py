"""The surface remodeling law (docs/spec.md §2): rate law with lazy zone, micromotion factor.

All functions are vectorised over numpy arrays. Stimulus S is dimensionless (strain),
velocities are in mm per unit remodeling time, micromotion in mm.

>>> p = RemodelingLaw()
>>> float(rate(0.002, p))
0.00068
"""

from __future__ import annotations

import attrs
import numpy as np
from attrs import validators as v


def _positive(instance, attribute, value):
    if not value > 0:
        raise ValueError(f"{attribute.name} must be > 0, got {value}")


@attrs.frozen
class RemodelingLaw:
    """Parameters of eq. 5 and eq. 6 (defaults of the dissertation)."""

    s0_minus: float = attrs.field(
        default=0.00044, validator=v.ge(0.0),
        metadata={"unit": "1", "doc": "lower lazy-zone threshold S0-"})
    s0_plus: float = attrs.field(
        default=0.00132, metadata={"unit": "1", "doc": "upper lazy-zone threshold S0+"})
    rate_K: float = attrs.field(
        default=1.0, validator=_positive,
        metadata={"unit": "mm/time", "doc": "rate constant K"})
    stimulus_factor: float = attrs.field(
        default=1.0, validator=_positive,
        metadata={"unit": "1", "doc": "loading-shape/frequency factor lambda (eq. 4)"})
    micromotion_critical_mm: float = attrs.field(
        default=0.1, validator=_positive,
        metadata={"unit": "mm", "doc": "critical micromotion Mc (eq. 6)"})

    @s0_plus.validator
    def _check_plus(self, attribute, value):
        if not value >= self.s0_minus:
            raise ValueError(f"s0_plus ({value}) must be >= s0_minus ({self.s0_minus})")


def rate(stimulus, law: RemodelingLaw = RemodelingLaw()):
    """Surface velocity U along the bone's outward normal (eq. 5), mm per unit time.

    Negative (resorption) below S0-, zero on the lazy zone [S0-, S0+], positive above S0+.
    """
    s = np.asarray(stimulus, dtype=float)
    below = np.minimum(s - law.s0_minus, 0.0)
    above = np.maximum(s - law.s0_plus, 0.0)
    return law.rate_K * (below + above)


def micromotion_factor(micromotion_mm, critical_mm: float = 0.1):
    """Deposition factor max(0, 1 - M/Mc) of eq. 6 (1 at M = 0, 0 for M >= Mc)."""
    m = np.abs(np.asarray(micromotion_mm, dtype=float))
    return np.clip(1.0 - m / critical_mm, 0.0, 1.0)


def effective_rate(u, micromotion_mm, critical_mm: float = 0.1):
    """U_eff of eq. 6: deposition (U > 0) scaled by the micromotion factor, resorption kept."""
    u = np.asarray(u, dtype=float)
    return np.where(u > 0.0, u * micromotion_factor(micromotion_mm, critical_mm), u)
