"""Global plugin ``global_axisym``: axisymmetric bone tube with a press-fitted stem (spec §5.3)."""

from hipstab.plugin import hookimpl

HIPSTAB_API_VERSION = 1


@hookimpl
def hipstab_global_models():
    from .model import AxisymModel

    return [AxisymModel]
