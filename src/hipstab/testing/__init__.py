"""What plugin authors test with: the conformance kit and hypothesis strategies.

``check_local_model`` / ``check_global_model`` / ``check_remeshed`` (from
:mod:`hipstab.testing.kit`) raise an AssertionError naming the first part of the contract a
model (or its remesh) breaks;
:mod:`hipstab.testing.strategies` draws loads, ingrowth states, model instances over their
declared parameter ranges, and whole cases (needs ``hypothesis``, the ``test`` extra).
"""

from hipstab.testing.kit import check_global_model, check_local_model, check_remeshed, declared_corners

__all__ = ["check_local_model", "check_global_model", "check_remeshed", "declared_corners"]
