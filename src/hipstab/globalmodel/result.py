"""What a two-state global analysis returns (spec §5.5): one solved state per load, and the
rest-to-peak differences the feedback loop reads. Forces in N, lengths in mm, stresses MPa."""

from __future__ import annotations

from collections.abc import Mapping

import attrs
import numpy as np

from hipstab.engines.contact.state import ContactState


@attrs.frozen(eq=False)
class StateResult:
    """One solved state: per interface pair (m,) and nodal bone fields."""

    contact: ContactState
    sigma_t: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "σ_tt in the bone at the pair"})
    sigma_n: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "σ_nn in the bone at the pair"})
    stress: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "(N, 4) nodal bone stress"})
    strain: np.ndarray = attrs.field(metadata={"doc": "(N, 4) nodal bone strain"})

    @property
    def u(self) -> np.ndarray:
        return self.contact.u

    status = property(lambda self: self.contact.status)
    pressure = property(lambda self: self.contact.pressure)
    shear = property(lambda self: self.contact.shear)
    slip = property(lambda self: self.contact.slip)


@attrs.frozen(eq=False)
class GlobalResult:
    """Result of :func:`two_state_analysis` (spec §5.5)."""

    equilibrium: bool
    reason: str
    rest: StateResult | None
    peak: StateResult | None
    micromotion: np.ndarray = attrs.field(metadata={"unit": "mm", "doc": "|tangential rel. displacement| rest→peak"})
    sigma_x: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "Δσ_tt = peak − rest"})
    sigma_y: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "Δσ_nn = peak − rest"})
    stimulus: Mapping[str, np.ndarray] = attrs.field(metadata={"doc": "S per free-surface node"})
    f_eff: np.ndarray
    interference: np.ndarray
    timings: Mapping[str, float]
