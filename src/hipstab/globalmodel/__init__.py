"""Global models: protocol, geometry value types, two-state analysis and its report."""

from .analysis import GlobalResult, StateResult, analyze, two_state_analysis, stimulus_components
from .geometry import move_surfaces
from .protocol import MESH_LEVELS, GlobalGeometry, GlobalModel, Interface, Surface

__all__ = ["GlobalModel", "GlobalGeometry", "Interface", "Surface", "MESH_LEVELS",
           "two_state_analysis", "analyze", "GlobalResult", "StateResult", "stimulus_components",
           "move_surfaces"]
