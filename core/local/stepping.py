"""Time-step control by a movement limit (SPEC §2): never a fixed Δt.

Δt is chosen so that the fastest front node moves ``max_step·scale``; ``scale`` halves
whenever the ingrowth at B or at A reverses direction (the front oscillates about an
equilibrium) and recovers slowly otherwise, and Δt may at most double from one step to
the next, so the front slows down as it converges on the lazy zone instead of jumping deep
into it.
"""

from __future__ import annotations

import math

import attrs

GROWTH = 2.0       # largest Δt ratio between consecutive steps
SHRINK = 0.5       # scale factor on an oscillation
RECOVER = 1.25     # scale factor on a monotone step
MIN_SCALE = 1e-3   # below this the front is pinned: motion below tolerance


@attrs.define
class StepControl:
    """Mutable step-size state of one simulation."""

    max_step: float
    scale: float = 1.0
    dt_prev: float = math.inf
    last: tuple[float, float] | None = None

    def dt(self, u_max: float, t: float, t_end: float) -> float:
        """Δt for the largest |U| ``u_max`` (> 0), clipped to ``t_end - t``."""
        dt = min(self.max_step * self.scale / u_max, GROWTH * self.dt_prev)
        return min(dt, t_end - t)

    def accept(self, dt: float, dh_b: float, dh_m: float) -> None:
        """Record a step's Δt and the changes of h_b and h_m to detect oscillation."""
        flipped = self.last is not None and any(
            a * b < 0.0 for a, b in zip(self.last, (dh_b, dh_m)))
        self.scale = self.scale * SHRINK if flipped else min(1.0, self.scale * RECOVER)
        self.last = (dh_b, dh_m)
        self.dt_prev = dt

    @property
    def pinned(self) -> bool:
        return self.scale < MIN_SCALE
