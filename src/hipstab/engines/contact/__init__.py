"""Interface contact: node-to-node, small sliding, interference, no tension, Coulomb friction."""

from .condensed import Condensation
from .pairs import ContactPairs
from .solver import OPEN, SLIP, STICK, ContactState, solve_contact

__all__ = ["Condensation", "ContactPairs", "ContactState", "solve_contact", "OPEN", "STICK", "SLIP"]
