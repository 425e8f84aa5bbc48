"""hipstab core: the physics-free kernel (registry, laws, case files, engines, scheduler).

Core never imports a plugin module; plugins are found through :mod:`hipstab.core.registry`.
"""

__version__ = "0.1.0"
