"""One contact problem, where its solve starts, its options, and the interface of a contact law.

A law (:class:`ContactLaw`: 2-D Coulomb in :mod:`.solver`, the 3-D isotropic cone in
:mod:`.cone`) solves a :class:`Problem` by its semismooth Newton (:mod:`.newton`) and hands a
state the Newton does not solve to its augmented-Lagrangian fallback; :func:`.driver.solve`
picks the law from the problem's pairs.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import attrs
import numpy as np


@attrs.frozen(eq=False)
class Problem:
    """Loads and interface data on one condensed geometry."""

    system: Any
    """The factorised, condensed geometry (:class:`~.condensed.Condensation`)."""
    f: np.ndarray
    """External nodal forces (N), flat: (2N,) in 2-D, (3P,) in 3-D."""
    g0: Any
    """Initial gap per pair (mm; an interference δ is g0 = −δ), (m,) or a scalar."""
    mu: Any
    """Coulomb coefficient per pair (≥ 0), (m,) or a scalar."""
    area: Any
    """Tributary area per pair (mm²), for pressures."""


@attrs.frozen(eq=False)
class Start:
    """Where a solve starts; all optional (default: zero forces, slip measured from u = 0)."""

    u_ref: np.ndarray | None = None
    """Displacement from which slip is measured (the rest state for the peak solve)."""
    lam0: np.ndarray | None = None
    """Starting normal forces (N)."""
    z0: np.ndarray | None = None
    """Starting friction forces z (N; the negative of a state's ``force_t``)."""
    alpha0: np.ndarray | None = None
    """Starting rigid-mode amplitudes."""
    predictor: bool = True
    """Whether a warm start's first step is the elastic predictor (every closed pair held);
    off for a start from the converged state of a nearby problem."""

    @classmethod
    def of(cls, state, u_ref: np.ndarray | None = None, predictor: bool = True) -> "Start":
        """A start from ``state``'s forces and rigid amplitudes, slip measured from ``u_ref``."""
        return cls(u_ref=u_ref, lam0=state.force_n, z0=-state.force_t, alpha0=state.rigid,
                   predictor=predictor)


@attrs.frozen
class Options:
    """Tolerances and limits of a solve."""

    max_slip: float = 1.0
    """Slip (mm) beyond which a converged state is reported as a failure."""
    tol_gap: float = 1e-7
    """Penetration of closed pairs and slip of sticking pairs at convergence (mm)."""
    tol_force: float = 1e-9
    """Rigid-body equilibrium residual at convergence, × the load scale."""
    max_newton: int = 200
    """Newton steps over all stages."""
    fallback: bool = True
    """Whether a state the Newton does not solve goes to the law's augmented Lagrangian,
    which decides it (off: the Newton's failed state is returned)."""


class ContactLaw(ABC):
    """A frictional contact law on a condensation: its Newton and its fallback."""

    name: ClassVar[str]
    """The law's name, as the pairs name theirs (``ContactPairs.law``, ``ConePairs.law``)."""

    @abstractmethod
    def newton(self, problem: Problem, start: Start, options: Options, on_failure):
        """The semismooth Newton's state; a state it does not solve goes to ``on_failure``
        (which returns the state to report)."""

    @abstractmethod
    def fallback(self, problem: Problem, start: Start, options: Options, failed):
        """The augmented Lagrangian's state for the Newton's ``failed`` one: its own when it
        converged or reached a verdict, else ``failed``."""

    def solve(self, problem: Problem, start: Start = Start(), options: Options = Options()):
        """The contact state: the Newton, and for a state it does not solve the fallback
        (with ``options.fallback``)."""
        def on_failure(failed):
            return self.fallback(problem, start, options, failed) if options.fallback else failed

        return self.newton(problem, start, options, on_failure)
