"""The joint fit of months_per_T and a law parameter over a grid of runs: recovery of a known
θ from model-made curves, a flat profile where θ and months_per_T are one (K), the grid ends."""

import numpy as np
import pytest

from hipstab.clinical.calibrate import predict
from hipstab.clinical.cohort import Cohort, CohortPoint
from hipstab.clinical.profile import (
    common_rows,
    fit_profile,
    interpolator,
    parameter_name,
)

MONTHS = (3.0, 12.0, 24.0, 60.0)
AMPLITUDE = np.array([5, 3, 1, 1, 1, 2, 20], float)
TAU = np.array([300, 500, 500, 500, 500, 500, 900], float)


def run_amplitude(theta, t_end=2000.0, n=60):
    """A curve whose height grows with θ (as a lower S0+ lets more bone change)."""
    time = t_end * np.linspace(0.02, 1.0, n) ** 1.5
    return time, -theta * AMPLITUDE * (1 - np.exp(-time[:, None] / TAU))


def run_rate(theta, t_end=2000.0, n=60):
    """A run at rate θ: the θ = 1 run on a time axis divided by θ (as K does)."""
    time, pct = run_amplitude(1.0, t_end, n)
    return time / theta, pct


def cohort_from(time, pct, c, zones=(1, 7), sd=0.5, n=1):
    z = np.repeat(zones, len(MONTHS))
    m = np.tile(MONTHS, len(zones))
    y = predict(time, pct, c, z, m)
    return Cohort("synthetic", tuple(CohortPoint(int(a), float(b), float(v), sd, n, "model")
                                     for a, b, v in zip(z, m, y)))


def test_common_rows_keep_each_curve():
    a, b = run_amplitude(1.0), run_amplitude(2.0, t_end=1500.0, n=17)
    s, ends, (pa, pb) = common_rows([a, b])
    assert s[-1] == 1.0 and (np.diff(s) > 0).all() and list(ends) == [2000.0, 1500.0]
    for (t, p), e, q in ((a, 2000.0, pa), (b, 1500.0, pb)):
        assert np.allclose(q[np.isin(s, t / e)], p)
    at = interpolator([1.0, 2.0, 4.0], [2000.0, 1500.0, 1000.0], [pa, pb, 2 * pb])
    assert at(2.0)[0] == pytest.approx(1500.0) and np.allclose(at(2.0)[1], pb)
    assert np.allclose(at(4.0)[1], 2 * pb)
    # a pure change of time scale is interpolated exactly: the K = 1.4 run from 1 and 2
    t1, p1 = run_rate(1.0)
    s, ends, curves = common_rows([run_rate(1.0), run_rate(2.0), run_rate(4.0)])
    end, p = interpolator([1.0, 2.0, 4.0], ends, curves)(1.4)
    assert end == pytest.approx(t1[-1] / 1.4) and np.allclose(p[np.isin(s, t1 / t1[-1])], p1)


@pytest.mark.parametrize("theta_true", [0.8, 1.3, 2.2])
def test_profile_recovers_a_known_parameter_inside_its_interval(theta_true):
    grid = [0.5, 1.0, 2.0, 3.0]
    c_true = 0.05
    cohort = cohort_from(*run_amplitude(theta_true), c_true)
    fit = fit_profile("s0_plus", grid, [run_amplitude(t) for t in grid], cohort)
    assert fit.ci_low < theta_true < fit.ci_high
    assert fit.value == pytest.approx(theta_true, rel=0.05)
    assert fit.months.value == pytest.approx(c_true, rel=0.05)
    assert fit.identifiable and fit.reason is None
    assert [p["value"] for p in fit.as_json()["profile"]] == grid


def test_rate_and_months_per_T_are_one_parameter():
    grid = [0.5, 1.0, 2.0]
    cohort = cohort_from(*run_rate(1.0), 0.05)
    fit = fit_profile("rate_K", grid, [run_rate(t) for t in grid], cohort)
    # every K fits as well: months_per_T / K is what the data fix
    ratios = [p["months_per_T"] / p["value"] for p in fit.as_json()["profile"]]
    assert ratios == pytest.approx([0.05] * 3, rel=1e-4)
    assert not fit.identifiable and "flat" in fit.reason and "months_per_T/K" in fit.reason
    assert fit.ci_low_at_bound and fit.ci_high_at_bound


def test_a_best_value_beyond_the_grid_is_at_its_end():
    grid = [0.5, 1.0, 1.5]
    cohort = cohort_from(*run_amplitude(3.0), 0.05)
    fit = fit_profile("s0_plus", grid, [run_amplitude(t) for t in grid], cohort)
    assert fit.at_bound == "upper" and fit.value == 1.5 and not fit.identifiable
    assert "upper end" in fit.reason


def test_names():
    assert parameter_name("K") == "rate_K" and parameter_name("s0_minus") == "s0_minus"
    with pytest.raises(ValueError, match="cannot fit 'E'"):
        parameter_name("E")


def test_bands_are_the_members_quantiles_at_the_cohort_points():
    from hipstab.clinical.bands import bands, member_predictions

    thetas = np.linspace(0.5, 1.5, 21)
    members = [run_amplitude(t) for t in thetas]
    members.append(run_amplitude(1.0, t_end=100.0))            # ends before 60 months
    cohort = Cohort("c", (CohortPoint(7, 60.0, -12.0, 3.0, 40, "x"), CohortPoint(1, 3.0, 40.0, None, None, "x")))
    pred = member_predictions(members, 0.05, cohort)
    assert pred.shape == (22, 2) and np.isnan(pred[-1, 0]) and np.isfinite(pred[-1, 1])
    b7, b1 = bands(members, 0.05, cohort)
    assert b7["n"] == 21 and b1["n"] == 22
    # the height scales with θ: the median member is θ = 1, the quantiles are ordered
    assert b7["q50"] == pytest.approx(predict(*run_amplitude(1.0), 0.05, [7], [60.0])[0])
    assert b7["q5"] <= b7["q25"] <= b7["q50"] <= b7["q75"] <= b7["q95"]
    assert b7["inside_5_95"] is (b7["q5"] <= -12.0 <= b7["q95"])
    assert b1["inside_5_95"] is False and b1["overlaps_5_95"] is False and b1["spread_basis"] == "DEXA precision"


def test_fit_and_grid_options():
    from hipstab.clinical.workflow import grid_cases, parse_fit
    from hipstab.config.case import loads
    from hipstab.support.errors import InputError

    assert parse_fit(None) == ("months_per_T", None) and parse_fit("months_per_T,K") == ("months_per_T", "rate_K")
    assert parse_fit("months_per_T, s0_plus") == ("months_per_T", "s0_plus")
    for bad in ("K", "months_per_T,K,s0_plus", "months_per_T,E"):
        with pytest.raises(InputError, match="^--fit: "):
            parse_fit(bad)
    case = loads('[global]\nmodel = "global_axisym"\n[[interface.segments]]\nmodel = "screw"\n'
                 'initial_ingrowth_mm = 0.25\n[remodeling]\nrate_K = 2.0\n')
    assert [c.remodeling.rate_K for c in grid_cases(case, "rate_K", None)] == [1.0, 2.0, 4.0]
    assert [c.remodeling.s0_minus for c in grid_cases(case, "s0_minus", [5e-4, 4e-4])] == [4e-4, 5e-4]
    with pytest.raises(InputError, match=r"^--grid: s0_minus = 0.002: .*s0_plus"):
        grid_cases(case, "s0_minus", [4e-4, 2e-3])        # above S0+ = 0.00132
    with pytest.raises(InputError, match="^--grid: needs at least two values"):
        grid_cases(case, "rate_K", [1.0, 1.0])
