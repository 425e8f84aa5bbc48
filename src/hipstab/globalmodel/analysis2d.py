"""What the two-state analysis (:mod:`.two_state`) needs of a 2-D global geometry (a quad8
:class:`~hipstab.engines.fem.mesh.Mesh`, plane or axisymmetric): :data:`PLANE`; the 3-D
sibling is :mod:`.analysis3d`, :mod:`.analysis` picks one by the mesh's element.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hipstab.science.stimuli import volumetric

from hipstab.engines.contact.condensed import Condensation
from hipstab.engines.contact.state import ContactState
from hipstab.engines.fem.assembly import stiffness
from hipstab.engines.fem.recovery import NodalRecovery, rotate
from .protocol import GlobalGeometry
from .result import GlobalResult, StateResult
from .two_state import CONTINUATION, AnalysisKind, continue_load, two_state

__all__ = ["PLANE", "two_state_analysis_2d", "stimulus_components", "continue_load", "CONTINUATION"]


def stimulus_components(strain: np.ndarray, stress: np.ndarray, axisym: bool):
    """Convert FEM Voigt arrays (k, 4) to the stimulus-hook layout (tensor shear).

    Plane strain: (exx, eyy, exy), (sxx, syy, sxy); axisymmetric: (err, ezz, erz, ett) and the
    matching stresses.
    """
    e = strain.copy()
    e[:, 2] *= 0.5
    return (e, stress) if axisym else (e[:, :3], stress[:, :3])


def _state(geometry: GlobalGeometry, contact: ContactState, recover: NodalRecovery) -> StateResult:
    nf = recover(contact.u)
    pr = geometry.interface.pairs
    st, sn = rotate(nf.stress[pr.bone], pr.tangent, pr.normal)
    return StateResult(contact=contact, sigma_t=st, sigma_n=sn, stress=nf.stress, strain=nf.strain)


def _recovery(geometry: GlobalGeometry, E, nu):
    recover = NodalRecovery(geometry.mesh, E, nu, geometry.axisymmetric, geometry.mesh.region_mask("bone"))
    return lambda contact: _state(geometry, contact, recover)


def _stimuli(geometry: GlobalGeometry, rest: StateResult, peak: StateResult, stimulus, factor: float):
    """S per surface node from the nodal amplitudes peak − rest (:func:`stimulus_components`)."""
    de, dsig = peak.strain - rest.strain, peak.stress - rest.stress
    out = {}
    for k, s in geometry.surfaces.items():
        e, sg = stimulus_components(de[s.nodes], dsig[s.nodes], geometry.axisymmetric)
        out[k] = np.asarray(stimulus(e, sg, factor), float)
    return out


PLANE = AnalysisKind(
    stimulus_form=lambda stimulus: stimulus,
    stiffness=lambda g, E, nu, compiled: stiffness(g.mesh, E, nu, g.axisymmetric, compiled=compiled),
    # compiled=False: numpy assembly and SuperLU condensation, so that no compiled kernel is
    # loaded (numba's one-time load, ≈ 0.5 s per process, outweighs the ≈ 30 ms they save in
    # one analysis: ``hipstab analyze``); the same states to the solver's tolerance
    condense=lambda g, K, compiled: Condensation(K, g.fixed_dofs, g.interface.pairs, g.mesh.nodes,
                                                 method="auto" if compiled else "lu"),
    recovery=_recovery, stimuli=_stimuli, micromotion=np.abs,
    peak_slip=lambda pairs, n, du: pairs.operators(n)[1] @ du,
    continuation=True, warm_starts=False)
"""The quad8 two-state analysis: a failed one-step peak state is retried by load continuation;
no warm start (the 2-D Newton's stick predictor starts the peak state near its solution)."""


def two_state_analysis_2d(geometry: GlobalGeometry, f_eff, interference, loads: np.ndarray,
                          max_slip: float = 1.0, stimulus_factor: float = 1.0,
                          stimulus: Callable[..., np.ndarray] = volumetric,
                          n_increments: int = 1, compiled: bool = True, warm=None) -> GlobalResult:
    """:func:`~.two_state.two_state` of a 2-D geometry (:data:`PLANE`; the arguments of
    :func:`~.analysis.two_state_analysis`); a warm start is a ``ValueError``."""
    return two_state(PLANE, geometry, f_eff, interference, loads, max_slip, stimulus_factor, stimulus,
                     n_increments, compiled, warm)
