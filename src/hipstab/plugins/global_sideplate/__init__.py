"""Global plugin ``global_sideplate``: pseudo 3-D frontal section with side plates (spec §5.4)."""

from hipstab.plugin import hookimpl

HIPSTAB_API_VERSION = 1


@hookimpl
def hipstab_global_models():
    from .model import SideplateModel

    return [SideplateModel]
