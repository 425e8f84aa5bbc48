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

import time
from collections.abc import Callable

import attrs
import numpy as np

from hipstab.science.stimuli import volumetric

from hipstab.engines.contact import pardiso
from hipstab.engines.contact.condensed import Condensation
from hipstab.engines.contact.cone import ConeState, solve_cone
from hipstab.engines.fem import solid3d as S
from .protocol import GlobalGeometry
from .result import GlobalResult
from .stimulus3d import stimulus_3d, surface_stimulus


WARM_MAX_NEWTON = 40
"""Newton steps a warm-started state may take before the analysis solves it from scratch."""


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

    def state(self, which: str) -> dict:
        """``solve_cone``'s start arguments for the ``"rest"`` or ``"peak"`` state."""
        return {"lam0": getattr(self, f"{which}_force_n"), "z0": -getattr(self, f"{which}_force_t"),
                "alpha0": getattr(self, f"{which}_rigid")}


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
    stim3 = stimulus_3d(stimulus)
    t0 = time.perf_counter()
    solid = geometry.mesh
    m = len(geometry.interface)
    pairs = geometry.interface.pairs
    f_eff = np.broadcast_to(np.asarray(f_eff, float), (m,)).copy()
    delta = np.broadcast_to(np.asarray(interference, float), (m,)).copy()
    E, nu = geometry.element_materials()
    K = S.stiffness(solid, E, nu)
    timings = {"assembly_s": time.perf_counter() - t0, "factorisation_s": 0.0, "contact_s": 0.0,
               "contact_iterations": 0}
    facets = np.asarray(geometry.info["interface_facets"])
    nan = np.full(m, np.nan)

    def finish(ok, reason, rest, peak):
        if rest is not None and peak is not None:
            mm = np.linalg.norm(peak.contact.slip, axis=1)
            sx, sy = peak.sigma_t - rest.sigma_t, peak.sigma_n - rest.sigma_n
            stim = surface_stimulus(peak.strain - rest.strain, peak.stress - rest.stress,
                                    geometry.surfaces, stim3, stimulus_factor)
        else:
            mm, sx, sy = nan, nan, nan
            stim = {k: np.full(len(s.points), np.nan) for k, s in geometry.surfaces.items()}
        timings["total_s"] = time.perf_counter() - t0
        return GlobalResult(equilibrium=ok, reason=reason, rest=rest, peak=peak, micromotion=mm,
                            sigma_x=sx, sigma_y=sy, stimulus=stim, f_eff=f_eff, interference=delta,
                            timings=dict(timings))

    t1 = time.perf_counter()
    system = condense_3d(geometry, K)
    timings["factorisation_s"] = time.perf_counter() - t1
    n = solid.n_dofs

    def solve(which, f, **kw):
        """solve_cone, from ``warm`` first where it applies; the Newton steps of both tries
        are counted."""
        steps, secs = 0, 0.0
        if (warm is not None and len(warm.rest_force_n) == m
                and (which == "rest" or n_increments == 1)):   # (a remeshed interface: cold)
            state = solve_cone(system, f, -delta, f_eff, pairs.area, max_slip=max_slip,
                               predictor=False, fallback=False, max_newton=WARM_MAX_NEWTON,
                               **{**kw, **warm.state(which)})
            timings[f"warm_{which}"] = int(state.converged)
            if state.converged:
                return state, state.iterations, state.timings["contact_s"]
            steps, secs = state.iterations, state.timings["contact_s"]
        state = solve_cone(system, f, -delta, f_eff, pairs.area, max_slip=max_slip, **kw)
        return state, steps + state.iterations, secs + state.timings["contact_s"]

    rest_c, steps, secs = solve("rest", np.zeros(n))
    timings["contact_s"] += secs
    timings["contact_iterations"] += steps
    timings["newton_rest"] = steps
    if not rest_c.converged:
        return finish(False, "rest state: " + rest_c.reason, _state(geometry, rest_c, E, nu, facets), None)
    rest = _state(geometry, rest_c, E, nu, facets)
    f = np.asarray(loads, float).ravel()
    cur = rest_c
    for k in range(1, n_increments + 1):
        cur, steps, secs = solve("peak", f * k / n_increments, u_ref=cur.u, lam0=cur.force_n,
                                 z0=-cur.force_t, alpha0=cur.rigid)
        timings["contact_s"] += secs
        timings["contact_iterations"] += steps
        timings["newton_peak"] = timings.get("newton_peak", 0) + steps
        if not cur.converged:
            return finish(False, "peak state: " + cur.reason, rest, _state(geometry, cur, E, nu, facets))
    G, T1, T2 = pairs.operators(n)
    du = cur.u - rest_c.u
    peak_c = attrs.evolve(cur, slip=np.column_stack([T1 @ du, T2 @ du]))
    if peak_c.slip_magnitude.max(initial=0.0) > max_slip:
        return finish(False, f"peak state: slip exceeds max_slip {max_slip} mm", rest,
                      _state(geometry, peak_c, E, nu, facets))
    return finish(True, "equilibrium", rest, _state(geometry, peak_c, E, nu, facets))
