import numpy as np
import pytest

from hipstab.engines.bem.quadrature import gauss01, graded_breakpoints, log_gauss


@pytest.mark.parametrize("n", [4, 8, 12])
def test_log_gauss_exact_for_polynomials(n):
    x, w = log_gauss(n)
    assert np.all((x > 0) & (x < 1)) and np.all(w > 0)
    for k in range(2 * n):
        assert np.sum(w * x**k) == pytest.approx(1.0 / (k + 1) ** 2, rel=1e-13, abs=1e-15)


def test_log_gauss_integrates_log_times_smooth():
    x, w = log_gauss(8)
    # ∫_0^1 cos(x) ln(1/x) dx = Si(1)
    assert np.sum(w * np.cos(x)) == pytest.approx(0.946083070367183, rel=1e-12)


def test_gauss01_weights_sum_to_one():
    assert gauss01(5)[1].sum() == pytest.approx(1.0)


@pytest.mark.parametrize("xs,delta", [(0.3, 0.02), (-1.0, 0.001), (1.0, 0.5), (0.0, 1e-6)])
def test_graded_breakpoints_cover_element_and_grade(xs, delta):
    b = graded_breakpoints(xs, delta)
    assert b[0] == -1.0 and b[-1] == 1.0 and np.all(np.diff(b) > 0)
    # each subinterval no longer than its distance to the point (ratio 1)
    near = np.clip(xs, b[:-1], b[1:])
    dist = np.hypot(delta, np.maximum(b[:-1] - xs, xs - b[1:]).clip(0))
    assert np.all(np.diff(b) <= dist * (1 + 1e-9) + 1e-12 + 0 * near)
