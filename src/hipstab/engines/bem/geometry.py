"""Boundary curves (straight lines and circular arcs) and their exact parametrisation.

Each curve is parametrised by ``s`` in [0, 1] in its direction of travel; an element of a
curve covers a sub-range of ``s`` and is mapped exactly (arcs by angle), so element
geometry has no interpolation error.  Lengths are in mm, angles in radians.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

__all__ = ["Line", "Arc"]


def _point(value) -> tuple[float, float]:
    x, y = value
    return (float(x), float(y))


def _finite(instance, attribute, value):
    if not math.isfinite(value):
        raise ValueError(f"{attribute.name} must be finite, got {value!r}")


@attrs.frozen
class Line:
    """Straight line from ``p0`` to ``p1`` (mm)."""

    p0: tuple[float, float] = attrs.field(converter=_point, metadata={"unit": "mm"})
    p1: tuple[float, float] = attrs.field(converter=_point, metadata={"unit": "mm"})

    def __attrs_post_init__(self):
        if math.dist(self.p0, self.p1) == 0.0:
            raise ValueError("Line: p0 and p1 coincide")

    @property
    def start(self) -> np.ndarray:
        return np.array(self.p0)

    @property
    def end(self) -> np.ndarray:
        return np.array(self.p1)

    @property
    def length(self) -> float:
        return math.dist(self.p0, self.p1)

    def point(self, s) -> np.ndarray:
        """Points at parameters ``s`` in [0, 1], shape ``s.shape + (2,)``."""
        s = np.asarray(s, float)[..., None]
        return self.start + s * (self.end - self.start)

    def area_term(self) -> float:
        """Contribution ``½∮(x dy − y dx)`` of this curve to the enclosed signed area (mm²)."""
        (x0, y0), (x1, y1) = self.p0, self.p1
        return 0.5 * (x0 * y1 - x1 * y0)

    def element_params(self, n: int) -> list[tuple[float, ...]]:
        """Per-element parameters ``(base x, base y, lin x, lin y, radius, θ0, Δθ)`` of the
        unified map (see :func:`element_map`), one tuple per element."""
        (x0, y0), (x1, y1) = self.p0, self.p1
        dx, dy = (x1 - x0) / n, (y1 - y0) / n
        return [(x0 + k * dx, y0 + k * dy, dx, dy, 0.0, 0.0, 0.0) for k in range(n)]


@attrs.frozen
class Arc:
    """Circular arc about ``center`` (mm) of ``radius`` (mm) from angle ``theta0`` to ``theta1``.

    Angles are in radians; travel goes from ``theta0`` to ``theta1``, so ``theta1 < theta0``
    means clockwise travel.  ``|theta1 − theta0|`` must not exceed 2π.
    """

    center: tuple[float, float] = attrs.field(converter=_point, metadata={"unit": "mm"})
    radius: float = attrs.field(converter=float, metadata={"unit": "mm"})
    theta0: float = attrs.field(converter=float, validator=_finite, metadata={"unit": "rad"})
    theta1: float = attrs.field(converter=float, validator=_finite, metadata={"unit": "rad"})

    @radius.validator
    def _check_radius(self, attribute, value):
        if not (value > 0.0 and math.isfinite(value)):
            raise ValueError(f"Arc: radius must be positive, got {value!r}")

    def __attrs_post_init__(self):
        sweep = abs(self.theta1 - self.theta0)
        if sweep == 0.0 or sweep > 2.0 * math.pi + 1e-12:
            raise ValueError(f"Arc: sweep |theta1 - theta0| must be in (0, 2π], got {sweep!r}")

    @property
    def start(self) -> np.ndarray:
        return self.point(0.0)

    @property
    def end(self) -> np.ndarray:
        return self.point(1.0)

    @property
    def length(self) -> float:
        return self.radius * abs(self.theta1 - self.theta0)

    def point(self, s) -> np.ndarray:
        """Points at parameters ``s`` in [0, 1], shape ``s.shape + (2,)``."""
        th = self.theta0 + np.asarray(s, float) * (self.theta1 - self.theta0)
        return np.array(self.center) + self.radius * np.stack([np.cos(th), np.sin(th)], -1)

    def area_term(self) -> float:
        """Contribution ``½∮(x dy − y dx)`` of this curve to the enclosed signed area (mm²)."""
        (cx, cy), r = self.center, self.radius
        t0, t1 = self.theta0, self.theta1
        return 0.5 * (
            r * r * (t1 - t0)
            + r * cx * (math.sin(t1) - math.sin(t0))
            - r * cy * (math.cos(t1) - math.cos(t0))
        )

    def element_params(self, n: int) -> list[tuple[float, ...]]:
        """Per-element parameters ``(base x, base y, lin x, lin y, radius, θ0, Δθ)`` of the
        unified map (see :func:`element_map`), one tuple per element."""
        (cx, cy), r, t0 = self.center, self.radius, self.theta0
        d = (self.theta1 - t0) / n
        return [(cx, cy, 0.0, 0.0, r, t0 + k * d, d) for k in range(n)]


def element_map(base, lin, radius, theta0, dtheta, xi):
    """Exact element map for lines and arcs at once.

    ``x(ξ) = base + radius·(cos θ, sin θ) + s·lin`` with ``s = (ξ+1)/2`` and
    ``θ = theta0 + s·dtheta``: lines have ``radius = 0``, arcs ``lin = 0``.  All arguments are
    arrays broadcast against ``xi``; returns ``(x, dx/dξ)`` with a trailing axis of 2.
    """
    s = 0.5 * (xi + 1.0)
    th = theta0 + s * dtheta
    c, sn = np.cos(th), np.sin(th)
    rc = np.asarray(radius)[..., None] * np.stack([c, sn], -1)
    x = base + rc + s[..., None] * lin
    dx = 0.5 * ((radius * dtheta)[..., None] * np.stack([-sn, c], -1) + lin)
    return x, dx
