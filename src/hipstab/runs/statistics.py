"""The statistics of an ensemble: outcome classes, P(failure by t) with its confidence
interval, quantiles with their bootstrap error, Sobol indices, paired design comparisons.

Everything here takes plain arrays (members along axis 0) and is deterministic: the
bootstraps use fixed seeds, so the same member results give the same ``ensemble.json``.

Outcome classes of a member (from its summary's ``status`` and ``reason``):

- ``failure``: a mechanical failure — status ``failure`` for an equilibrium the stem cannot
  find (friction capacity exceeded, slip beyond ``max_slip_mm``);
- ``numerical``: the numerics gave up — status ``failure`` whose reason is a solver that did
  not converge, or ``unmeshable``; never counted as a mechanical failure;
- ``distortion``: stopped by the bone mesh's distortion;
- ``survived``: equilibrium, or the iteration/time limit reached.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Sequence

import numpy as np

__all__ = ["OUTCOMES", "classify", "failure_probability", "quantiles", "sobol_indices",
           "paired_comparison", "QUANTILE_LEVELS", "CONFIDENCE", "BOOTSTRAP_RESAMPLES",
           "better_direction"]

OUTCOMES = ("failure", "numerical", "distortion", "survived")
"""Member outcome classes (:func:`classify`)."""

NUMERICAL_REASONS = ("did not converge",)
"""Words of a ``failure`` reason that make it a numerical, not a mechanical, failure."""

QUANTILE_LEVELS = (0.05, 0.25, 0.5, 0.75, 0.95)
CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 999
BOOTSTRAP_SEED = 20261225

LOWER_IS_BETTER = ("resorption", "resorbed", "detached", "hump", "failed")
HIGHER_IS_BETTER = ("capacity", "load_factor")


def classify(status: str, reason: str) -> str:
    """The outcome class (:data:`OUTCOMES`) of a run's final ``status`` and ``reason``."""
    if status == "failure":
        return "numerical" if any(w in reason for w in NUMERICAL_REASONS) else "failure"
    if status == "unmeshable":
        return "numerical"
    if status == "distortion":
        return "distortion"
    return "survived"


def known_until(outcome: str, status: str, t_stop: float) -> float:
    """Up to which remodeling time a member's failure state is known: for ever after a
    mechanical failure or an equilibrium (nothing changes any more); to its stop otherwise
    (censored: a numerical stop, distortion, the iteration limit)."""
    return math.inf if outcome == "failure" or status == "equilibrium" else float(t_stop)


def failure_probability(outcomes: Sequence[str], statuses: Sequence[str], t_stop: Sequence[float],
                        times: Sequence[float], confidence: float = CONFIDENCE) -> dict[str, Any]:
    """P(mechanical failure by t) at each of ``times``, with Wilson score intervals.

    At time t the members whose state is known (:func:`known_until` ≥ t, or failed by t)
    count: ``k`` failed by t of ``n_known``; censored members leave the denominator at their
    stop. ``p`` is None where no member is known. ``ci_width`` is the interval's width (the
    Monte Carlo error of the estimate).
    """
    from scipy.stats import binomtest

    t_fail = np.array([s if o == "failure" else math.inf for o, s in zip(outcomes, t_stop)])
    known = np.array([known_until(o, st, s) for o, st, s in zip(outcomes, statuses, t_stop)])
    out: dict[str, Any] = {"times": [float(t) for t in times], "k": [], "n_known": [], "p": [],
                           "ci_low": [], "ci_high": [], "ci_width": [], "confidence": confidence,
                           "method": "Wilson score interval (scipy.stats.binomtest)"}
    for t in times:
        failed = t_fail <= t
        n = int(np.sum(failed | (known >= t)))
        k = int(np.sum(failed))
        out["k"].append(k)
        out["n_known"].append(n)
        if n == 0:
            for key in ("p", "ci_low", "ci_high", "ci_width"):
                out[key].append(None)
            continue
        ci = binomtest(k, n).proportion_ci(confidence, method="wilson")
        out["p"].append(k / n)
        out["ci_low"].append(float(ci.low))
        out["ci_high"].append(float(ci.high))
        out["ci_width"].append(float(ci.high - ci.low))
    return out


def nanquantile(x: np.ndarray, q: float, axis: int = -1) -> np.ndarray:
    """``np.nanquantile(x, q, axis)`` (linear interpolation), vectorised: numpy's own loops
    over 1-D slices once NaN is present, ≈ 10⁴× slower on a bootstrap's resamples. NaN where
    a slice has no value."""
    x = np.moveaxis(np.asarray(x, float), axis, -1)
    s = np.sort(x, axis=-1)  # NaN last
    n = np.sum(~np.isnan(x), axis=-1)
    pos = q * np.maximum(n - 1, 0)
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, np.maximum(n - 1, 0))
    a = np.take_along_axis(s, lo[..., None], axis=-1)[..., 0]
    b = np.take_along_axis(s, hi[..., None], axis=-1)[..., 0]
    w = pos - lo
    return np.where(n > 0, a + w * (b - a), np.nan)


def _nanquantile(q: float):
    def stat(x, axis=-1):
        return nanquantile(x, q, axis=axis)
    return stat


def quantiles(values: np.ndarray, levels: Sequence[float] = QUANTILE_LEVELS,
              confidence: float = CONFIDENCE, resamples: int = BOOTSTRAP_RESAMPLES) -> dict[str, Any]:
    """Quantiles over members (axis 0) of ``values`` (members, …), NaN = no value, with
    percentile-bootstrap confidence intervals (scipy.stats.bootstrap over members).

    Returns ``levels``, ``value``, ``ci_low``, ``ci_high`` (each shaped (…, levels), NaN as
    None) and ``n`` (members with a value, per entry).
    """
    from scipy.stats import bootstrap

    x = np.asarray(values, float)
    levels = tuple(float(q) for q in levels)
    value, low, high = [], [], []
    for q in levels:
        stat = _nanquantile(q)
        value.append(stat(x, axis=0))
        if x.shape[0] >= 2:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # degenerate / all-NaN
                ci = bootstrap((x,), stat, n_resamples=resamples, confidence_level=confidence,
                               method="percentile", vectorized=True, axis=0,
                               rng=np.random.default_rng(BOOTSTRAP_SEED)).confidence_interval
            low.append(ci.low)
            high.append(ci.high)
        else:
            low.append(np.full_like(value[-1], np.nan))
            high.append(np.full_like(value[-1], np.nan))
    n = np.sum(np.isfinite(x), axis=0)
    last = lambda parts: np.moveaxis(np.asarray(parts, float), 0, -1)  # noqa: E731
    return {"levels": list(levels), "value": _listed(last(value)), "ci_low": _listed(last(low)),
            "ci_high": _listed(last(high)), "n": np.asarray(n).tolist(), "confidence": confidence,
            "method": f"percentile bootstrap over members, {resamples} resamples"}


def _listed(a) -> Any:
    """Nested lists of floats, NaN/inf as None (JSON)."""
    return _none(np.asarray(a, float).tolist())


def _none(x):
    if isinstance(x, list):
        return [_none(v) for v in x]
    return None if x is None or not math.isfinite(x) else float(x)


def sobol_indices(problem: dict, y: np.ndarray, confidence: float = CONFIDENCE) -> dict[str, Any]:
    """First- and total-order Sobol indices of output ``y`` (members of a Saltelli design
    without second-order terms, in design order) with their confidence half-widths (SALib's
    bootstrap, fixed seed). None if ``y`` has a non-finite value or no variance."""
    from SALib.analyze import sobol

    y = np.asarray(y, float)
    if not np.all(np.isfinite(y)) or np.ptp(y) == 0:
        return None
    res = sobol.analyze(problem, y, calc_second_order=False, conf_level=confidence,
                        num_resamples=BOOTSTRAP_RESAMPLES, seed=BOOTSTRAP_SEED)
    return {"names": list(problem["names"]), "S1": _none(res["S1"].tolist()),
            "S1_conf": _none(res["S1_conf"].tolist()), "ST": _none(res["ST"].tolist()),
            "ST_conf": _none(res["ST_conf"].tolist()), "confidence": confidence}


def better_direction(name: str) -> str | None:
    """"lower" or "higher" when a metric's name says which is better, else None."""
    if any(w in name for w in HIGHER_IS_BETTER):
        return "higher"
    if any(w in name for w in LOWER_IS_BETTER):
        return "lower"
    return None


def paired_comparison(a: np.ndarray, b: np.ndarray, name: str,
                      levels: Sequence[float] = QUANTILE_LEVELS,
                      confidence: float = CONFIDENCE) -> dict[str, Any]:
    """Design B against design A on common random numbers: members paired by index.

    ``p_b_lower``/``p_b_higher``/``p_tie`` over the pairs where both have a value; with a
    known direction (:func:`better_direction`) ``p_b_better`` and its Wilson interval; the
    quantiles of the paired difference B − A with bootstrap intervals.
    """
    from scipy.stats import binomtest

    a, b = np.asarray(a, float), np.asarray(b, float)
    both = np.isfinite(a) & np.isfinite(b)
    d = (b - a)[both]
    n = int(d.size)
    out: dict[str, Any] = {"n_pairs": n, "direction": better_direction(name)}
    if n == 0:
        return out
    tol = 1e-12 * np.maximum(1.0, np.maximum(np.abs(a[both]), np.abs(b[both])))
    lower, higher = d < -tol, d > tol
    out.update(p_b_lower=float(lower.mean()), p_b_higher=float(higher.mean()),
               p_tie=float((~(lower | higher)).mean()))
    if out["direction"] is not None:
        wins = int((lower if out["direction"] == "lower" else higher).sum())
        ci = binomtest(wins, n).proportion_ci(confidence, method="wilson")
        out.update(p_b_better=wins / n, p_b_better_ci=[float(ci.low), float(ci.high)])
    diff = quantiles(d[:, None], levels, confidence)  # one column: unwrap it
    out["difference"] = {**diff, **{k: diff[k][0] for k in ("value", "ci_low", "ci_high", "n")}}
    return out
