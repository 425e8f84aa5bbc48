"""Two-state analysis of a 3-D global geometry (mesh a :class:`~hipstab.engines.fem.solid3d.Solid`).

The 3-D path of :func:`~.analysis.two_state_analysis` (which dispatches here for
the ``tet10`` element): quadratic-tetrahedron stiffness, one condensation, the rest state
(interference only) and the peak state (interference + load, warm-started from rest) by the
isotropic-cone Newton (:func:`hipstab.engines.contact.cone.solve_cone`).

What the 2-D local models get per interface pair (they live in the plane spanned by the
surface normal n and the stem axis): σ_tt = t₁ᵀσt₁ with t₁ the stem axis projected onto the
tangent plane, σ_nn = nᵀσn (bone nodal stress at the pair's bone point), and the micromotion
magnitude |s_peak − s_rest| over both tangential directions. The hoop direction t₂ = n × t₁
is dropped from the stresses (σ_22 and the shears σ_12, σ_1n, σ_2n): a local model is a
plane-strain section through the thread, bead or slot along the stem axis, whose out-of-plane
direction is the hoop direction, so a hoop stress has no place in it. The micromotion keeps
both tangential directions (a sliding distance is a magnitude; a local model only needs how
far the bone moves over the surface).

The remodeling stimulus at the points of each of ``geometry.surfaces`` (``Surface3D``) is the
registered stimulus' 3-D form (:mod:`.stimulus3d`) of the nodal strain and stress amplitudes
peak − rest, recovered like the 2-D ones (element values at the nodes, averaged over the bone
elements at a point).

Contact pressure and shear are patch-recovered tractions (force per area from the quadratic
facets, :func:`hipstab.engines.fem.solid3d.patch_traction`): the consistent force at a quadratic
triangle's vertex is ≈ 0, so a node's force over its tributary area is no pressure.
"""

from __future__ import annotations

from collections.abc import Callable

import attrs
import numpy as np

from hipstab.science.stimuli import volumetric

from hipstab.engines.contact import pardiso
from hipstab.engines.contact.condensed import Condensation
from hipstab.engines.contact.cone import ConeState
from hipstab.engines.contact.problem import Start
from hipstab.engines.fem import solid3d as S
from .protocol import GlobalGeometry
from .result import GlobalResult
from .stimulus3d import stimulus_3d, surface_stimulus
from .two_state import WARM_MAX_NEWTON, AnalysisKind, two_state

__all__ = ["SOLID", "two_state_analysis_3d", "WarmStart", "StateResult3D", "condense_3d", "WARM_MAX_NEWTON"]


@attrs.frozen(eq=False)
class WarmStart:
    """Where a two-state analysis' Newtons start: the contact forces of a converged analysis of
    a nearby problem (the feedback loop's previous iteration). Per state the normal forces
    λ (m,) (N), the friction forces on the bone along t₁, t₂ (m, 2) (N, a state's
    ``force_t``) and the floating bodies' rigid amplitudes α (k,)."""

    rest_force_n: np.ndarray
    rest_force_t: np.ndarray
    rest_rigid: np.ndarray
    peak_force_n: np.ndarray
    peak_force_t: np.ndarray
    peak_rigid: np.ndarray

    @classmethod
    def of(cls, result) -> WarmStart | None:
        """The start a converged 3-D analysis gives the next one; None for a failed one."""
        if not result.equilibrium:
            return None
        r, p = result.rest.contact, result.peak.contact
        return cls(r.force_n, r.force_t, r.rigid, p.force_n, p.force_t, p.rigid)

    def start(self, which: str) -> Start:
        """The contact driver's start of the ``"rest"`` or ``"peak"`` state: these forces,
        without the elastic predictor (a converged state of a nearby problem)."""
        return Start(lam0=getattr(self, f"{which}_force_n"), z0=-getattr(self, f"{which}_force_t"),
                     alpha0=getattr(self, f"{which}_rigid"), predictor=False)


@attrs.frozen(eq=False)
class StateResult3D:
    """One solved 3-D state: per interface pair (m,) values and the nodal bone stress."""

    contact: ConeState
    pressure: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "patch-recovered contact pressure"})
    shear_vec: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "(m, 2) friction traction on the bone along t₁, t₂"})
    sigma_t: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "σ_tt (along the stem axis in the tangent plane)"})
    sigma_n: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "σ_nn in the bone at the pair"})
    stress: np.ndarray = attrs.field(metadata={"unit": "MPa", "doc": "(P, 3, 3) nodal bone stress"})
    strain: np.ndarray = attrs.field(metadata={"unit": "1", "doc": "(P, 3, 3) nodal bone strain (tensor components)"})

    u = property(lambda self: self.contact.u)
    status = property(lambda self: self.contact.status)

    @property
    def shear(self) -> np.ndarray:
        """Friction traction along t₁ (the axial direction in the tangent plane), MPa."""
        return self.shear_vec[:, 0]

    @property
    def slip(self) -> np.ndarray:
        """|slip| in the tangent plane (mm)."""
        return self.contact.slip_magnitude


def _state(geometry: GlobalGeometry, c: ConeState, E, nu, facets) -> StateResult3D:
    solid = geometry.mesh
    pairs = geometry.interface.pairs
    bone = np.zeros(solid.n_elements, bool)
    for name in geometry.materials:
        if name != "stem":
            bone |= solid.region_mask(name)
    eps, sig = S.nodal_strain_stress(solid, c.u, E, nu, mask=bone)
    sb = sig[pairs.bone]
    n, t1 = pairs.normal, pairs.t1
    F = np.zeros((solid.n_points, 3))
    F[pairs.bone] = np.column_stack([c.force_n, c.force_t])
    tr = S.patch_traction(solid, facets, F)[pairs.bone]
    return StateResult3D(contact=c, pressure=tr[:, 0], shear_vec=tr[:, 1:],
                         sigma_t=np.einsum("mi,mij,mj->m", t1, sb, t1),
                         sigma_n=np.einsum("mi,mij,mj->m", n, sb, n), stress=sig, strain=eps)


def condense_3d(geometry: GlobalGeometry, K) -> Condensation:
    """The stiffness ``K`` of a 3-D geometry condensed onto its interface pairs: by MKL PARDISO
    where it loads, by the numpy nested dissection otherwise (the same W to round-off)."""
    return Condensation(K, geometry.fixed_dofs, geometry.interface.pairs, geometry.mesh.points,
                        method="pardiso" if pardiso.available() else "substructure")


def _recovery(geometry: GlobalGeometry, E, nu):
    facets = np.asarray(geometry.info["interface_facets"])
    return lambda contact: _state(geometry, contact, E, nu, facets)


def _peak_slip(pairs, n: int, du: np.ndarray) -> np.ndarray:
    _, T1, T2 = pairs.operators(n)
    return np.column_stack([T1 @ du, T2 @ du])


SOLID = AnalysisKind(
    stimulus_form=stimulus_3d,
    stiffness=lambda g, E, nu, compiled: S.stiffness(g.mesh, E, nu),
    condense=lambda g, K, compiled: condense_3d(g, K),
    recovery=_recovery,
    stimuli=lambda g, rest, peak, form, factor: surface_stimulus(peak.strain - rest.strain,
                                                                 peak.stress - rest.stress,
                                                                 g.surfaces, form, factor),
    micromotion=lambda slip: np.linalg.norm(slip, axis=1),
    peak_slip=_peak_slip, continuation=False, warm_starts=True)
"""The tet10 two-state analysis: warm starts from the previous iteration's forces; no load
continuation (``compiled`` has no 3-D meaning: scikit-fem assembles without kernels of ours)."""


def two_state_analysis_3d(geometry: GlobalGeometry, f_eff, interference, loads: np.ndarray,
                          max_slip: float = 1.0, stimulus_factor: float = 1.0,
                          stimulus: Callable[..., np.ndarray] = volumetric,
                          n_increments: int = 1, compiled: bool = True,
                          warm: WarmStart | None = None):
    """Rest and peak states of a 3-D geometry; returns a :class:`~.result.GlobalResult`.

    ``loads`` are (P, 3) nodal forces (N). The geometry's ``info["interface_facets"]`` are the
    bone-side facets of the interface (for the tractions).

    ``stimulus`` is a registered stimulus function; its 3-D form
    (:func:`~.stimulus3d.stimulus_3d`: core's own stimuli, or a function with
    ``accepts_3d = True``) gets the nodal amplitudes peak − rest of the bone's strain and
    stress at every point of each of ``geometry.surfaces`` (:class:`~.surface3d.Surface3D`) as
    (k, 6) components (:data:`~.stimulus3d.VOIGT_3D`, tensor shear), the 3-D counterpart of
    the 2-D analysis' :func:`~.analysis.stimulus_components`; ``result.stimulus`` maps each
    surface name to S (k,) in the order of its ``points`` (NaN when a state failed). A
    stimulus that cannot take 3-D components raises ``ValueError`` before anything is solved.

    ``compiled`` has no 3-D meaning (scikit-fem assembles without compiled kernels of ours).

    ``warm`` (:class:`WarmStart`): the rest state's Newton, and the peak state's with one load
    increment, start from these forces without the elastic predictor; a warm solve that does
    not converge within :data:`WARM_MAX_NEWTON` steps is redone from scratch (so ``warm``
    changes the path, never the verdict). Timings ``warm_rest`` / ``warm_peak`` say which
    warm solves were kept.
    """
    return two_state(SOLID, geometry, f_eff, interference, loads, max_slip, stimulus_factor, stimulus,
                     n_increments, compiled, warm)
