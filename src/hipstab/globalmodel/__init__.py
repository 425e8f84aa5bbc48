"""Global models: protocol, geometry value types, two-state analysis and its report.

The names below are loaded on first use (PEP 562): importing a light submodule such as
:mod:`hipstab.globalmodel.figure` (numpy only) does not load the solver, so ``hipstab analyze``
can fork its drawing process before the solver is imported.
"""

import importlib

_NAMES = {
    "GlobalResult": "analysis", "StateResult": "analysis", "analyze": "analysis",
    "two_state_analysis": "analysis", "stimulus_components": "analysis",
    "move_surfaces": "geometry",
    "MESH_LEVELS": "protocol", "GlobalGeometry": "protocol", "GlobalModel": "protocol",
    "Interface": "protocol", "Surface": "protocol",
}


def __getattr__(name):
    if name in _NAMES:
        value = getattr(importlib.import_module(f"{__name__}.{_NAMES[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["GlobalModel", "GlobalGeometry", "Interface", "Surface", "MESH_LEVELS",
           "two_state_analysis", "analyze", "GlobalResult", "StateResult", "stimulus_components",
           "move_surfaces"]
