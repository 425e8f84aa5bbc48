"""A joint fit of months_per_T and one remodeling-law parameter θ (``rate_K``, ``s0_minus``
or ``s0_plus``) by profile least squares over a few real runs (docs/clinical.md).

Each grid value θ_k is a run of the case with that value; its per-zone curve p_z(t; θ_k)
(:func:`hipstab.feedback.outputs.summary.gruen_series`, linear between rows) ends at t_k.
Between grid values the curves are interpolated in θ on the run's fraction s = t / t_k (the
union of the runs' rows, so each run's own curve is kept exactly), by scipy's monotone cubic
(PCHIP) in log θ (linear with two runs), and the end t(θ) by the same in log t: a family
of runs that differ only in their time scale (as K makes them) is then interpolated exactly. For
each θ the 1-D fit (:func:`hipstab.clinical.calibrate.fit_months_per_T`) gives χ²_min(θ): the
profile. θ̂ minimises it; the interval is where the profile stays within q · s² of its minimum
(q the χ²(1) quantile of ``level``, s² = max(1, χ²_min / (N − 2)) for two fitted parameters).
The fit is identifiable only when θ̂ and both interval ends lie inside the grid and the
months_per_T at θ̂ is identifiable; the profile is reported at every grid run and on the fine
interpolated grid.

K and months_per_T: the law is linear in K and every step limit of a run is a length, so a
run at K should be the run at K = 1 on a time axis divided by K, p_K(t) = p_1(K t), and χ²
then depends on months_per_T / K only: with database increments (whose local simulations scale
the same way) K's profile is flat and the fit says so (argued from the law's form, not measured
with database runs); a model with a rate that does not scale with K (e.g. closed-form interface
increments) tells them apart.
"""

from __future__ import annotations

import attrs
import numpy as np
from scipy import interpolate, optimize, stats

from hipstab.feedback.gruen import pct_at

from .calibrate import Fit, fit_months_per_T
from .cohort import Cohort

PARAMETERS = {"rate_K": "rate constant K (mm/T)", "s0_minus": "lazy zone lower threshold S0-",
              "s0_plus": "lazy zone upper threshold S0+"}
"""The ``[remodeling]`` keys a joint fit can take as θ, and what they are."""
ALIASES = {"K": "rate_K", "S0-": "s0_minus", "S0+": "s0_plus"}
FINE = 61
"""Points of the interpolated profile (logarithmic in θ between the grid's ends)."""


@attrs.frozen
class ProfileFit:
    """θ̂ with its interval, the months_per_T fit at θ̂ and the profile."""

    parameter: str
    value: float
    ci_low: float
    ci_high: float
    level: float
    chi2: float
    scale: float
    grid: tuple[float, ...]
    ci_low_at_bound: bool
    ci_high_at_bound: bool
    at_bound: str | None
    months: Fit
    profile_grid: tuple[dict, ...]
    profile_fine: tuple[dict, ...]
    reason: str | None

    @property
    def identifiable(self) -> bool:
        return (self.at_bound is None and not self.ci_low_at_bound and not self.ci_high_at_bound
                and self.months.identifiable)

    def as_json(self) -> dict:
        return {"parameter": self.parameter, "what": PARAMETERS[self.parameter], "value": self.value,
                "ci_low": self.ci_low, "ci_high": self.ci_high, "level": self.level, "chi2": self.chi2,
                "misfit_scale": self.scale, "identifiable": self.identifiable, "at_bound": self.at_bound,
                "ci_low_at_bound": self.ci_low_at_bound, "ci_high_at_bound": self.ci_high_at_bound,
                "reason": self.reason, "grid": list(self.grid), "profile": list(self.profile_grid),
                "profile_interpolated": list(self.profile_fine),
                "interval": "profile likelihood over the interpolated runs (docs/clinical.md); "
                            "ci_* at a grid end mean the interval reaches it"}


def parameter_name(text: str) -> str:
    """The ``[remodeling]`` key of ``text`` (an alias such as K allowed); ValueError otherwise."""
    name = ALIASES.get(text, text)
    if name not in PARAMETERS:
        raise ValueError(f"cannot fit {text!r} (known: months_per_T and one of "
                         f"{', '.join(list(PARAMETERS) + list(ALIASES))})")
    return name


def common_rows(series) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """(s, ends, curves): the union s of the runs' row times as fractions of each run's end
    (0 < s ≤ 1), the ends t_k (T) and each run's per-cent curve at s · t_k (exactly its
    piecewise-linear curve there). ``series``: [(time, pct)]."""
    ends = np.array([float(np.asarray(t)[-1]) for t, _ in series])
    s = np.unique(np.concatenate([np.asarray(t, float) / e for (t, _), e in zip(series, ends)] + [[1.0]]))
    s = s[(s > 0) & (s <= 1.0)]
    return s, ends, [pct_at(t, p, s * e) for (t, p), e in zip(series, ends)]


def interpolator(grid, ends, curves):
    """θ → (time (n,) in T, per-cent rows (n, 7)): the runs' curves and ends interpolated in
    log θ (module docstring); ``curves`` on the common fractions ``s`` of :func:`common_rows`."""
    x = np.log(np.asarray(grid, float))
    y = np.stack(curves)                          # (k, n, 7)
    if len(x) == 2:
        f = interpolate.interp1d(x, y, axis=0)
        e = interpolate.interp1d(x, np.log(ends))
    else:
        f = interpolate.PchipInterpolator(x, y, axis=0, extrapolate=False)
        e = interpolate.PchipInterpolator(x, np.log(ends), extrapolate=False)
    return lambda theta: (float(np.exp(e(np.log(theta)))), np.asarray(f(np.log(theta))))


def series_at(grid, series, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """(time (n,) in T, per-cent rows (n, 7)) of the interpolated run at ``theta``."""
    frac, ends, curves = common_rows(series)
    end, pct = interpolator(grid, ends, curves)(theta)
    return frac * end, pct


def fit_profile(parameter: str, grid, series, cohort: Cohort, level: float = 0.95) -> ProfileFit:
    """The joint fit (module docstring) from ``series`` [(time, pct)], the runs at ``grid``
    values of ``parameter`` (increasing, ≥ 2, > 0); ValueError if a candidate's run cannot hold
    the cohort (:func:`~hipstab.clinical.calibrate.bounds`)."""
    grid = np.asarray(grid, float)
    if len(grid) < 2 or not (np.diff(grid) > 0).all() or grid[0] <= 0:
        raise ValueError("the grid needs at least two increasing positive values")
    frac, ends, curves = common_rows(series)
    at = interpolator(grid, ends, curves)
    fits: dict[float, Fit] = {}

    def fit(theta: float) -> Fit:
        theta = float(min(max(theta, grid[0]), grid[-1]))
        if theta not in fits:
            end, pct = at(theta)
            fits[theta] = fit_months_per_T(frac * end, pct, cohort, level)
        return fits[theta]

    fine = np.geomspace(grid[0], grid[-1], FINE)
    fine = np.unique(np.concatenate([fine, grid]))
    chi = np.array([fit(t).chi2 for t in fine])
    k = int(np.argmin(chi))
    a, b = fine[max(k - 1, 0)], fine[min(k + 1, len(fine) - 1)]
    res = optimize.minimize_scalar(lambda u: fit(np.exp(u)).chi2, bounds=(np.log(a), np.log(b)),
                                   method="bounded", options={"xatol": 1e-8})
    best = float(np.exp(res.x)) if fit(np.exp(res.x)).chi2 <= chi[k] else float(fine[k])
    c2 = fit(best).chi2
    at_bound = None
    for edge, name in ((grid[0], "lower"), (grid[-1], "upper")):
        if abs(np.log(best / edge)) < 1e-6 or fit(edge).chi2 <= c2:
            best, c2, at_bound = float(edge), fit(edge).chi2, name
            break
    n = len(cohort.points)
    scale = max(1.0, c2 / (n - 2)) if n > 2 else 1.0
    limit = c2 + float(stats.chi2.ppf(level, 1)) * scale
    g = lambda t: fit(t).chi2 - limit
    inside = chi <= limit
    i = j = int(np.clip(np.searchsorted(fine, best), 0, len(fine) - 1))
    while i > 0 and inside[i - 1]:
        i -= 1
    while j < len(fine) - 1 and inside[j + 1]:
        j += 1
    low_at = i == 0 and g(grid[0]) <= 0
    high_at = j == len(fine) - 1 and g(grid[-1]) <= 0
    lo = float(grid[0]) if low_at else _edge(g, fine[max(i - 1, 0)], min(fine[i], best))
    hi = float(grid[-1]) if high_at else _edge(g, max(fine[j], best), fine[min(j + 1, len(fine) - 1)])
    reasons = []
    if np.ptp(chi) <= float(stats.chi2.ppf(level, 1)) * scale:
        reasons.append(f"the profile is flat over the grid (χ² varies by {np.ptp(chi):.3g}, less "
                       f"than the interval's {float(stats.chi2.ppf(level, 1)) * scale:.3g}): the "
                       f"cohort does not tell {parameter} values apart"
                       + (", as K and months_per_T enter only as months_per_T/K" if parameter == "rate_K" else ""))
    elif at_bound:
        reasons.append(f"the best {parameter} is at the grid's {at_bound} end: widen the grid")
    elif low_at or high_at:
        reasons.append("the interval reaches the grid's " + " and ".join(
            e for e, f in (("lower end", low_at), ("upper end", high_at)) if f))
    months = fit(best)
    if not months.identifiable:
        reasons.append(f"months_per_T at {parameter} = {best:.4g}: {months.reason}")
    row = lambda t: {"value": float(t), "months_per_T": fit(t).value, "chi2": fit(t).chi2}
    return ProfileFit(parameter, best, lo, hi, level, c2, scale, tuple(float(x) for x in grid),
                      bool(low_at), bool(high_at), at_bound, months,
                      tuple(row(t) for t in grid), tuple(row(t) for t in fine), "; ".join(reasons) or None)


def _edge(g, a: float, b: float) -> float:
    """Where g changes sign between a and b (the nearer end if it does not)."""
    ga, gb = g(a), g(b)
    if np.isfinite(ga) and np.isfinite(gb) and ga * gb < 0:
        return float(optimize.brentq(g, a, b, xtol=1e-10 * a, rtol=1e-8))
    return float(a if abs(ga) < abs(gb) else b)
