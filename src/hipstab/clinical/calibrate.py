"""Calendar time from a cohort: months_per_T by weighted least squares (docs/clinical.md).

The model's per-cent change per Gruen zone is a curve p_z(t) in remodeling time T (one run:
:func:`hipstab.feedback.outputs.summary.gruen_series`, linear between rows, 0 at t = 0).
A cohort gives values y_i of zone z_i at m_i months with uncertainty σ_i
(:attr:`~hipstab.clinical.cohort.CohortPoint.sigma`). With c = months_per_T the prediction
is p_{z_i}(m_i / c): changing c only re-samples the curve, so the fit needs no re-run.

    χ²(c) = Σ ((p_{z_i}(m_i / c) − y_i) / σ_i)²

is minimised over c in the bounds the run gives, both stated in the result:

- c ≥ c_min = max m_i / t_end: the run's end covers the cohort's last time (beyond it the
  model says nothing);
- c ≤ c_max = min m_i / t_1, t_1 the run's first step: the cohort's first time falls at or
  after it (below it the curve is only the straight line from 0 to the first row, no model).

The search is a logarithmic grid over [c_min, c_max] refined by bounded Brent minimisation in
the best grid cell. The confidence interval is the profile-likelihood one: the c with
χ²(c) ≤ χ²_min + q · s², q the χ²(1) quantile of ``level`` and s² = max(1, χ²_min / (N − 1))
the misfit scale (a model that misses the data by more than σ widens its interval instead of
claiming a precision the residuals deny). The fit is *identifiable* only when the minimum lies
inside the bounds and the interval ends inside them; otherwise :attr:`Fit.at_bound`, the
``ci_*_at_bound`` flags and :attr:`Fit.reason` say which bound decides it (an interval end at
a bound is reported as that bound: ``ci_low`` the lower bound, ``ci_high`` None).
"""

from __future__ import annotations

import attrs
import numpy as np
from scipy import optimize, stats

from hipstab.feedback.gruen import pct_at

from .cohort import DEXA_PRECISION_PCT, Cohort

GRID = 2000
"""Grid points of the search over [c_min, c_max] (logarithmic)."""


@attrs.frozen
class Fit:
    """A fitted months_per_T (months per T) with its interval, the misfit and whether the data
    determine it (``identifiable``; ``reason`` says why not)."""

    value: float
    ci_low: float
    ci_high: float | None
    level: float
    chi2: float
    n_points: int
    scale: float
    bounds: tuple[float, float]
    ci_low_at_bound: bool
    ci_high_at_bound: bool = False
    at_bound: str | None = None
    bounds_basis: str = ""
    reason: str | None = None

    @property
    def identifiable(self) -> bool:
        """The minimum and both interval ends lie inside the bounds."""
        return self.at_bound is None and not self.ci_low_at_bound and not self.ci_high_at_bound

    def as_json(self) -> dict:
        return {"value": self.value, "ci_low": self.ci_low, "ci_high": self.ci_high,
                "level": self.level, "chi2": self.chi2, "points": self.n_points,
                "misfit_scale": self.scale, "identifiable": self.identifiable,
                "at_bound": self.at_bound, "ci_low_at_bound": self.ci_low_at_bound,
                "ci_high_at_bound": self.ci_high_at_bound, "reason": self.reason,
                "bounds": list(self.bounds), "bounds_basis": self.bounds_basis,
                "search_bounds": list(self.bounds), "ci_low_at_search_bound": self.ci_low_at_bound}

    def verdict(self) -> str:
        """One line: identifiable, or which bound decides the value and why."""
        return "identifiable" if self.identifiable else f"not identifiable: {self.reason}"


def predict(time: np.ndarray, pct: np.ndarray, months_per_T: float, zone, months) -> np.ndarray:
    """Model per-cent change of ``zone`` (int array) at ``months`` for a calibration
    ``months_per_T`` (NaN beyond the run or in a zone without bone)."""
    zone, months = np.asarray(zone, int), np.asarray(months, float)
    rows = pct_at(time, pct, months / months_per_T)
    return rows[np.arange(len(zone)), zone - 1]


def chi2(time, pct, months_per_T: float, zone, months, y, sigma) -> float:
    r = (predict(time, pct, months_per_T, zone, months) - y) / sigma
    return float(np.sum(r * r)) if np.isfinite(r).all() else np.inf


def bounds(time: np.ndarray, months: np.ndarray) -> tuple[float, float, str]:
    """(c_min, c_max, what they are) for a run's ``time`` rows (T) and cohort ``months``
    (module docstring); ValueError when no months_per_T maps all months into [t_1, t_end]."""
    positive = time[time > 0]
    if len(positive) == 0:
        raise ValueError("the run has no remodeling time to map the cohort's months onto")
    t1, t_end = float(positive[0]), float(positive[-1])
    m_lo, m_hi = float(months.min()), float(months.max())
    lo, hi = m_hi / t_end, m_lo / t1
    if not hi > lo * (1 + 1e-9):
        raise ValueError(f"no months_per_T maps the cohort's months {m_lo:g}-{m_hi:g} into the run's "
                         f"resolved times [{t1:.4g}, {t_end:.4g}] T (first step to end): the run's "
                         f"steps are too coarse or it is too short for the cohort's time span")
    basis = (f"lower: the cohort's last time ({m_hi:g} months) at the run's end ({t_end:.4g} T); "
             f"upper: its first time ({m_lo:g} months) at the run's first step ({t1:.4g} T)")
    return lo, hi, basis


def chi2_grid(time, pct, grid, zone, months, y, sigma) -> np.ndarray:
    """:func:`chi2` at every months_per_T of ``grid`` at once (inf where a point lies beyond
    the run)."""
    t = np.concatenate([[0.0], time])
    out = np.zeros(len(grid))
    for z in np.unique(zone):
        on = zone == z
        p = np.concatenate([[0.0], pct[:, z - 1]])
        q = months[on][None, :] / np.asarray(grid, float)[:, None]
        r = (np.interp(q, t, p) - y[on]) / sigma[on]
        r[q > time[-1]] = np.inf
        out += np.sum(r * r, axis=1)
    return out


def fit_months_per_T(time: np.ndarray, pct: np.ndarray, cohort: Cohort, level: float = 0.95) -> Fit:
    """The weighted least-squares months_per_T of ``cohort`` against the model curve (``time``
    (n,) in T, ``pct`` (n, 7)) within :func:`bounds`; ValueError when the run has no bone in a
    cohort zone or its times cannot hold the cohort's."""
    zone, months, y, sigma = cohort.arrays()
    time, pct = np.asarray(time, float), np.asarray(pct, float)
    empty = sorted({int(z) for z in zone if not np.isfinite(pct[:, z - 1]).all()})
    if empty:
        raise ValueError(f"the model has no bone in Gruen zone(s) {', '.join(map(str, empty))} "
                         "(an axisymmetric model has zones 1-4): select zones with --zone")
    lo, hi, basis = bounds(time, months)
    grid = np.geomspace(lo, hi, GRID)
    grid[0], grid[-1] = lo, hi
    f = lambda c: chi2(time, pct, c, zone, months, y, sigma)
    values = chi2_grid(time, pct, grid, zone, months, y, sigma)
    k = int(np.argmin(values))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, GRID - 1)]
    res = optimize.minimize_scalar(lambda u: f(np.exp(u)), bounds=(np.log(a), np.log(b)),
                                   method="bounded", options={"xatol": 1e-10})
    best, c2 = (float(np.exp(res.x)), float(res.fun)) if res.fun <= values[k] else (float(grid[k]), float(values[k]))
    at_bound = None
    for edge, name in ((lo, "lower"), (hi, "upper")):
        if abs(np.log(best / edge)) < 1e-6 or f(edge) <= c2:
            best, c2, at_bound = float(edge), float(f(edge)), name
            break
    n = len(y)
    scale = max(1.0, c2 / (n - 1)) if n > 1 else 1.0
    limit = c2 + float(stats.chi2.ppf(level, 1)) * scale
    g = lambda c: f(c) - limit
    below = values <= limit
    i = j = min(int(np.searchsorted(grid, best)), GRID - 1)
    while i > 0 and below[i - 1]:
        i -= 1
    while j < GRID - 1 and below[j + 1]:
        j += 1
    low_at_bound = i == 0 and g(lo) <= 0
    high_at_bound = j == GRID - 1 and g(hi) <= 0
    ci_low = lo if low_at_bound else _edge(g, grid[max(i - 1, 0)], min(grid[i], best))
    ci_high = None if high_at_bound else _edge(g, max(grid[j], best), grid[min(j + 1, GRID - 1)])
    reasons = []
    if at_bound == "lower":
        reasons.append("the best fit is at the lower bound (the cohort's last time at the run's "
                       "end): the model's change stays short of the data however the run is "
                       "stretched over the cohort's time span")
    elif at_bound == "upper":
        reasons.append("the best fit is at the upper bound (the cohort's first time at the run's "
                       "first step): the data ask for less change than the run's first step makes")
    if low_at_bound and at_bound != "lower":
        reasons.append("the interval reaches the lower bound")
    if high_at_bound and at_bound != "upper":
        reasons.append("the interval reaches the upper bound (unbounded: smaller changes fit "
                       "as well)")
    return Fit(best, float(ci_low), None if ci_high is None else float(ci_high), level, c2, n, scale,
               (lo, hi), bool(low_at_bound), bool(high_at_bound), at_bound, basis,
               "; ".join(reasons) or None)


def _edge(g, a: float, b: float) -> float:
    """Where g changes sign between a and b (the nearer end if it does not)."""
    ga, gb = g(a), g(b)
    if np.isfinite(ga) and np.isfinite(gb) and ga * gb < 0:
        return float(optimize.brentq(g, a, b, xtol=1e-12 * max(a, 1e-300), rtol=1e-10))
    return float(a if abs(ga) < abs(gb) else b)


def residuals(time, pct, months_per_T: float, cohort: Cohort, fitted_zones=None) -> list[dict]:
    """Per cohort point: zone, months, observed and predicted per cent, residual (predicted −
    observed), σ and what it is, whether the point was fitted and whether the residual lies
    within DEXA's precision of the zone (:data:`~hipstab.clinical.cohort.DEXA_PRECISION_PCT`)."""
    out = []
    for p in cohort.points:
        pred = float(predict(time, pct, months_per_T, [p.zone], [p.months])[0])
        ok = np.isfinite(pred)
        r = pred - p.pct if ok else None
        out.append({"zone": p.zone, "months": p.months, "observed_pct": p.pct,
                    "predicted_pct": pred if ok else None, "residual_pct": r,
                    "sigma_pct": p.sigma, "sigma_basis": p.sigma_basis,
                    "fitted": not fitted_zones or p.zone in fitted_zones,
                    "within_dexa_precision": None if r is None else bool(abs(r) <= DEXA_PRECISION_PCT[p.zone]),
                    "source": p.source})
    return out
