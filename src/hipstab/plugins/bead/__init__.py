"""Plugin ``bead``: bone ingrowth into the cavity between two sintered beads (docs/spec.md §3.4)."""

from hipstab.plugin import hookimpl

HIPSTAB_API_VERSION = 1


@hookimpl
def hipstab_local_models():
    from .model import BeadModel

    return [BeadModel]
