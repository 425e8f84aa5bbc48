"""The loop's state between iterations, and the record of one iteration."""

from __future__ import annotations

from typing import Any

import attrs
import numpy as np

STATUSES = ("running", "equilibrium", "failure", "distortion", "max_iterations")


@attrs.frozen(eq=False)
class LoopState:
    """What the next iteration starts from (all arrays per interface site).

    ``h`` ingrowth (mm), ``f_eff`` friction for the next analysis, ``detached`` sites whose
    bone resorbed away from the stem, ``gap`` their open gap (mm), ``dt_scale`` ∈ (0, 1]
    the factor on the movement limits (reduced where the process oscillates), ``last_dh``
    the previous increments (to detect oscillation).
    """

    iteration: int
    time: float
    h: np.ndarray
    f_eff: np.ndarray
    detached: np.ndarray
    gap: np.ndarray
    dt_scale: float
    last_dh: np.ndarray
    dt: float


@attrs.frozen(eq=False)
class IterationRecord:
    """Everything one iteration produced (history row, observer payload)."""

    iteration: int
    time: float
    dt: float
    status: str
    reason: str
    state: LoopState
    sites: dict[str, np.ndarray]
    surfaces: dict[str, dict[str, np.ndarray]]
    mesh_nodes: np.ndarray
    scalars: dict[str, float]
    result: Any = attrs.field(default=None, repr=False)
    geometry: Any = attrs.field(default=None, repr=False)
