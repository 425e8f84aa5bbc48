"""An ensemble's prediction bands at a cohort's points: per zone and time, the quantiles of the
members' per-cent change next to the cohort's mean ± sd (docs/clinical.md).

The members are runs (an ``hipstab ensemble`` directory's ``members/<k>/``), each read as its
per-zone curve (:func:`hipstab.feedback.outputs.summary.gruen_series`) and mapped to calendar
time by one ``months_per_T``; a member whose run ends before a cohort time has no value there
(``n`` counts those that do).
"""

from __future__ import annotations

import numpy as np

from .calibrate import predict
from .cohort import DEXA_PRECISION_PCT, Cohort

QUANTILES = (5, 25, 50, 75, 95)
"""Per-cent quantiles of the bands."""


def member_predictions(series, months_per_T: float, cohort: Cohort) -> np.ndarray:
    """(members, points) per-cent change of each member (``series``: [(time, pct)]) at each
    cohort point (NaN where the member's run ends before it or the zone has no bone)."""
    zone, months, _, _ = cohort.arrays()
    return np.array([predict(t, p, months_per_T, zone, months) for t, p in series], float).reshape(
        len(series), len(zone))


def bands(series, months_per_T: float, cohort: Cohort) -> list[dict]:
    """Per cohort point: zone, months, observed mean, sd (None: not given), the σ the fit uses,
    ``n`` members with a value, the :data:`QUANTILES` (``q5`` … ``q95``, None without members)
    and where the observation lies: ``inside_5_95`` / ``inside_25_75`` (the mean inside the
    band) and ``overlaps_5_95`` (mean ± sd, or ± DEXA precision without an sd, meets the band)."""
    pred = member_predictions(series, months_per_T, cohort)
    out = []
    for k, p in enumerate(cohort.points):
        v = pred[:, k][np.isfinite(pred[:, k])]
        row = {"zone": p.zone, "months": p.months, "observed_pct": p.pct, "sd_pct": p.sd,
               "sigma_pct": p.sigma, "n": len(v), "source": p.source}
        q = np.percentile(v, QUANTILES) if len(v) else [None] * len(QUANTILES)
        row.update({f"q{a}": (None if b is None else float(b)) for a, b in zip(QUANTILES, q)})
        if len(v):
            half = p.sd if p.sd is not None else DEXA_PRECISION_PCT[p.zone]
            row["inside_5_95"] = bool(row["q5"] <= p.pct <= row["q95"])
            row["inside_25_75"] = bool(row["q25"] <= p.pct <= row["q75"])
            row["overlaps_5_95"] = bool(p.pct - half <= row["q95"] and p.pct + half >= row["q5"])
            row["spread_basis"] = "sd" if p.sd is not None else "DEXA precision"
        else:
            row.update(inside_5_95=None, inside_25_75=None, overlaps_5_95=None, spread_basis=None)
        out.append(row)
    return out
