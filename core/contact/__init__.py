"""Interface contact: node-to-node, small sliding, interference, no tension, Coulomb friction."""

from .pairs import ContactPairs
from .solver import OPEN, SLIP, STICK, ContactState, solve_contact

__all__ = ["ContactPairs", "ContactState", "solve_contact", "OPEN", "STICK", "SLIP"]
