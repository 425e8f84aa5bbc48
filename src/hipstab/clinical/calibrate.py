"""Calendar time from a cohort: months_per_T by weighted least squares (docs/clinical.md).

The model's per-cent change per Gruen zone is a curve p_z(t) in remodeling time T (one run:
:func:`hipstab.feedback.outputs.summary.gruen_series`, linear between rows, 0 at t = 0).
A cohort gives values y_i of zone z_i at m_i months with uncertainty σ_i
(:attr:`~hipstab.clinical.cohort.CohortPoint.sigma`). With c = months_per_T the prediction
is p_{z_i}(m_i / c): changing c only re-samples the curve, so the fit needs no re-run.

    χ²(c) = Σ ((p_{z_i}(m_i / c) − y_i) / σ_i)²

is minimised over c ≥ c_min = max m_i / t_end (every cohort time inside the run) on a
logarithmic grid up to :data:`SPAN` · c_min, refined by bounded Brent minimisation in the best
grid cell. The confidence interval is the profile-likelihood one: the c with
χ²(c) ≤ χ²_min + q · s², q the χ²(1) quantile of ``level`` and s² = max(1, χ²_min / (N − 1))
the misfit scale (a model that misses the data by more than σ widens its interval instead of
claiming a precision the residuals deny). An end of the interval that reaches a bound of the
search is reported as that bound (``ci_low``, marked) or as None (``ci_high``: unbounded).
"""

from __future__ import annotations

import attrs
import numpy as np
from scipy import optimize, stats

from hipstab.feedback.gruen import pct_at

from .cohort import DEXA_PRECISION_PCT, Cohort

SPAN = 1.0e4
"""The search covers months_per_T in [c_min, SPAN · c_min]."""
GRID = 2000


@attrs.frozen
class Fit:
    """A fitted months_per_T (months per T) with its interval and the misfit."""

    value: float
    ci_low: float
    ci_high: float | None
    level: float
    chi2: float
    n_points: int
    scale: float
    bounds: tuple[float, float]
    ci_low_at_bound: bool

    def as_json(self) -> dict:
        return {"value": self.value, "ci_low": self.ci_low, "ci_high": self.ci_high,
                "level": self.level, "chi2": self.chi2, "points": self.n_points,
                "misfit_scale": self.scale, "search_bounds": list(self.bounds),
                "ci_low_at_search_bound": self.ci_low_at_bound}


def predict(time: np.ndarray, pct: np.ndarray, months_per_T: float, zone, months) -> np.ndarray:
    """Model per-cent change of ``zone`` (int array) at ``months`` for a calibration
    ``months_per_T`` (NaN beyond the run or in a zone without bone)."""
    zone, months = np.asarray(zone, int), np.asarray(months, float)
    rows = pct_at(time, pct, months / months_per_T)
    return rows[np.arange(len(zone)), zone - 1]


def chi2(time, pct, months_per_T: float, zone, months, y, sigma) -> float:
    r = (predict(time, pct, months_per_T, zone, months) - y) / sigma
    return float(np.sum(r * r)) if np.isfinite(r).all() else np.inf


def fit_months_per_T(time: np.ndarray, pct: np.ndarray, cohort: Cohort, level: float = 0.95) -> Fit:
    """The weighted least-squares months_per_T of ``cohort`` against the model curve (``time``
    (n,) in T, ``pct`` (n, 7)); ValueError when the run has no bone in a cohort zone or no
    time to map the cohort onto."""
    zone, months, y, sigma = cohort.arrays()
    time, pct = np.asarray(time, float), np.asarray(pct, float)
    if len(time) == 0 or time[-1] <= 0:
        raise ValueError("the run has no remodeling time to map the cohort's months onto")
    empty = sorted({int(z) for z in zone if not np.isfinite(pct[:, z - 1]).all()})
    if empty:
        raise ValueError(f"the model has no bone in Gruen zone(s) {', '.join(map(str, empty))} "
                         "(an axisymmetric model has zones 1-4): select zones with --zone")
    lo = float(months.max() / time[-1])
    hi = lo * SPAN
    grid = np.geomspace(lo, hi, GRID)
    f = lambda c: chi2(time, pct, c, zone, months, y, sigma)
    values = np.array([f(c) for c in grid])
    k = int(np.argmin(values))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, GRID - 1)]
    res = optimize.minimize_scalar(lambda u: f(np.exp(u)), bounds=(np.log(a), np.log(b)),
                                   method="bounded", options={"xatol": 1e-10})
    best, c2 = (float(np.exp(res.x)), float(res.fun)) if res.fun <= values[k] else (float(grid[k]), float(values[k]))
    n = len(y)
    scale = max(1.0, c2 / (n - 1)) if n > 1 else 1.0
    limit = c2 + float(stats.chi2.ppf(level, 1)) * scale
    g = lambda c: f(c) - limit
    below = values <= limit
    i = j = int(np.searchsorted(grid, best))
    i, j = min(i, GRID - 1), min(j, GRID - 1)
    while i > 0 and below[i - 1]:
        i -= 1
    while j < GRID - 1 and below[j + 1]:
        j += 1
    low_at_bound = i == 0 and g(lo) <= 0
    ci_low = lo if low_at_bound else _edge(g, grid[max(i - 1, 0)], min(grid[i], best))
    ci_high = None if (j == GRID - 1 and g(hi) <= 0) else _edge(g, max(grid[j], best), grid[min(j + 1, GRID - 1)])
    return Fit(best, float(ci_low), None if ci_high is None else float(ci_high), level, c2, n, scale,
               (lo, hi), bool(low_at_bound))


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
