"""Two-state global analysis: rest (interference only) and peak (interference + load) of any
global geometry (spec §2, §5.5) — :func:`~.two_state.two_state` with the pieces of the mesh's
element: :data:`.analysis2d.PLANE` (quad8) or :data:`.analysis3d.SOLID` (tet10).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from hipstab.config.materials import Material
from hipstab.science.stimuli import volumetric

from .analysis2d import PLANE, stimulus_components
from .analysis3d import SOLID
from .protocol import GlobalGeometry, GlobalModel
from .result import GlobalResult, StateResult
from .two_state import AnalysisKind, two_state

__all__ = ["two_state_analysis", "analyze", "stimulus_components", "GlobalResult", "StateResult",
           "KINDS", "kind_of", "check_stimulus"]

KINDS: dict[str, AnalysisKind] = {"quad8": PLANE, "tet10": SOLID}
"""What the two-state analysis (:func:`~.two_state.two_state`) takes of each mesh element."""


def kind_of(geometry: GlobalGeometry) -> AnalysisKind:
    """The analysis kind of ``geometry``'s mesh element."""
    return KINDS[geometry.mesh.element]


def check_stimulus(geometry: GlobalGeometry, stimulus: Callable) -> None:
    """``ValueError`` (its message naming the stimulus) when ``stimulus`` has no form for the
    geometry's element (3-D: :func:`~.stimulus3d.stimulus_3d`), before anything is solved."""
    kind_of(geometry).stimulus_form(stimulus)


def two_state_analysis(geometry: GlobalGeometry, f_eff, interference, loads: np.ndarray,
                       max_slip: float = 1.0, stimulus_factor: float = 1.0,
                       stimulus: Callable[..., np.ndarray] = volumetric,
                       n_increments: int = 1, compiled: bool = True, warm=None) -> GlobalResult:
    """Rest and peak states of one geometry.

    Parameters
    ----------
    f_eff
        Coulomb coefficient per interface pair (m,) or a scalar.
    interference
        Radial overclosure δ per pair (mm, > 0 = interference), or a scalar.
    loads
        Peak-state external nodal forces (N_nodes, dim) in N, e.g. ``model.loads(geometry, ...)``.
    max_slip
        Slip (mm) in either state beyond which the fixation counts as failed.
    stimulus
        S(strain_amplitude, stress_amplitude, factor), the hook signature of
        ``hipstab_stimulus_functions``; default λ·|tr Δε|.
    n_increments
        Load increments from rest to peak (friction is path dependent; 1 = one step).
    compiled
        False: no compiled kernel is loaded where the implementation has a numpy path (2-D:
        numpy assembly and SuperLU condensation, for a process that solves once).
    warm
        Where the contact Newtons start: the feedback loop's
        :meth:`~hipstab.feedback.dimension.LoopDimension.warm_start` of the previous
        iteration (3-D: a :class:`.analysis3d.WarmStart`; 2-D: None).
    """
    return two_state(kind_of(geometry), geometry, f_eff, interference, loads, max_slip, stimulus_factor,
                     stimulus, n_increments, compiled, warm)


def analyze(model: GlobalModel, mesh_level: str, implant: Material, loads: Mapping[str, float],
            interference_mm: float | Callable[[np.ndarray], np.ndarray],
            f_eff, max_slip: float = 1.0, mesh_counts: Mapping[str, int] | None = None,
            **kwargs) -> tuple[GlobalGeometry, GlobalResult]:
    """Build a model and run one two-state analysis (the ``hipstab analyze`` entry point).

    ``interference_mm`` is a number or a callable of the arc-length fraction s (array);
    ``f_eff`` is a number, an (m,) array or a callable ``f(side, s)`` on arrays.

    >>> from hipstab.registry import get_registry
    >>> axisym = get_registry().global_model("global_axisym")()
    >>> geo, res = analyze(axisym, "coarse", Material(2e5, 0.29), {"axial_N": 1e4}, 0.01, 1.0)
    >>> res.equilibrium
    True
    """
    geometry = model.build(mesh_level, implant, mesh_counts)
    itf = geometry.interface
    delta = interference_mm(itf.s) if callable(interference_mm) else interference_mm
    mu = f_eff(itf.side, itf.s) if callable(f_eff) else f_eff
    result = two_state_analysis(geometry, mu, delta, model.loads(geometry, **loads),
                                max_slip=max_slip, **kwargs)
    return geometry, result
