"""A peak state whose Newton iteration from rest fails is retried by load continuation."""

import attrs
import numpy as np
import pytest

import hipstab.globalmodel.analysis as A
import hipstab.globalmodel.two_state as A2
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel


@pytest.fixture(scope="module")
def setup():
    model = AxisymModel()
    g = model.build("coarse", M["titanium"])
    return g, model.loads(g, axial_N=10000.0)


def _failing(monkeypatch, fail):
    """The contact solve that reports a failure for the calls ``fail(k, f)`` picks (k: call number)."""
    real, calls = A2.solve, []

    def fake(problem, start, options):
        st = real(problem, start, options)
        calls.append(float(np.abs(problem.f).max()))
        if fail(len(calls), problem.f):
            return attrs.evolve(st, converged=False, reason="synthetic failure")
        return st

    monkeypatch.setattr(A2, "solve", fake)
    return calls


def test_a_failed_peak_state_is_solved_by_continuation(setup, monkeypatch):
    g, loads = setup
    ref = A.two_state_analysis(g, 1.0, 0.01, loads)
    calls = _failing(monkeypatch, lambda k, f: k == 2)       # the peak state from rest
    res = A.two_state_analysis(g, 1.0, 0.01, loads)
    assert res.equilibrium and res.timings["peak_continuation"] == 1
    full = np.abs(loads).max()
    assert np.allclose(calls[2:], [c * full for c in A2.CONTINUATION])
    # the same problem: the state agrees with the direct solve to the solver's tolerance
    assert np.abs(res.peak.pressure - ref.peak.pressure).max() < 1e-4 * np.abs(ref.peak.pressure).max()
    assert np.abs(res.micromotion - ref.micromotion).max() < 1e-6


def test_a_failure_that_continuation_cannot_solve_keeps_its_reason(setup, monkeypatch):
    g, loads = setup
    _failing(monkeypatch, lambda k, f: k >= 2 and np.abs(f).max() > 0.6 * np.abs(loads).max())
    res = A.two_state_analysis(g, 1.0, 0.01, loads)
    assert not res.equilibrium and res.reason == "peak state: synthetic failure"
