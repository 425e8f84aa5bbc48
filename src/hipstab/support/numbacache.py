"""Where numba's compiled-kernel cache goes (set once, when ``hipstab`` is imported).

numba writes a ``cache=True`` kernel's compiled code beside its source file, in
``__pycache__``, whenever it can create files there — also into an installed copy's
site-packages when run as root. For an installed copy (the package inside a
``site-packages``/``dist-packages`` directory, or in one this user cannot write) and no
``NUMBA_CACHE_DIR`` of the user's, :func:`configure` sets ``NUMBA_CACHE_DIR`` to
:func:`user_cache_dir` before numba is loaded (dask workers inherit it); a source checkout
(an editable install) keeps numba's own choice.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]


def user_cache_dir() -> Path:
    """``$HIPSTAB_CACHE/numba`` if ``HIPSTAB_CACHE`` is set, else
    ``${XDG_CACHE_HOME:-~/.cache}/hipstab/numba``."""
    if os.environ.get("HIPSTAB_CACHE"):
        return Path(os.environ["HIPSTAB_CACHE"]).expanduser() / "numba"
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(xdg).expanduser() / "hipstab" / "numba"


def installed(package: Path | None = None) -> bool:
    """Whether ``package`` (default: this one) is an installed copy (module docstring)."""
    package = PACKAGE if package is None else package
    if any(part in ("site-packages", "dist-packages") for part in package.parts):
        return True
    return not os.access(package, os.W_OK)


def configure() -> str | None:
    """Point numba's cache at :func:`user_cache_dir` for an installed copy; the directory
    chosen, or None (the user's ``NUMBA_CACHE_DIR``, or a source checkout)."""
    if os.environ.get("NUMBA_CACHE_DIR") or not installed():
        return None
    where = str(user_cache_dir())
    os.environ["NUMBA_CACHE_DIR"] = where
    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba loaded before hipstab: its kernels are not decorated yet
        config.CACHE_DIR = where
    return where
