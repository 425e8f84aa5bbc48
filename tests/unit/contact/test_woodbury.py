"""The cone Newton's Woodbury steps (src/hipstab/engines/contact/woodbury.py) on the plug of test_cone.py:
J = Coef J₀ + L exactly, the step equal to a dense solve of J, the declines, and whole states
equal to the LU path's."""

from __future__ import annotations

import numpy as np
import pytest
from hipstab.engines.contact import cone
from hipstab.engines.contact.cone import displacement_jacobian, solve_cone
from hipstab.engines.contact.woodbury import WOODBURY_MAX, StickBase
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .test_cone import _top_load, build_plug, probe_peak


@pytest.fixture(scope="module")
def plug():
    return build_plug()


@pytest.fixture(scope="module")
def probed(plug):
    """The peak problem's equations (solve_cone's probe) at a loaded, slipping state."""
    probe, x0 = probe_peak(plug)
    return plug["system"], probe, x0


def _state(probed, seed, spread):
    system, probe, x0 = probed
    rng = np.random.default_rng(seed)
    x = x0 + rng.standard_normal(len(x0)) * spread * np.abs(x0).max()
    C, aux = probe["residual"](x, *probe["rho"])
    return system, probe, C, aux


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**31 - 1), spread=st.sampled_from([0.0, 0.02, 0.05, 0.3]))
def test_blocks_reproduce_the_jacobian_and_the_step_is_the_dense_solve(probed, seed, spread):
    """For random iterates (open, stuck and slipping pairs mixed): Coef J₀ + L equals the dense
    Jacobian row by row, and the Woodbury step solves J dx = −C to the LU's backward error."""
    system, probe, C, aux = _state(probed, seed, spread)
    rho = probe["rho"]
    J = probe["jacobian"](aux, *rho)
    coef, loc = probe["blocks"](aux, *rho)
    m = system.m
    _, Dd, E_rows, locked = displacement_jacobian(system)
    J0 = np.vstack([Dd[:m], -Dd[m:], E_rows])
    lk = np.concatenate([m + np.flatnonzero(locked[:, 0]), 2 * m + np.flatnonzero(locked[:, 1])])
    J0[lk] = 0.0
    J0[lk, lk] = 1.0
    rebuilt = J0.copy()
    for c in range(3):
        rows = c * m + np.arange(m)
        rebuilt[rows] = sum(coef[:, c, j, None] * J0[j * m + np.arange(m)] for j in range(3))
        for j in range(3):
            rebuilt[rows, j * m + np.arange(m)] += loc[:, c, j]
    assert np.abs(rebuilt - J).max() <= 1e-12 * np.abs(J).max()
    stats = {"refinements": 0}
    dx = StickBase(Dd, E_rows, locked).step(coef, loc, C, Dd, E_rows, stats)
    r = 3 * (~aux[1]).sum() + 2 * (aux[3] & ~locked.any(axis=1)).sum()
    if r > WOODBURY_MAX * len(C):
        assert dx is None                    # declined: the caller factorises
        return
    assert dx is not None and stats["refinements"] <= 3
    ref = np.linalg.solve(J, -C)
    assert np.abs(J @ dx + C).max() <= 1e-11 * (np.abs(J).sum(axis=1).max() * np.abs(dx).max() + np.abs(C).max())
    cond = np.linalg.cond(J)
    assert np.abs(dx - ref).max() <= cond * 1e-13 * np.abs(ref).max()


def test_a_jacobian_not_of_the_form_is_declined(probed):
    system, probe, C, aux = _state(probed, 1, 0.02)
    coef, loc = probe["blocks"](aux, *probe["rho"])
    _, Dd, E_rows, locked = displacement_jacobian(system)
    stuck = np.flatnonzero(aux[2])[0]
    coef[stuck, 1, 0] = 1.0                  # an off-diagonal coefficient in a row without L
    assert StickBase(Dd, E_rows, locked).step(coef, loc, C, Dd, E_rows, {"refinements": 0}) is None


def test_woodbury_and_lu_paths_give_the_same_states(plug, monkeypatch):
    """Rest, loaded peak and an over-capacity push on the plug: the same statuses, forces,
    displacements and Newton steps with and without the Woodbury steps, and the same verdict
    (friction capacity exceeded) where no equilibrium exists."""
    system, pairs = plug["system"], plug["pairs"]
    mu, delta = 0.4, 0.01
    states = {}
    for wb in (True, False):
        monkeypatch.setattr(cone, "WOODBURY", wb)
        rest = solve_cone(system, np.zeros(plug["solid"].n_dofs), -delta, mu, pairs.area)
        cap = mu * rest.force_n.sum()
        f = _top_load(plug, 0.5 * cap, 0.2 * cap, 0.2 * cap * plug["R"])
        peak = solve_cone(system, f, -delta, mu, pairs.area, u_ref=rest.u, lam0=rest.force_n,
                          z0=-rest.force_t, alpha0=rest.rigid)
        over = solve_cone(system, _top_load(plug, 1.5 * cap, 0.0, 0.0), -delta, mu, pairs.area,
                          u_ref=rest.u, lam0=rest.force_n, z0=-rest.force_t, alpha0=rest.rigid)
        states[wb] = (rest, peak, over)
    (rest, peak, over), (rest0, peak0, over0) = states[True], states[False]
    assert rest.timings["steps_woodbury"] > 0 and peak.timings["steps_woodbury"] > 0
    assert rest0.timings["steps_woodbury"] == 0 and rest0.timings["steps_single"] > 0
    scale = rest0.force_n.max()
    for a, b in ((rest, rest0), (peak, peak0)):
        assert a.converged and b.converged
        assert np.array_equal(a.status_code, b.status_code) and a.iterations == b.iterations
        assert np.abs(a.force_n - b.force_n).max() <= 1e-8 * scale
        assert np.abs(a.force_t - b.force_t).max() <= 1e-8 * scale
        assert np.abs(a.u - b.u).max() <= 1e-10
    assert (peak.status == "slip").any() and (peak.status == "stick").any()
    assert not over.converged and over.reason == over0.reason and "friction capacity exceeded" in over.reason
