"""Plugin ``screw``: bone ingrowth into one screw-thread half cell (docs/spec.md §3.3)."""

from hipstab.plugin import hookimpl

HIPSTAB_API_VERSION = 1


@hookimpl
def hipstab_local_models():
    from .model import ScrewModel

    return [ScrewModel]
