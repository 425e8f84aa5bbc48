"""The sampling grid of an ingrowth database: stresses (σx, σy), start ingrowths, time.

Stress grid: ``sigma_min … sigma_max`` MPa in steps of ``step`` on both axes (default
−30…30 MPa in 1 MPa steps, 61 × 61 points, docs/spec.md §4).

Time grid: ``t = 0`` followed by ``n_geometric`` points spaced geometrically from
``t_min`` to ``t_max`` (remodeling time units of docs/spec.md §2). Geometric spacing gives equal
*relative* resolution: the fast start of a trajectory (|U| up to ~1e-2 mm per unit time
at 30 MPa) and its slow approach to equilibrium (time constants of 10²–10⁴ units in the
upper ingrowth range, where the stimulus changes slowly with h) are both resolved.
``t_max`` is passed to the local simulation as its time limit, so no stored trajectory
is longer than the grid; a trajectory that stops earlier holds its final value after
its end.

>>> g = StressGrid(step=10.0)
>>> g.values.tolist()
[-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]
>>> TimeGrid().values[:2].tolist()
[0.0, 0.001]
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from hipstab.support.errors import InputError


def _positive(instance, attribute, value):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InputError(f"must be a positive number, got {value!r}", field=attribute.name)


@attrs.frozen
class StressGrid:
    """Stress values (MPa) shared by the σx and σy axes."""

    step: float = attrs.field(default=1.0, converter=float, validator=_positive,
                              metadata={"unit": "MPa", "doc": "grid spacing"})
    sigma_min: float = attrs.field(default=-30.0, converter=float,
                                   metadata={"unit": "MPa", "doc": "lowest stress"})
    sigma_max: float = attrs.field(default=30.0, converter=float,
                                   metadata={"unit": "MPa", "doc": "highest stress"})

    def __attrs_post_init__(self):
        span = (self.sigma_max - self.sigma_min) / self.step
        if span < 1 - 1e-9 or abs(span - round(span)) > 1e-9:
            raise InputError(
                f"step {self.step} MPa must divide the range {self.sigma_min}…{self.sigma_max} "
                "MPa into at least one whole interval", field="step")

    @property
    def n(self) -> int:
        return int(round((self.sigma_max - self.sigma_min) / self.step)) + 1

    @property
    def values(self) -> np.ndarray:
        return self.sigma_min + self.step * np.arange(self.n, dtype=float)


@attrs.frozen
class TimeGrid:
    """0 plus geometrically spaced sample times up to ``t_max``."""

    t_min: float = attrs.field(default=1e-3, converter=float, validator=_positive,
                               metadata={"unit": "time", "doc": "first non-zero sample"})
    t_max: float = attrs.field(default=1e6, converter=float, validator=_positive,
                               metadata={"unit": "time", "doc": "last sample = simulation time limit"})
    n_geometric: int = attrs.field(default=400, metadata={"unit": "1", "doc": "samples after 0"})

    @property
    def values(self) -> np.ndarray:
        return np.concatenate(([0.0], np.geomspace(self.t_min, self.t_max, self.n_geometric)))


def chunk_slices(n_x: int, n_y: int, chunk_y: int) -> list[tuple[int, int, int]]:
    """Chunks of the (σx, σy) plane as ``(i, j0, j1)``: one σx row, ``chunk_y`` σy values."""
    return [(i, j0, min(j0 + chunk_y, n_y)) for i in range(n_x) for j0 in range(0, n_y, chunk_y)]
