"""Ensemble statistics against known answers: Wilson intervals, censoring, quantiles and their
bootstrap, Sobol indices of a linear model, paired comparisons."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from hipstab.runs import statistics as S
from hipstab.runs.sampling import saltelli_problem, unit_samples


@pytest.mark.parametrize("status, reason, outcome", [
    ("failure", "peak state: no equilibrium: friction capacity exceeded — the stem slides", "failure"),
    ("failure", "peak state: slip 1.2 mm exceeds max_slip 1 mm", "failure"),
    ("failure", "rest state: contact Newton iteration did not converge in 60 steps", "numerical"),
    ("unmeshable", "gmsh gave no mesh", "numerical"),
    ("distortion", "worst scaled Jacobian 0.1", "distortion"),
    ("equilibrium", "every site in the lazy zone", "survived"),
    ("max_iterations", "reached max_time = 3000", "survived"),
])
def test_numerical_failures_are_not_mechanical_failures(status, reason, outcome):
    assert S.classify(status, reason) == outcome


def _wilson(k, n, z=1.959963984540054):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def test_failure_probability_counts_failures_by_t_with_wilson_intervals():
    outcomes = ["failure", "failure", "survived", "survived", "numerical", "distortion"]
    statuses = ["failure", "failure", "equilibrium", "max_iterations", "failure", "distortion"]
    t_stop = [100.0, 400.0, 50.0, 1000.0, 200.0, 300.0]
    p = S.failure_probability(outcomes, statuses, t_stop, [0.0, 150.0, 250.0, 500.0, 1000.0, 2000.0])
    # known at t: failed by t, or known up to t (equilibrium: always; others: to their stop)
    assert p["k"] == [0, 1, 1, 2, 2, 2]
    assert p["n_known"] == [6, 6, 5, 4, 4, 3]
    for k, n, lo, hi in zip(p["k"], p["n_known"], p["ci_low"], p["ci_high"]):
        assert (lo, hi) == pytest.approx(_wilson(k, n), abs=1e-12)
    assert p["p"][3] == 0.5 and p["ci_width"][3] == pytest.approx(p["ci_high"][3] - p["ci_low"][3])


def test_failure_probability_is_none_where_no_member_is_known():
    p = S.failure_probability(["numerical"], ["failure"], [10.0], [5.0, 20.0])
    assert p["p"] == [0.0, None] and p["n_known"] == [1, 0]


@settings(max_examples=40, deadline=None)
@given(x=arrays(float, st.tuples(st.integers(1, 9), st.integers(1, 4)),
                elements=st.one_of(st.floats(-1e6, 1e6), st.just(np.nan))),
       q=st.floats(0, 1), axis=st.integers(0, 1))
def test_vectorised_nanquantile_equals_numpys(x, q, axis):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        want = np.nanquantile(x, q, axis=axis)
    assert np.allclose(S.nanquantile(x, q, axis=axis), want, equal_nan=True, rtol=1e-12, atol=1e-9)


def test_quantile_intervals_contain_the_true_quantiles_of_a_uniform_sample():
    rng = np.random.default_rng(3)
    x = rng.random((400, 2))
    x[:100, 1] = np.nan  # the second column: 300 members with a value
    q = S.quantiles(x)
    for j in range(2):
        for level, lo, hi in zip(q["levels"], q["ci_low"][j], q["ci_high"][j]):
            assert lo <= level <= hi
            assert hi - lo < 0.15
    assert q["n"] == [400, 300]
    assert q["value"][0] == pytest.approx(np.quantile(x[:, 0], q["levels"]).tolist())


def test_quantiles_are_deterministic():
    x = np.random.default_rng(0).random((30, 3))
    assert S.quantiles(x) == S.quantiles(x)


def test_sobol_indices_of_a_linear_model_are_its_variance_shares():
    """Y = 1·x1 + 2·x2 + 0·x3, xi uniform: S1 = ST = (1, 4, 0)/5."""
    u = unit_samples("saltelli", 1024, 3, 11)
    y = u @ np.array([1.0, 2.0, 0.0])
    r = S.sobol_indices(saltelli_problem(["a", "b", "c"]), y)
    for got, conf, want in zip(r["S1"], r["S1_conf"], (0.2, 0.8, 0.0)):
        assert abs(got - want) < max(3 * conf, 0.02)
    for got, want in zip(r["ST"], (0.2, 0.8, 0.0)):
        assert abs(got - want) < 0.05
    assert S.sobol_indices(saltelli_problem(["a", "b", "c"]), np.ones(len(u))) is None


def test_paired_comparison_counts_wins_by_the_metrics_direction():
    a = np.array([1.0, 2.0, 3.0, 4.0, np.nan])
    b = np.array([0.5, 2.0, 3.5, 1.0, 1.0])
    lower = S.paired_comparison(a, b, "calcar_resorption_mm2")
    assert lower["n_pairs"] == 4 and lower["direction"] == "lower"
    assert (lower["p_b_lower"], lower["p_b_higher"], lower["p_tie"]) == (0.5, 0.25, 0.25)
    assert lower["p_b_better"] == 0.5
    assert lower["p_b_better_ci"] == pytest.approx(_wilson(2, 4), abs=1e-12)
    assert lower["difference"]["value"][2] == pytest.approx(np.median([-0.5, 0.0, 0.5, -3.0]))
    higher = S.paired_comparison(a, b, "load_capacity_factor.last")
    assert higher["direction"] == "higher" and higher["p_b_better"] == 0.25
    assert "p_b_better" not in S.paired_comparison(a, b, "time")
