"""hipstab: long-term stability of cementless hip implants.

The installed packages are :mod:`hipstab.core` (the physics-free kernel: registry, laws, case
files, BEM/FEM engines, databases, feedback scheduler) and :mod:`hipstab.plugins` (the built-in
local and global models). The folders ``core/`` and ``plugins/`` of the repository are those
packages (see setup.py).
"""

from hipstab.core import __version__

__all__ = ["__version__"]
