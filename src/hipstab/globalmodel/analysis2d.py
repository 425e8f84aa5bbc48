"""Two-state analysis of a 2-D global geometry (a quad8 :class:`~hipstab.engines.fem.mesh.Mesh`,
plane or axisymmetric); the 3-D sibling is :mod:`.analysis3d`, :mod:`.analysis` picks one.

The peak state starts from the rest state: friction slip in the peak state is measured from
the rest configuration, and the micromotion is the tangential relative displacement between
rest and peak (spec §2, §5.5).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import attrs
import numpy as np

from hipstab.science.stimuli import volumetric

from hipstab.engines.contact.condensed import Condensation
from hipstab.engines.contact.solver import ContactState, solve_contact
from hipstab.engines.fem.assembly import stiffness
from hipstab.engines.fem.recovery import NodalRecovery, rotate
from .protocol import GlobalGeometry
from .result import GlobalResult, StateResult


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


CONTINUATION = (0.5, 0.75, 0.9, 1.0)
"""Load fractions of the retry of a failed peak state (:func:`_continued`)."""


def continue_load(system, f, g0, f_eff, area, rest, start, lam_from: float, lam_to: float,
                  max_slip: float, confirm: bool, on_state: Callable | None = None):
    """Solve at the loads (λ_from + c (λ_to − λ_from)) · f for c in :data:`CONTINUATION`,
    each started from the previous state's forces (the first from ``start``, the state at
    λ_from), slip measured from ``rest``: the same one-step problem, a closer starting point.
    ``on_state(λ, state)`` sees every state and may stop the path by returning True. Returns
    the last state solved (a failed one ends the path)."""
    cur = start
    for c in CONTINUATION:
        lam = lam_from + c * (lam_to - lam_from)
        cur = solve_contact(system, lam * f, g0, f_eff, area, u_ref=rest.u, lam0=cur.force_n,
                            z0=-cur.force_t, alpha0=cur.rigid, max_slip=max_slip, confirm=confirm)
        if (on_state is not None and on_state(lam, cur)) or not cur.converged:
            break
    return cur


def _continued(system, f, g0, f_eff, area, rest, max_slip, failed, account, timings):
    """The peak state again, when its Newton iteration from the rest state failed: the same
    problem (slip measured from rest, the whole load), reached by :func:`continue_load` from
    the rest state. Newton's iteration from rest can end in a false "friction capacity
    exceeded" where equilibrium exists (Table 7 case 7, bone stem: from rest no equilibrium at
    1.0 and 1.1 × the load, but at 0.9 and 2.0; from the 0.9 state Newton and the reference
    solver both converge at 1.0, max slip 0.043 mm). Returns the 1.0 state, or ``failed``
    when a fraction fails."""
    timings["peak_continuation"] = 1

    def seen(lam, state):
        account(state)
        timings["newton_peak"] = timings.get("newton_peak", 0) + state.iterations

    cur = continue_load(system, f, g0, f_eff, area, rest, rest, 0.0, 1.0, max_slip, True, seen)
    return cur if cur.converged else failed


def two_state_analysis_2d(geometry: GlobalGeometry, f_eff, interference, loads: np.ndarray,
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
        Peak-state external nodal forces (N_nodes, 2) in N, e.g. ``model.loads(geometry, ...)``.
    max_slip
        Slip (mm) in either state beyond which the fixation counts as failed.
    stimulus
        S(strain_amplitude, stress_amplitude, factor), the hook signature of
        ``hipstab_stimulus_functions``; default λ·|tr Δε|.
    n_increments
        Load increments from rest to peak (friction is path dependent; 1 = one step).
    compiled
        False: assemble by numpy and condense by SuperLU (``Condensation(method="lu")``), so
        that no compiled kernel is loaded. numba's one-time load of compiled code (≈ 0.5 s
        per process) outweighs the ≈ 30 ms they save in one analysis: a process that solves
        once (``hipstab analyze``) passes False; the same states to the solver's tolerance.
    warm
        None: the 2-D Newton starts from the rest state (its stick predictor makes a warm
        start unnecessary); anything else is a ``ValueError``.
    """
    if warm is not None:
        raise ValueError("two_state_analysis: a warm start is for 3-D geometries only (2-D takes none)")
    t0 = time.perf_counter()
    m = len(geometry.interface)
    f_eff = np.broadcast_to(np.asarray(f_eff, float), (m,)).copy()
    delta = np.broadcast_to(np.asarray(interference, float), (m,)).copy()
    E, nu = geometry.element_materials()
    K = stiffness(geometry.mesh, E, nu, geometry.axisymmetric, compiled=compiled)
    t_asm = time.perf_counter() - t0
    pairs = geometry.interface.pairs
    n = K.shape[0]
    nan = np.full(m, np.nan)
    timings = {"assembly_s": t_asm, "factorisation_s": 0.0, "contact_s": 0.0, "contact_iterations": 0}

    def finish(ok, reason, rest, peak):
        if rest is not None and peak is not None:
            mm = np.abs(peak.contact.slip)
            sx, sy = peak.sigma_t - rest.sigma_t, peak.sigma_n - rest.sigma_n
            de, dsig = peak.strain - rest.strain, peak.stress - rest.stress
            stim = {}
            for k, s in geometry.surfaces.items():
                e, sg = stimulus_components(de[s.nodes], dsig[s.nodes], geometry.axisymmetric)
                stim[k] = np.asarray(stimulus(e, sg, stimulus_factor), float)
        else:
            mm, sx, sy = nan, nan, nan
            stim = {k: np.full(len(s.nodes), np.nan) for k, s in geometry.surfaces.items()}
        timings["total_s"] = time.perf_counter() - t0
        return GlobalResult(equilibrium=ok, reason=reason, rest=rest, peak=peak, micromotion=mm,
                            sigma_x=sx, sigma_y=sy, stimulus=stim, f_eff=f_eff, interference=delta,
                            timings=dict(timings))

    def account(c: ContactState):
        timings["contact_s"] += c.timings["contact_s"]
        timings["contact_iterations"] += c.iterations

    t1 = time.perf_counter()
    system = Condensation(K, geometry.fixed_dofs, pairs, geometry.mesh.nodes,
                          method="auto" if compiled else "lu")
    timings["factorisation_s"] = time.perf_counter() - t1
    rest_c = solve_contact(system, np.zeros(n), -delta, f_eff, pairs.area, max_slip=max_slip)
    account(rest_c)
    timings["newton_rest"] = rest_c.iterations
    recover = NodalRecovery(geometry.mesh, E, nu, geometry.axisymmetric, geometry.mesh.region_mask("bone"))
    if not rest_c.converged:
        return finish(False, "rest state: " + rest_c.reason, _state(geometry, rest_c, recover), None)
    rest = _state(geometry, rest_c, recover)
    f = np.asarray(loads, float).ravel()
    cur = rest_c
    for k in range(1, n_increments + 1):
        cur = solve_contact(system, f * k / n_increments, -delta, f_eff, pairs.area,
                            u_ref=cur.u, lam0=cur.force_n, z0=-cur.force_t, alpha0=cur.rigid,
                            max_slip=max_slip)
        account(cur)
        timings["newton_peak"] = timings.get("newton_peak", 0) + cur.iterations
        if not cur.converged and n_increments == 1:
            cur = _continued(system, f, -delta, f_eff, pairs.area, rest_c, max_slip, cur, account, timings)
        if not cur.converged:
            return finish(False, "peak state: " + cur.reason, rest, _state(geometry, cur, recover))
    peak_c = attrs.evolve(cur, slip=pairs.operators(n)[1] @ (cur.u - rest_c.u))
    if np.abs(peak_c.slip).max(initial=0.0) > max_slip:
        return finish(False, f"peak state: slip exceeds max_slip {max_slip} mm", rest,
                      _state(geometry, peak_c, recover))
    return finish(True, "equilibrium", rest, _state(geometry, peak_c, recover))
