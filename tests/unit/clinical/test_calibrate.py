"""The months_per_T fit: exact recovery from noise-free data made by a model curve, its
interval, and the calibrated case text."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.clinical.calibrate import fit_months_per_T, predict, residuals
from hipstab.clinical.casetext import with_months_per_T
from hipstab.clinical.cohort import Cohort, CohortPoint
from hipstab.config.case import loads

MONTHS = (3.0, 12.0, 24.0, 60.0)


def curve(amplitude, tau, t_end=2000.0, n=80):
    """A model-like series: per-zone change −A_z (1 − exp(−t/τ_z)) on uneven rows."""
    time = t_end * np.linspace(0.02, 1.0, n) ** 1.5
    pct = -np.asarray(amplitude)[None, :] * (1 - np.exp(-time[:, None] / np.asarray(tau)[None, :]))
    return time, pct


def synthetic(time, pct, c, zones=(1, 7), months=MONTHS, sd=2.0, n=25):
    z = np.repeat(zones, len(months))
    m = np.tile(months, len(zones))
    y = predict(time, pct, c, z, m)
    return Cohort("synthetic", tuple(CohortPoint(int(a), float(b), float(v), sd, n, "model")
                                     for a, b, v in zip(z, m, y)))


@settings(max_examples=25, deadline=None)
@given(c=st.floats(0.04, 0.5), tau1=st.floats(100.0, 1500.0), tau7=st.floats(100.0, 1500.0))
def test_fit_recovers_a_known_months_per_T(c, tau1, tau7):
    time, pct = curve([5, 3, 1, 1, 1, 2, 20], [tau1, 500, 500, 500, 500, 500, tau7])
    fit = fit_months_per_T(time, pct, synthetic(time, pct, c))
    assert fit.value == pytest.approx(c, rel=1e-6)
    assert fit.chi2 < 1e-8 and fit.scale == 1.0
    # the interval holds c; it may be open upwards where the data are too small to tell
    # (early times of a slow curve: every prediction ≈ 0 within σ for any larger c)
    assert fit.ci_low < c and (fit.ci_high is None or c < fit.ci_high)
    assert fit.bounds == pytest.approx((60.0 / time[-1], 3.0 / time[0]))
    assert fit.at_bound is None and not fit.ci_low_at_bound
    assert fit.identifiable == (fit.ci_high is not None) and (fit.reason is None) == fit.identifiable


def test_interval_is_where_chi2_rises_by_the_quantile():
    time, pct = curve([5, 3, 1, 1, 1, 2, 20], [400, 500, 500, 500, 500, 500, 800])
    cohort = synthetic(time, pct, 0.2)
    fit = fit_months_per_T(time, pct, cohort)
    z, m, y, s = cohort.arrays()
    for edge in (fit.ci_low, fit.ci_high):
        r = (predict(time, pct, edge, z, m) - y) / s
        assert float(np.sum(r * r)) == pytest.approx(3.841458820694124, rel=1e-6)
    wider = fit_months_per_T(time, pct, cohort, level=0.99)
    assert wider.ci_low < fit.ci_low and wider.ci_high > fit.ci_high


def test_a_model_that_never_gets_there_is_bounded_by_the_run():
    """Observed losses larger than any the run reaches: the best fit maps the cohort's last
    time onto the run's end, the interval reaches the lower bound and has no upper end, and
    the fit says it is not identifiable and why."""
    time, pct = curve([1] * 7, [500] * 7)
    cohort = Cohort("x", (CohortPoint(7, 60.0, -22.0, None, None, "x"),))
    fit = fit_months_per_T(time, pct, cohort)
    assert fit.value == pytest.approx(60.0 / time[-1]) and fit.ci_low_at_bound
    assert fit.ci_high is None and fit.ci_high_at_bound
    assert fit.at_bound == "lower" and not fit.identifiable
    js = fit.as_json()
    assert js["identifiable"] is False and js["at_bound"] == "lower"
    assert "lower bound" in js["reason"] and "upper bound" in js["reason"]
    assert "60 months" in js["bounds_basis"] and fit.verdict().startswith("not identifiable: ")
    (r,) = residuals(time, pct, fit.value, cohort)
    assert r["predicted_pct"] == pytest.approx(pct[-1, 6]) and r["within_dexa_precision"] is False


def test_data_smaller_than_the_first_step_sit_at_the_upper_bound():
    """A cohort that changes less than the run's first step: the best fit puts the cohort's
    first time at the run's first step, the upper bound, and says so."""
    time, pct = curve([10] * 7, [50] * 7)
    cohort = Cohort("x", (CohortPoint(7, 3.0, -0.0001, 0.01, 1, "x"), CohortPoint(7, 4.0, -0.0001, 0.01, 1, "x")))
    fit = fit_months_per_T(time, pct, cohort)
    assert fit.at_bound == "upper" and fit.value == pytest.approx(3.0 / time[0])
    assert not fit.identifiable and "upper bound" in fit.reason


def test_a_run_too_coarse_for_the_cohort_span_is_refused():
    time = np.array([250.0, 500.0, 1000.0, 2000.0])   # first step at 1/8 of the run: 3 … 60 months do not fit
    pct = -(1 - np.exp(-time[:, None] / 500.0)) * np.ones((1, 7))
    cohort = Cohort("x", (CohortPoint(7, 3.0, -2.0, None, None, "x"), CohortPoint(7, 60.0, -5.0, None, None, "x")))
    with pytest.raises(ValueError, match=r"no months_per_T maps the cohort's months 3-60 into the run's"):
        fit_months_per_T(time, pct, cohort)


def test_zones_without_bone_are_refused():
    time, pct = curve([1] * 7, [500] * 7)
    pct[:, 4:] = np.nan
    with pytest.raises(ValueError, match=r"no bone in Gruen zone\(s\) 7"):
        fit_months_per_T(time, pct, Cohort("x", (CohortPoint(7, 60.0, -2.0, 1.0, 4, "x"),)))


CASE = """# a case
[global]
model = "global_axisym"   # comment kept
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
{remodeling}
[run]
max_iterations = 2
"""


@pytest.mark.parametrize("remodeling", ["", "[remodeling]\nrate_K = 2.0  # K", "[remodeling]\nmonths_per_T = 9.0\n"])
def test_calibrated_case_text_keeps_the_rest(remodeling):
    text = CASE.format(remodeling=remodeling)
    out = with_months_per_T(text, 0.0375)
    case = loads(out)
    assert case.remodeling.months_per_T == 0.0375
    assert "# comment kept" in out and case.run.max_iterations == 2
    if "rate_K" in remodeling:
        assert case.remodeling.rate_K == 2.0
    assert out.count("months_per_T =") == 1
