"""The one entry point of a contact solve: the law the problem's pairs name, its Newton and
its fallback (:mod:`.problem`)."""

from __future__ import annotations

from .cone import CONE
from .problem import ContactLaw, Options, Problem, Start
from .solver import COULOMB

LAWS: dict[str, ContactLaw] = {COULOMB.name: COULOMB, CONE.name: CONE}
"""The contact laws by name: 2-D Coulomb (:class:`~.pairs.ContactPairs`) and the 3-D isotropic
cone (:class:`~.cone.ConePairs`)."""


def law_of(system) -> ContactLaw:
    """The law of a condensation's pairs (``pairs.law``)."""
    return LAWS[system.pairs.law]


def solve(problem: Problem, start: Start = Start(), options: Options = Options()):
    """Solve ``problem`` by the law of its pairs (a ``ContactState``; 3-D a ``ConeState``)."""
    return law_of(problem.system).solve(problem, start, options)
