"""Global plugin ``global_3d``: an idealised proximal femur and stem as 3-D solids (issue 18)."""

from hipstab.plugin import hookimpl

HIPSTAB_API_VERSION = 1


@hookimpl
def hipstab_global_models():
    from .model import Global3DModel

    return [Global3DModel]
