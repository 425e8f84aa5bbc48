"""The local–global feedback scheduler (docs/spec.md §6): ``run(case, out)`` and ``resume(out)``.

Modules: :mod:`.sites` (segments → interface sites, S_max, f_eff), :mod:`.loop` (one
iteration), :mod:`.state`, :mod:`.history` (zarr store, lock), :mod:`.lookups`
(database/direct increments), :mod:`.run` (driver, observers), :mod:`.metrics`,
:mod:`.summary`, :mod:`.plots`, :mod:`.vtu`.
"""

import sys as _sys
import types as _types

__all__ = ["run", "resume"]


def __getattr__(name):
    # lazy: importing a light module such as .sites must not pull in zarr and the driver
    if name in __all__:
        import importlib

        driver = importlib.import_module(".run", __name__)
        globals().update(run=driver.run, resume=driver.resume)  # the functions, not the module
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Package(_types.ModuleType):
    """Importing the submodule :mod:`.run` sets the package's attribute ``run`` to that
    module (the import system does so once it has loaded it); the package's public ``run``
    is the function, whatever was imported first."""

    def __setattr__(self, name, value):
        if name == "run" and isinstance(value, _types.ModuleType):
            value = value.run
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package
