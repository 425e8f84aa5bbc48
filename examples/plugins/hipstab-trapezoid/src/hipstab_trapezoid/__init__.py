"""hipstab plugin ``trapezoid``: bone ingrowth into a trapezoidal thread (docs/plugins.md)."""

from hipstab.plugin import API_VERSION, hookimpl

HIPSTAB_API_VERSION = API_VERSION


@hookimpl
def hipstab_local_models():
    from .model import TrapezoidModel

    return [TrapezoidModel]
