"""Plugin ``slot``: bone ingrowth into a rectangular slot (docs/spec.md §3.5)."""

from hipstab.plugin import hookimpl

HIPSTAB_API_VERSION = 1


@hookimpl
def hipstab_local_models():
    from .model import SlotModel

    return [SlotModel]
