"""Load capacity: the largest multiple of the peak load the interface still carries.

The capacity of a configuration (geometry, f_eff, interference) is the load factor λ* such
that the two-state analysis (:func:`~hipstab.globalmodel.analysis.two_state_analysis`)
with ``λ · loads`` finds
equilibrium for λ < λ* and not above. It is found by bracketing (doubling from λ = 1, or
halving below it) and bisection to a relative tolerance; the rest state does not depend on
λ. λ* < 1 means the configuration fails under its own peak load.

This is the limit the contact solver enforces (Coulomb f_eff·P per pair, with P the
pressure under the load, plus ``max_slip``), unlike Σ S_max·A, which adds up the rest-state
shear capacities of all sites as if they all reached them together and in one direction.

>>> import numpy as np
>>> bracket_and_bisect(lambda lam: lam < 2.7, lam_max=64.0, rtol=1e-3)[0]  # doctest: +ELLIPSIS
2.69...
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hipstab.engines.contact.driver import solve
from hipstab.engines.contact.problem import Options, Problem, Start

from .analysis import kind_of
from .two_state import continue_load

LAMBDA_MAX = 64.0
"""Largest load factor tried; a configuration carrying more reports LAMBDA_MAX."""
RTOL = 0.01
"""Relative width of the final bisection bracket."""


HINT_STEP = 0.1
"""With a hint, the first bracket is [hint, hint·(1 + HINT_STEP)] (or below), widened ×2 until
it holds the limit."""


def bracket_and_bisect(ok: Callable[[float], bool], *, lam_max: float = LAMBDA_MAX,
                       rtol: float = RTOL, known_one: bool | None = None,
                       hint: float | None = None) -> tuple[float, int]:
    """Largest λ in (0, lam_max] with ``ok(λ)`` (assumed monotone); (λ, calls made).

    Returns the lower end of the final bracket (a λ that was shown to carry), 0.0 when even
    λ = lam_max·2⁻²⁰ fails, ``lam_max`` when that carries. ``known_one`` skips the call
    at λ = 1 when its outcome is already known. ``hint`` (e.g. the λ* of a nearby
    configuration) starts the bracket there instead of at 1: about half the calls when the
    limit is within a few per cent of it; any hint gives a λ within the same ``rtol``.

    >>> bracket_and_bisect(lambda lam: lam < 27.3, hint=26.0)
    (27.1..., 6)
    """
    calls = 0

    def test(lam):
        nonlocal calls
        calls += 1
        return ok(lam)

    if hint is not None and np.isfinite(hint) and 0.0 < hint < lam_max:
        step = 1.0 + HINT_STEP
        if test(hint):
            lo, hi = hint, None
            while hi is None and lo < lam_max:
                trial = min(lo * step, lam_max)
                if test(trial):
                    lo = trial
                    step *= step
                else:
                    hi = trial
            if hi is None:
                return lam_max, calls
        else:
            lo, hi = None, hint
            for _ in range(40):
                trial = hi / step
                if test(trial):
                    lo = trial
                    break
                hi, step = trial, step * step
            if lo is None:
                return 0.0, calls
        return _bisect(test, lo, hi, rtol), calls
    one = test(1.0) if known_one is None else known_one
    if one:
        lo, hi = 1.0, None
        while lo < lam_max:
            trial = min(2.0 * lo, lam_max)
            if test(trial):
                lo = trial
            else:
                hi = trial
                break
        if hi is None:
            return lam_max, calls
    else:
        lo, hi = None, 1.0
        for _ in range(20):
            trial = 0.5 * hi
            if test(trial):
                lo = trial
                break
            hi = trial
        if lo is None:
            return 0.0, calls
    return _bisect(test, lo, hi, rtol), calls


def _bisect(test, lo: float, hi: float, rtol: float) -> float:
    """Halve the bracket [lo, hi] (lo carries, hi does not) to width rtol·lo; its lower end."""
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        if test(mid):
            lo = mid
        else:
            hi = mid
    return lo


def load_capacity_factor(geometry, f_eff, interference, loads: np.ndarray, *,
                         max_slip: float = 1.0, known_one: bool | None = None,
                         lam_max: float = LAMBDA_MAX, rtol: float = RTOL,
                         warm: bool = False, hint: float | None = None) -> dict:
    """λ* of one configuration (see the module docstring).

    Parameters as :func:`two_state_analysis` (f_eff per pair, interference δ in mm, loads
    the peak-state nodal forces in N). Each trial λ is the peak state of
    :func:`two_state_analysis` — one step from the rest state, slip measured from it,
    failure when the solver finds no equilibrium or the slip exceeds ``max_slip`` — on one
    factorisation of the geometry. With ``warm`` (continuation) a trial starts its Newton
    iteration from the forces of the largest λ shown to carry so far instead of the rest
    state's: the same problem, a closer starting point. Returns ``{"factor": λ*,
    "analyses": n, "bracket_rtol": rtol}``; λ* is dimensionless (a multiple of ``loads``).
    The trials of each mesh element are :data:`TRIALS`'.
    """
    mu, g0, f, (E, nu), pairs = _problem(geometry, f_eff, interference, loads)
    kind = kind_of(geometry)
    system = kind.condense(geometry, kind.stiffness(geometry, E, nu, True), True)
    problem = Problem(system, np.zeros_like(f), g0, mu, pairs.area)
    rest = solve(problem, Start(), Options(max_slip=max_slip))
    if not rest.converged:
        return {"factor": 0.0, "analyses": 1, "bracket_rtol": rtol}
    ok = TRIALS[geometry.mesh.element](problem, f, rest, max_slip, warm)
    lam, calls = bracket_and_bisect(ok, lam_max=lam_max, rtol=rtol, known_one=known_one, hint=hint)
    return {"factor": float(lam), "analyses": calls, "bracket_rtol": rtol}


def _trials_2d(problem: Problem, f: np.ndarray, rest, max_slip: float, warm: bool) -> Callable[[float], bool]:
    """Whether λ·f is carried, in 2-D: from the rest state by the Newton with its reference
    fallback; ``warm``: from the largest λ carried so far, without the fallback, then (a
    failed trial) along :func:`~.two_state.continue_load` from that λ — where a state that
    slips beyond ``max_slip`` decides (carrying is monotone in λ) — and only then with the
    fallback."""
    system, g0, mu, area = problem.system, problem.g0, problem.mu, problem.area
    T = system.pairs.operators(len(f))[1]
    best = {"lam": 0.0, "state": rest}

    def slip(state) -> float:
        return float(np.abs(T @ (state.u - rest.u)).max(initial=0.0))

    def carry(lam, state) -> bool:
        carried = state.converged and slip(state) <= max_slip
        if carried and lam > best["lam"]:
            best.update(lam=lam, state=state)
        return carried

    def ok(lam: float) -> bool:
        start = Start.of(best["state"] if warm else rest, rest.u)
        at = Problem(system, lam * f, g0, mu, area)
        cur = solve(at, start, Options(max_slip=max_slip, fallback=not warm))
        if warm and not cur.converged and not cur.slipped:
            verdict = {}

            def seen(lam_c, state):
                if state.slipped:
                    verdict["lam"] = lam_c
                elif state.converged:
                    carry(lam_c, state)
                return "lam" in verdict

            cur = continue_load(system, f, g0, mu, area, rest, best["state"], best["lam"], lam,
                                max_slip, False, seen)
            if "lam" in verdict:
                return False
            if not cur.converged:
                cur = solve(at, start, Options(max_slip=max_slip))
        return bool(carry(lam, cur))

    return ok


def _problem(geometry, f_eff, interference, loads):
    """(μ (m,), g0 (m,) = −δ, loads flat, (E, ν) per element, pairs) of a geometry's trials."""
    m = len(geometry.interface)
    mu = np.broadcast_to(np.asarray(f_eff, float), (m,)).copy()
    g0 = -np.broadcast_to(np.asarray(interference, float), (m,)).copy()
    return (mu, g0, np.asarray(loads, float).ravel(), geometry.element_materials(),
            geometry.interface.pairs)


def _trials_3d(problem: Problem, f: np.ndarray, rest, max_slip: float, warm: bool) -> Callable[[float], bool]:
    """Whether λ·f is carried, in 3-D: each trial the peak state of the isotropic-cone Newton
    from the rest state; the slip is the tangent-plane magnitude. ``warm`` starts a trial from
    the forces of the largest λ carried so far, without the elastic predictor (a converged
    loaded state: the push-out test's λ* in 8.7 s instead of 16.4 s, the same λ*). A trial the
    Newton does not solve counts as not carried, without the augmented-Lagrangian fallback (a
    trial above the capacity would run it to exhaustion: > 20 min for one λ* of the coarse
    femur at f_eff up to 24), and there is no load continuation in 3-D; so at high friction λ*
    is a lower bound."""
    system, g0, mu, area = problem.system, problem.g0, problem.mu, problem.area
    _, T1, T2 = system.pairs.operators(len(f))
    best = {"lam": 0.0, "state": rest}

    def ok(lam: float) -> bool:
        start = best["state"] if warm else rest
        cur = solve(Problem(system, lam * f, g0, mu, area), Start.of(start, rest.u, predictor=start is rest),
                    Options(max_slip=max_slip, fallback=False))
        du = cur.u - rest.u
        slip = float(np.hypot(T1 @ du, T2 @ du).max(initial=0.0))
        carried = bool(cur.converged and slip <= max_slip)
        if carried and lam > best["lam"]:
            best.update(lam=lam, state=cur)
        return carried

    return ok


TRIALS = {"quad8": _trials_2d, "tet10": _trials_3d}
"""The trial (is λ carried?) of each mesh element."""
