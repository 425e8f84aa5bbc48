"""Segments and the closed, counter-clockwise boundary chain they form."""

from __future__ import annotations

import math

import attrs

from .conditions import Displacement, Fixed, Free, NormalStress, Roller, Traction
from .geometry import Arc, Line

__all__ = ["Segment", "Mesh"]


def _ends(curve):
    """(start, end) of a curve as float pairs (for the chain checks only)."""
    if isinstance(curve, Line):
        return curve.p0, curve.p1
    (cx, cy), r = curve.center, curve.radius
    return ((cx + r * math.cos(curve.theta0), cy + r * math.sin(curve.theta0)),
            (cx + r * math.cos(curve.theta1), cy + r * math.sin(curve.theta1)))

_BCS = (Traction, NormalStress, Displacement, Roller, Fixed, Free)
CLOSURE_TOL = 1e-9  # relative to the bounding-box diagonal


@attrs.frozen
class Segment:
    """A curve divided into ``n_elements`` equal quadratic elements, with one condition."""

    curve: Line | Arc = attrs.field(validator=attrs.validators.instance_of((Line, Arc)))
    n_elements: int = attrs.field(converter=int)
    bc: Traction | NormalStress | Displacement | Roller | Fixed | Free = attrs.field(
        validator=attrs.validators.instance_of(_BCS)
    )

    @n_elements.validator
    def _check_n(self, attribute, value):
        if value < 1:
            raise ValueError(f"Segment.n_elements must be >= 1, got {value}")


@attrs.frozen
class Mesh:
    """Closed chain of segments, counter-clockwise (domain on the left of travel).

    Raises
    ------
    ValueError
        If the chain is empty, not closed (end of a segment ≠ start of the next, relative
        tolerance 1e-9 of the size) or clockwise (negative signed area).
    """

    segments: tuple[Segment, ...] = attrs.field(converter=tuple)

    @segments.validator
    def _check_chain(self, attribute, segs):
        if not segs:
            raise ValueError("Mesh: no segments")
        for s in segs:
            if not isinstance(s, Segment):
                raise ValueError(f"Mesh: expected Segment, got {type(s).__name__}")
        ends = [_ends(s.curve) for s in segs]  # plain floats: this runs for every mesh
        xs = [p[0] for e in ends for p in e]
        ys = [p[1] for e in ends for p in e]
        size = max(math.hypot(max(xs) - min(xs), max(ys) - min(ys)), max(s.curve.length for s in segs))
        for k, s in enumerate(segs):
            nxt = (k + 1) % len(segs)
            (ex, ey), (sx, sy) = ends[k][1], ends[nxt][0]
            gap = math.hypot(ex - sx, ey - sy)
            if gap > CLOSURE_TOL * size:
                raise ValueError(
                    f"Mesh: chain not closed: segment {k} ends at {tuple(s.curve.end)} but "
                    f"segment {nxt} starts at {tuple(segs[nxt].curve.start)} (gap {gap:.3g} mm)"
                )
        area = sum(s.curve.area_term() for s in segs)
        if not area > 0.0:
            raise ValueError(
                f"Mesh: chain must be counter-clockwise (domain on the left); signed area is {area:.6g} mm²"
            )

    @property
    def area(self) -> float:
        """Enclosed area (mm²)."""
        return sum(s.curve.area_term() for s in self.segments)

    @property
    def n_elements(self) -> int:
        return sum(s.n_elements for s in self.segments)
