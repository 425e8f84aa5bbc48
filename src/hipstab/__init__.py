"""hipstab: long-term stability of cementless hip implants.

The public Python API (:mod:`hipstab.api`, documented in ``docs/api.md``)::

    import hipstab
    case = hipstab.load_case("cases/examples/quickstart.toml", {"run.max_iterations": 5})
    analysis = hipstab.analyze(case)          # = hipstab analyze
    run = hipstab.run(case, "runs/demo")      # = hipstab run; a RunData
    run = hipstab.open_run("runs/demo")       # history as arrays with units

The package is the folder ``src/hipstab/``, its subpackages named as they import
(``ARCHITECTURE.md``); :mod:`hipstab.plugins` holds the built-in local and global models.
"""

from hipstab.version import __version__

from hipstab.support import numbacache as _numbacache

_numbacache.configure()  # an installed copy's compiled kernels go to a user cache directory

_API = ("RunData", "analyze", "load_case", "open_run", "override", "resume", "run")


def __getattr__(name):  # the API is imported on first use: `hipstab --help` stays quick
    if name in _API:
        from . import api

        return getattr(api, name)
    if name == "Case":
        from hipstab.config.case import Case

        return Case
    raise AttributeError(f"module 'hipstab' has no attribute {name!r}")


__all__ = ["__version__", "Case", "RunData", "analyze", "load_case", "open_run", "override",
           "resume", "run"]
