"""Ensemble samplers and distributions: reproducible by seed, stratified where the design
promises it, mapped through the inverse CDFs scipy.stats gives, bad input named."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy import stats

from hipstab.runs.sampling import n_members, parse_distribution, unit_samples
from hipstab.support.errors import InputError

seeds = st.integers(min_value=0, max_value=2**32 - 1)


@settings(max_examples=25, deadline=None)
@given(seed=seeds, method=st.sampled_from(["sobol", "lhs", "random", "saltelli"]),
       d=st.integers(1, 4), m=st.integers(1, 5))
def test_samplers_reproduce_with_a_seed(seed, method, d, m):
    n = 2 ** m
    a = unit_samples(method, n, d, seed)
    b = unit_samples(method, n, d, seed)
    assert a.shape == (n_members(method, n, d), d)
    assert np.array_equal(a, b)
    assert np.all((a >= 0) & (a < 1))


@settings(max_examples=15, deadline=None)
@given(seed=seeds, method=st.sampled_from(["sobol", "lhs", "random"]))
def test_another_seed_gives_other_points(seed, method):
    assert not np.array_equal(unit_samples(method, 16, 3, seed), unit_samples(method, 16, 3, seed + 1))


@settings(max_examples=20, deadline=None)
@given(seed=seeds, method=st.sampled_from(["sobol", "lhs"]), d=st.integers(1, 4), m=st.integers(1, 6))
def test_sobol_and_lhs_put_one_point_in_each_stratum_of_each_input(seed, method, d, m):
    """A Latin hypercube, and the 1-D projections of a scrambled Sobol' net of 2^m points,
    have exactly one point in every interval [i/n, (i+1)/n)."""
    n = 2 ** m
    u = unit_samples(method, n, d, seed)
    for j in range(d):
        assert sorted(np.floor(u[:, j] * n).astype(int).tolist()) == list(range(n))


def test_saltelli_design_is_salibs_with_n_times_d_plus_2_members():
    from SALib.sample import sobol

    u = unit_samples("saltelli", 8, 3, 7)
    problem = {"num_vars": 3, "names": ["a", "b", "c"], "bounds": [[0, 1]] * 3}
    assert np.array_equal(u, sobol.sample(problem, 8, calc_second_order=False, seed=7))
    assert u.shape == (8 * 5, 3)


@pytest.mark.parametrize("spec, frozen", [
    ({"dist": "uniform", "low": 0.005, "high": 0.02}, stats.uniform(0.005, 0.015)),
    ({"dist": "normal", "mean": 18000.0, "sd": 2000.0}, stats.norm(18000.0, 2000.0)),
    ({"dist": "truncnorm", "mean": 0.36, "sd": 0.08, "low": 0.1, "high": 0.48},
     stats.truncnorm((0.1 - 0.36) / 0.08, (0.48 - 0.36) / 0.08, 0.36, 0.08)),
    ({"dist": "lognormal", "median": 0.3, "sigma": 0.25}, stats.lognorm(0.25, scale=0.3)),
    ({"dist": "triangular", "low": 0.2, "mode": 0.3, "high": 0.6}, stats.triang(0.25, 0.2, 0.4)),
])
def test_values_are_the_inverse_cdf_of_the_named_distribution(spec, frozen):
    d = parse_distribution("k", spec, "e.toml")
    u = np.linspace(0.01, 0.99, 33)
    assert np.allclose(d.ppf(u), frozen.ppf(u), rtol=1e-12, atol=0)
    # and the CDF of the mapped values gives back the probabilities
    assert np.allclose(frozen.cdf(d.ppf(u)), u, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(u=st.lists(st.floats(0, 1), min_size=2, max_size=20))
def test_truncnorm_values_stay_in_bounds_and_keep_the_order_of_u(u):
    d = parse_distribution("k", {"dist": "truncnorm", "mean": 0.36, "sd": 0.08, "low": 0.1,
                                 "high": 0.48}, "e.toml")
    order = np.argsort(u, kind="stable")
    v = np.asarray(d.ppf(u))
    assert np.all((v >= 0.1) & (v <= 0.48))
    assert np.all(np.diff(v[order]) >= 0)


def test_choices_follow_their_weights():
    d = parse_distribution("k", {"dist": "choice", "values": ["screw", "bead"], "weights": [1, 3]},
                           "e.toml")
    u = (np.arange(1000) + 0.5) / 1000
    values = d.ppf(u)
    assert values.count("bead") == 750 and values.count("screw") == 250
    even = parse_distribution("k", {"dist": "choice", "values": [1, 2, 3]}, "e.toml").ppf(u)
    assert [even.count(v) for v in (1, 2, 3)] == [333, 334, 333]  # (i + ½)/1000 < ⅓: i ≤ 332


@pytest.mark.parametrize("spec, field, words", [
    (3.0, "distributions.k", "table"),
    ({"dist": "gamma"}, "distributions.k.dist", "unknown distribution"),
    ({"dist": "uniform", "low": 1.0}, "distributions.k.high", "required"),
    ({"dist": "uniform", "low": 1.0, "high": 2.0, "sd": 1}, "distributions.k.sd", "unknown parameter"),
    ({"dist": "uniform", "low": 2.0, "high": 1.0}, "distributions.k.high", "> low"),
    ({"dist": "normal", "mean": 1.0, "sd": 0.0}, "distributions.k.sd", "> 0"),
    ({"dist": "normal", "mean": "x", "sd": 1.0}, "distributions.k.mean", "number"),
    ({"dist": "triangular", "low": 0, "mode": 2, "high": 1}, "distributions.k.mode", "[low, high]"),
    ({"dist": "truncnorm", "mean": 0, "sd": 0.01, "low": 5, "high": 6}, "distributions.k.low",
     "probability"),
    ({"dist": "choice", "values": []}, "distributions.k.values", "non-empty"),
    ({"dist": "choice", "values": [1, 2], "weights": [1]}, "distributions.k.weights", "2 numbers"),
    ({"dist": "choice", "values": [1, 2], "weights": [0, 0]}, "distributions.k.weights", "not all 0"),
])
def test_bad_distributions_name_file_key_and_reason(spec, field, words):
    with pytest.raises(InputError) as err:
        parse_distribution("k", spec, "e.toml")
    assert err.value.field == field and words in str(err.value) and "e.toml" in str(err.value)


@pytest.mark.parametrize("method, n, seed, field", [
    ("halton", 8, 1, "sample.method"), ("sobol", 12, 1, "sample.n"), ("saltelli", 1, 1, "sample.n"),
    ("lhs", 0, 1, "sample.n"), ("lhs", 4, -1, "sample.seed"), ("random", 4.5, 1, "sample.n"),
])
def test_bad_samplers_name_the_key(method, n, seed, field):
    with pytest.raises(InputError) as err:
        unit_samples(method, n, 2, seed, "e.toml")
    assert err.value.field == field
