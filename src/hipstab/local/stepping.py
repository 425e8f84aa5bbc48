"""Time-step control by a movement limit (docs/spec.md §2): never a fixed Δt.

Δt is chosen so that the fastest front node moves ``max_step·scale``; ``scale`` halves
whenever the ingrowth at B or at A reverses direction (the front oscillates about an
equilibrium) and recovers slowly otherwise, and Δt may at most double from one step to
the next, so the front slows down as it converges on the lazy zone instead of jumping deep
into it.

A change smaller than ``DEAD_BAND × max_step`` has no direction: a point at rest (its U = 0,
e.g. B on a bonded wall) moves by round-off (±1e-17 mm) from the re-seeding, and counting
those sign changes as oscillations once collapsed the scale and stopped fronts that were
still moving as "equilibrium" (issue 12). Each of h_b, h_m is compared with its last change
that had a direction.
"""

from __future__ import annotations

import math

import attrs

GROWTH = 2.0       # largest Δt ratio between consecutive steps
SHRINK = 0.5       # scale factor on an oscillation
RECOVER = 1.25     # scale factor on a monotone step
MIN_SCALE = 1e-3   # below this the front is pinned: motion below tolerance
DEAD_BAND = 1e-9   # changes below DEAD_BAND·max_step (mm) are round-off, not a direction


@attrs.define
class StepControl:
    """Mutable step-size state of one simulation."""

    max_step: float
    scale: float = 1.0
    dt_prev: float = math.inf
    last: tuple[float, float] = (0.0, 0.0)   # signs of the last directed Δh_b, Δh_m

    def dt(self, u_max: float, t: float, t_end: float) -> float:
        """Δt for the largest |U| ``u_max`` (> 0), clipped to ``t_end - t``."""
        dt = min(self.max_step * self.scale / u_max, GROWTH * self.dt_prev)
        return min(dt, t_end - t)

    def accept(self, dt: float, dh_b: float, dh_m: float) -> None:
        """Record a step's Δt and the changes of h_b and h_m (mm) to detect oscillation."""
        band = DEAD_BAND * self.max_step
        signs = tuple(0.0 if abs(d) <= band else math.copysign(1.0, d) for d in (dh_b, dh_m))
        flipped = any(a * b < 0.0 for a, b in zip(self.last, signs))
        self.scale = self.scale * SHRINK if flipped else min(1.0, self.scale * RECOVER)
        self.last = tuple(b if b else a for a, b in zip(self.last, signs))
        self.dt_prev = dt

    @property
    def pinned(self) -> bool:
        return self.scale < MIN_SCALE
