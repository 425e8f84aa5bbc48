"""The two-state analysis, written once: rest (interference only) and peak (interference +
load) of any global geometry, by the pieces its dimension supplies (:class:`AnalysisKind`:
:data:`.analysis2d.PLANE`, :data:`.analysis3d.SOLID`).

The peak state starts from the rest state: friction slip in the peak state is measured from
the rest configuration, and the micromotion is the tangential relative displacement between
rest and peak (spec §2, §5.5). The contact problems go to the contact driver, which solves
them by the law the interface pairs name (2-D Coulomb, 3-D isotropic cone).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import attrs
import numpy as np

from hipstab.engines.contact.driver import solve
from hipstab.engines.contact.problem import Options, Problem, Start

from .protocol import GlobalGeometry
from .result import GlobalResult

WARM_MAX_NEWTON = 40
"""Newton steps a warm-started state may take before the analysis solves it from scratch."""
CONTINUATION = (0.5, 0.75, 0.9, 1.0)
"""Load fractions of the retry of a failed peak state (:func:`continued`)."""


@attrs.frozen
class AnalysisKind:
    """What a two-state analysis needs of one dimension."""

    stimulus_form: Callable
    """stimulus → the form the kind's :attr:`stimuli` calls (``ValueError`` for none)."""
    stiffness: Callable
    """(geometry, E, ν, compiled) → the global stiffness."""
    condense: Callable
    """(geometry, K, compiled) → the :class:`~hipstab.engines.contact.condensed.Condensation`."""
    recovery: Callable
    """(geometry, E, ν) → a function of a contact state giving the state's result (stresses,
    interface tractions)."""
    stimuli: Callable
    """(geometry, rest, peak, stimulus form, factor) → S per remodeling surface point."""
    micromotion: Callable
    """A peak contact state's slip from rest → its magnitude per pair (mm)."""
    peak_slip: Callable
    """(pairs, n_dofs, du) → the slip from rest per pair of a displacement change du."""
    continuation: bool
    """Whether a failed one-step peak state is retried along :func:`continued`."""
    warm_starts: bool
    """Whether the analysis takes a warm start (the previous iteration's forces)."""


def continue_load(system, f, g0, f_eff, area, rest, start, lam_from: float, lam_to: float,
                  max_slip: float, confirm: bool, on_state: Callable | None = None):
    """Solve at the loads (λ_from + c (λ_to − λ_from)) · f for c in :data:`CONTINUATION`,
    each started from the previous state's forces (the first from ``start``, the state at
    λ_from), slip measured from ``rest``: the same one-step problem, a closer starting point.
    ``confirm``: the contact law's fallback decides a state its Newton does not solve.
    ``on_state(λ, state)`` sees every state and may stop the path by returning True. Returns
    the last state solved (a failed one ends the path)."""
    cur = start
    for c in CONTINUATION:
        lam = lam_from + c * (lam_to - lam_from)
        cur = solve(Problem(system, lam * f, g0, f_eff, area), Start.of(cur, rest.u),
                    Options(max_slip=max_slip, fallback=confirm))
        if (on_state is not None and on_state(lam, cur)) or not cur.converged:
            break
    return cur


def continued(system, f, g0, f_eff, area, rest, max_slip, failed, account, timings):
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


def two_state(kind: AnalysisKind, geometry: GlobalGeometry, f_eff, interference, loads: np.ndarray,
              max_slip: float = 1.0, stimulus_factor: float = 1.0, stimulus: Callable | None = None,
              n_increments: int = 1, compiled: bool = True, warm=None) -> GlobalResult:
    """Rest and peak states of one geometry (the arguments of
    :func:`~.analysis.two_state_analysis`) by ``kind``'s pieces.

    ``warm`` (a kind that takes one, :class:`~.analysis3d.WarmStart`): the rest state's Newton,
    and the peak state's with one load increment, start from these forces without the elastic
    predictor; a warm solve that does not converge within :data:`WARM_MAX_NEWTON` steps is
    redone from scratch (so ``warm`` changes the path, never the verdict). Timings
    ``warm_rest`` / ``warm_peak`` say which warm solves were kept.
    """
    if warm is not None and not kind.warm_starts:
        raise ValueError("two_state_analysis: a warm start is for 3-D geometries only (2-D takes none)")
    form = kind.stimulus_form(stimulus)
    t0 = time.perf_counter()
    m = len(geometry.interface)
    pairs = geometry.interface.pairs
    f_eff = np.broadcast_to(np.asarray(f_eff, float), (m,)).copy()
    delta = np.broadcast_to(np.asarray(interference, float), (m,)).copy()
    E, nu = geometry.element_materials()
    K = kind.stiffness(geometry, E, nu, compiled)
    timings = {"assembly_s": time.perf_counter() - t0, "factorisation_s": 0.0, "contact_s": 0.0,
               "contact_iterations": 0}
    nan = np.full(m, np.nan)

    def finish(ok, reason, rest, peak):
        if rest is not None and peak is not None:
            mm = kind.micromotion(peak.contact.slip)
            sx, sy = peak.sigma_t - rest.sigma_t, peak.sigma_n - rest.sigma_n
            stim = kind.stimuli(geometry, rest, peak, form, stimulus_factor)
        else:
            mm, sx, sy = nan, nan, nan
            stim = {k: np.full(len(s.points), np.nan) for k, s in geometry.surfaces.items()}
        timings["total_s"] = time.perf_counter() - t0
        return GlobalResult(equilibrium=ok, reason=reason, rest=rest, peak=peak, micromotion=mm,
                            sigma_x=sx, sigma_y=sy, stimulus=stim, f_eff=f_eff, interference=delta,
                            timings=dict(timings))

    def account(c):
        timings["contact_s"] += c.timings["contact_s"]
        timings["contact_iterations"] += c.iterations

    t1 = time.perf_counter()
    system = kind.condense(geometry, K, compiled)
    timings["factorisation_s"] = time.perf_counter() - t1
    n = system.n
    recover = kind.recovery(geometry, E, nu)

    def state(which: str, f: np.ndarray, start: Start):
        """The state at loads f from ``start``, from ``warm`` first where it applies; the
        Newton steps and the time of both tries are counted."""
        problem = Problem(system, f, -delta, f_eff, pairs.area)
        steps, secs = 0, 0.0
        if (warm is not None and len(warm.rest_force_n) == m
                and (which == "rest" or n_increments == 1)):   # (a remeshed interface: cold)
            c = solve(problem, attrs.evolve(warm.start(which), u_ref=start.u_ref),
                      Options(max_slip=max_slip, max_newton=WARM_MAX_NEWTON, fallback=False))
            timings[f"warm_{which}"] = int(c.converged)
            if c.converged:
                return c, c.iterations, c.timings["contact_s"]
            steps, secs = c.iterations, c.timings["contact_s"]
        c = solve(problem, start, Options(max_slip=max_slip))
        return c, steps + c.iterations, secs + c.timings["contact_s"]

    rest_c, steps, secs = state("rest", np.zeros(n), Start())
    timings["contact_s"] += secs
    timings["contact_iterations"] += steps
    timings["newton_rest"] = steps
    if not rest_c.converged:
        return finish(False, "rest state: " + rest_c.reason, recover(rest_c), None)
    rest = recover(rest_c)
    f = np.asarray(loads, float).ravel()
    cur = rest_c
    for k in range(1, n_increments + 1):
        cur, steps, secs = state("peak", f * k / n_increments, Start.of(cur, cur.u))
        timings["contact_s"] += secs
        timings["contact_iterations"] += steps
        timings["newton_peak"] = timings.get("newton_peak", 0) + steps
        if not cur.converged and n_increments == 1 and kind.continuation:
            cur = continued(system, f, -delta, f_eff, pairs.area, rest_c, max_slip, cur, account, timings)
        if not cur.converged:
            return finish(False, "peak state: " + cur.reason, rest, recover(cur))
    peak_c = attrs.evolve(cur, slip=kind.peak_slip(pairs, n, cur.u - rest_c.u))
    if kind.micromotion(peak_c.slip).max(initial=0.0) > max_slip:
        return finish(False, f"peak state: slip exceeds max_slip {max_slip} mm", rest, recover(peak_c))
    return finish(True, "equilibrium", rest, recover(peak_c))
