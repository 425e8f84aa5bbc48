"""Load capacity: the largest multiple of the peak load the interface still carries.

The capacity of a configuration (geometry, f_eff, interference) is the load factor λ* such
that :func:`~hipstab.core.globalmodel.analysis.two_state_analysis` with ``λ · loads`` finds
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

from .analysis import two_state_analysis

LAMBDA_MAX = 64.0
"""Largest load factor tried; a configuration carrying more reports LAMBDA_MAX."""
RTOL = 0.01
"""Relative width of the final bisection bracket."""


def bracket_and_bisect(ok: Callable[[float], bool], *, lam_max: float = LAMBDA_MAX,
                       rtol: float = RTOL, known_one: bool | None = None) -> tuple[float, int]:
    """Largest λ in (0, lam_max] with ``ok(λ)`` (assumed monotone); (λ, calls made).

    Returns the lower end of the final bracket (a λ that was shown to carry), 0.0 when even
    λ = lam_max·2⁻²⁰ fails, ``lam_max`` when that carries. ``known_one`` skips the call
    at λ = 1 when its outcome is already known.
    """
    calls = 0

    def test(lam):
        nonlocal calls
        calls += 1
        return ok(lam)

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
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        if test(mid):
            lo = mid
        else:
            hi = mid
    return lo, calls


def load_capacity_factor(geometry, f_eff, interference, loads: np.ndarray, *,
                         max_slip: float = 1.0, known_one: bool | None = None,
                         lam_max: float = LAMBDA_MAX, rtol: float = RTOL) -> dict:
    """λ* of one configuration (see the module docstring).

    Parameters as :func:`two_state_analysis` (f_eff per pair, interference δ in mm, loads
    the peak-state nodal forces in N). Returns ``{"factor": λ*, "analyses": n,
    "bracket_rtol": rtol}``; λ* is dimensionless (a multiple of ``loads``).
    """
    loads = np.asarray(loads, float)

    def ok(lam: float) -> bool:
        return bool(two_state_analysis(geometry, f_eff, interference, lam * loads,
                                       max_slip=max_slip).equilibrium)

    lam, calls = bracket_and_bisect(ok, lam_max=lam_max, rtol=rtol, known_one=known_one)
    return {"factor": float(lam), "analyses": calls, "bracket_rtol": rtol}
