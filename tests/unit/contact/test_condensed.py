"""Condensed contact: the flexibility, rigid modes and recovery are exact; the Alart–Curnier
Newton agrees with the reference Uzawa solver, converges in few steps at interlocked sites
(μ = 50) from zero and from a warm start, and keeps the contact laws at every pair."""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hipstab.engines.contact import Condensation, solve_contact
from hipstab.engines.contact.uzawa import solve_contact_uzawa
from hipstab.engines.fem.assembly import stiffness
from hipstab.engines.fem.solve import free_dofs
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel
from hipstab.plugins.global_sideplate.model import SideplateModel

MODELS = {
    "axisym": (AxisymModel(), {"axial_N": 10000.0}),
    "sideplate": (SideplateModel(), {"moment_Nmm": 80000.0, "axial_N": 750.0}),
}


def _setup(name, level="coarse"):
    model, loads = MODELS[name]
    g = model.build(level, M["titanium"])
    E, nu = g.element_materials()
    K = stiffness(g.mesh, E, nu, g.axisymmetric)
    system = Condensation(K, g.fixed_dofs, g.interface.pairs, g.mesh.nodes)
    return model, g, K, system, model.loads(g, **loads).ravel()


@pytest.fixture(scope="module", params=sorted(MODELS))
def setup(request):
    return _setup(request.param)


def test_rigid_modes_of_the_floating_stem():
    assert _setup("axisym")[3].k == 1      # axial translation only (hoop strain holds u_r)
    assert _setup("sideplate")[3].k == 3   # two translations and the in-plane rotation


def test_recovered_displacement_solves_the_full_system(setup):
    """u = K⁺(f + Bᵀr) + Rα satisfies K u = f + Bᵀ r wherever the load is self-equilibrated,
    and B u equals the condensed prediction B K⁺ f + W r + BR α."""
    _, g, K, system, f = setup
    rng = np.random.default_rng(0)
    r = rng.normal(size=2 * system.m) * 100.0
    # make f + Bᵀ r self-equilibrated for the stem: subtract its rigid-mode components
    load = f + system.B.T @ r
    R = system.R
    load -= R @ np.linalg.lstsq(R.T @ R, R.T @ load, rcond=None)[0]
    fe = load - system.B.T @ r
    alpha = rng.normal(size=system.k)
    u = system.displacement(fe, r, alpha)
    fr = free_dofs(K.shape[0], g.fixed_dofs)
    res = (K @ u - fe - system.B.T @ r)[fr]
    assert np.abs(res).max() <= 1e-8 * np.abs(load).max()
    pred = system.B @ system.particular(fe) + system.W @ r + system.BR @ alpha
    assert np.allclose(system.B @ u, pred, rtol=1e-9, atol=1e-12 * np.abs(pred).max())


def test_flexibility_is_symmetric_positive_definite(setup):
    W = setup[3].W
    assert np.allclose(W, W.T, rtol=0, atol=1e-12 * np.abs(W).max())
    assert np.linalg.eigvalsh(W).min() > 0


def _states(system, g, f, mu, delta=0.01):
    pr = g.interface.pairs
    rest = solve_contact(system, np.zeros_like(f), -delta, mu, pr.area)
    peak = solve_contact(system, f, -delta, mu, pr.area, u_ref=rest.u, lam0=rest.force_n,
                         z0=-rest.force_t, alpha0=rest.rigid)
    return rest, peak


@pytest.mark.parametrize("mu_kind", ["uniform", "interlocked"])
def test_agrees_with_the_reference_solver(setup, mu_kind):
    _, g, K, system, f = setup
    m = system.m
    mu = np.ones(m) if mu_kind == "uniform" else np.where(np.arange(m) % 3 == 0, 50.0, 0.8)
    rest, peak = _states(system, g, f, mu)
    assert rest.converged and peak.converged, (rest.reason, peak.reason)
    pr = g.interface.pairs
    ref_rest = solve_contact_uzawa(K, np.zeros_like(f), g.fixed_dofs, pr, -0.01, mu)
    ref_peak = solve_contact_uzawa(K, f, g.fixed_dofs, pr, -0.01, mu, u_ref=ref_rest.u,
                                   lam0=ref_rest.force_n, z0=-ref_rest.force_t)
    assert ref_rest.converged and ref_peak.converged
    # the reference stops at a constraint violation of 1e-7 mm: ρ·1e-7 mm ≈ 0.05 MPa at most
    for new, old in ((rest, ref_rest), (peak, ref_peak)):
        assert np.abs(new.pressure - old.pressure).max() < 0.05
        assert np.abs(new.shear - old.shear).max() < 0.05
        assert np.abs(new.u - old.u).max() < 1e-5 * np.abs(old.u).max()
        assert np.array_equal(new.status_code == 0, old.status_code == 0)


def test_interlocked_sites_converge_in_few_steps(setup):
    """f_eff = 50 everywhere (eq. 8 at τ_cap = 50 MPa, P < 1 MPa) with the interference
    overclosure: tens of Newton steps at most, from zero and from the rest state."""
    _, g, _, system, f = setup
    mu = np.full(system.m, 50.0)
    rest, peak = _states(system, g, f, mu)
    assert rest.converged and peak.converged
    assert rest.iterations <= 20 and peak.iterations <= 20, (rest.iterations, peak.iterations)
    cold = solve_contact(system, f, -0.01, mu, g.interface.pairs.area, u_ref=rest.u)
    assert cold.converged and cold.iterations <= 30
    assert np.abs(cold.pressure - peak.pressure).max() < 1e-6 * max(peak.pressure.max(), 1.0)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(scale=st.floats(0.0, 1.5), mu_max=st.floats(0.0, 50.0), delta=st.floats(0.0, 0.02),
       seed=st.integers(0, 2**16))
def test_contact_laws_on_the_sideplate_model(scale, mu_max, delta, seed):
    model, g, _, system, f = SIDEPLATE
    mu = mu_max * np.random.default_rng(seed).uniform(0.0, 1.0, system.m)
    rest, peak = _states(system, g, f * scale, mu, delta)
    for c in (rest, peak):
        if not c.converged:
            assert "friction capacity" in c.reason or "max_slip" in c.reason, c.reason
            continue
        assert np.all(c.gap >= -1e-6) and np.all(c.force_n >= 0)
        assert np.all(np.abs(c.force_t) <= mu * c.force_n * (1 + 1e-9) + 1e-9)
        closed = c.force_n > 0
        assert np.all(np.abs(c.gap[closed]) <= 1e-6)        # complementarity
        slip = c.status == "slip"
        if c.timings.get("fallback"):  # the reference solver's stated tolerance: ρ·1e-7 mm ≈ 0.05 MPa
            rtol, atol = 1e-3, 0.05 * g.interface.pairs.area[slip]
        else:
            rtol, atol = 1e-6, 1e-6
        assert np.allclose(np.abs(c.force_t[slip]), mu[slip] * c.force_n[slip], rtol=rtol, atol=atol)


SIDEPLATE = _setup("sideplate")


def test_fallback_when_the_semismooth_stages_cycle(setup, monkeypatch):
    """With every semismooth stage exhausted the state comes from the augmented-Lagrangian
    solver on the full system: the same state as the condensed Newton's (reference
    tolerance), flagged in the timings, with its rigid-mode amplitudes recovered."""
    import hipstab.engines.contact.newton as newton
    import hipstab.engines.contact.solver as solver

    _, g, K, system, f = setup
    mu = np.where(np.arange(system.m) % 3 == 0, 50.0, 0.8)
    rest, peak = _states(system, g, f, mu)
    monkeypatch.setattr(newton, "RHO_STAGES", ())
    pr = g.interface.pairs
    fb = solver.solve_contact(system, f, -0.01, mu, pr.area, u_ref=rest.u, lam0=rest.force_n,
                              z0=-rest.force_t, alpha0=rest.rigid)
    assert fb.converged and "fallback" in fb.reason and fb.timings["fallback"] == 1
    assert np.abs(fb.pressure - peak.pressure).max() < 0.05
    assert np.abs(fb.u - peak.u).max() < 1e-5 * np.abs(peak.u).max()
    r = np.concatenate([fb.force_n, fb.force_t])
    # the reference's own equilibrium tolerance is in forces (its inner Newton may stop on a
    # stalled line search at uzawa.STALL_TOL × its load scale), and the recovered state differs
    # from the reference's u by exactly K⁺ of that residual: nothing is added by the recovery
    from hipstab.engines.contact import uzawa

    fr = free_dofs(K.shape[0], g.fixed_dofs)
    res = (K @ fb.u - f - system.B.T @ r)[fr]
    c = float(np.mean(np.abs(K.diagonal()[np.concatenate([2 * pr.bone, 2 * pr.bone + 1])])))
    fscale = max(np.abs(f[fr]).max(), c * 0.01)                 # uzawa's load scale
    assert np.abs(res).max() <= uzawa.STALL_TOL * fscale
    diff = system.displacement(f, r, fb.rigid) - fb.u
    pins = np.concatenate([b.dofs[b.pins] for b in system.bodies])  # they carry Rᵀ res
    away = ~np.isin(fr, pins)
    assert np.allclose((K @ diff)[fr][away], -res[away], rtol=0, atol=1e-9 * fscale)


@pytest.mark.parametrize("mu_kind", ["uniform", "interlocked"])
def test_condensed_reference_solver_is_the_full_one(setup, mu_kind):
    """The augmented-Lagrangian reference on the interface (the fallback's first try) runs
    the full solver's algorithm: the same outer iterations and the same states."""
    from hipstab.engines.contact.uzawa import solve_contact_uzawa_condensed

    _, g, K, system, f = setup
    m, pr = system.m, g.interface.pairs
    mu = np.ones(m) if mu_kind == "uniform" else np.where(np.arange(m) % 3 == 0, 50.0, 0.8)
    full_rest = solve_contact_uzawa(K, np.zeros_like(f), g.fixed_dofs, pr, -0.01, mu)
    full_peak = solve_contact_uzawa(K, f, g.fixed_dofs, pr, -0.01, mu, u_ref=full_rest.u,
                                    lam0=full_rest.force_n, z0=-full_rest.force_t)
    rest = solve_contact_uzawa_condensed(system, np.zeros_like(f), -0.01, mu)
    peak = solve_contact_uzawa_condensed(system, f, -0.01, mu, u_ref=rest.u, lam0=rest.force_n,
                                         z0=-rest.force_t)
    # both stop when an outer update changes the forces by ≤ ρ·tol_gap (ρ = the mean bone
    # diagonal, tol_gap 1e-7 mm): their tractions agree to that over the smallest pair area
    c = float(np.mean(np.abs(K.diagonal()[np.concatenate([2 * pr.bone, 2 * pr.bone + 1])])))
    tol = c * 1e-7 / pr.area.min()
    for new, old in ((rest, full_rest), (peak, full_peak)):
        assert new.converged and old.converged, (new.reason, old.reason)
        assert abs(new.iterations - old.iterations) <= 2, (new.iterations, old.iterations)
        assert np.abs(new.pressure - old.pressure).max() < tol
        assert np.abs(new.shear - old.shear).max() < tol
        # the full solver reports its primal u, this one u of the reported forces: they
        # differ by the constraint tolerance (1e-7 mm), through the stem's rigid motion
        assert np.abs(new.u - old.u).max() < max(1e-6, 1e-5 * np.abs(old.u).max())
        # open sets away from the open/closed margin (stick/slip is told apart by a 1e-6 mm
        # slip, below the u difference above)
        loaded = np.maximum(new.pressure, old.pressure) > 1e-3
        assert np.array_equal(new.status_code[loaded] == 0, old.status_code[loaded] == 0)
    # its rigid amplitudes reproduce u
    r = np.concatenate([peak.force_n, peak.force_t])
    assert np.allclose(system.displacement(f, r, peak.rigid), peak.u, rtol=0,
                       atol=1e-5 * np.abs(peak.u).max())


def test_no_equilibrium_is_never_reported_as_converged(setup, monkeypatch):
    """A load far beyond what μ = 0.05 carries: the full reference slides away (capacity
    exceeded); the interface reference finds the same by the work balance of a rigid slide
    (no full-system solve); solve_contact reports the failure, never a state."""
    from hipstab.engines.contact.uzawa import solve_contact_uzawa_condensed

    _, g, K, system, f = setup
    mu, pr = np.full(system.m, 0.05), g.interface.pairs
    rest = solve_contact(system, np.zeros_like(f), -0.001, mu, pr.area)
    assert rest.converged
    start = dict(u_ref=rest.u, lam0=rest.force_n, z0=-rest.force_t)
    full = solve_contact_uzawa(K, 50.0 * f, g.fixed_dofs, pr, -0.001, mu, **start)
    assert not full.converged and "friction capacity exceeded" in full.reason, full.reason
    iface = solve_contact_uzawa_condensed(system, 50.0 * f, -0.001, mu, **start)
    assert not iface.converged and "friction capacity exceeded" in iface.reason, iface.reason
    c = solve_contact(system, 50.0 * f, -0.001, mu, pr.area, alpha0=rest.rigid, **start)
    assert not c.converged and "friction capacity exceeded" in c.reason, c.reason
    import hipstab.engines.contact.newton as newton
    import hipstab.engines.contact.solver as solver

    monkeypatch.setattr(solver, "INTERFACE_REFERENCE_FIRST", True)
    c = solve_contact(system, 50.0 * f, -0.001, mu, pr.area, alpha0=rest.rigid, **start)
    assert not c.converged and "friction capacity exceeded" in c.reason, c.reason
    assert c.timings["fallback"] == 1 and c.timings["fallback_full"] == 0   # decided on the interface


def test_unrestrained_is_the_work_balance_of_a_rigid_slide():
    """One floating body with one rigid mode (axial slide), two pairs along it: no pair
    opens or closes when it slides, so it is unbounded iff the load exceeds Σ b."""
    from hipstab.engines.contact.uzawa import _unrestrained

    BR = np.array([[0.0], [0.0], [1.0], [1.0]])     # gaps unchanged, both slips = β
    for load, bounds, expected in ((10.0, [4.0, 5.0], True), (10.0, [6.0, 5.0], False),
                                   (-10.0, [4.0, 5.0], True), (0.0, [0.0, 0.0], False)):
        assert _unrestrained(BR, np.array([load]), np.array(bounds), 2) is expected
    # a slide that closes a pair is no escape, one that opens it is
    assert not _unrestrained(np.array([[-1.0], [0.0], [1.0], [1.0]]), np.array([10.0]), np.array([4.0, 5.0]), 2)
    assert _unrestrained(np.array([[1.0], [0.0], [1.0], [1.0]]), np.array([10.0]), np.array([4.0, 5.0]), 2)


def test_fallback_goes_to_the_full_system_when_the_interface_iteration_stalls(setup, monkeypatch):
    import hipstab.engines.contact.newton as newton
    import hipstab.engines.contact.solver as solver
    import hipstab.engines.contact.uzawa as uzawa

    monkeypatch.setattr(solver, "INTERFACE_REFERENCE_FIRST", True)
    _, g, _, system, f = setup
    mu = np.where(np.arange(system.m) % 3 == 0, 50.0, 0.8)
    rest, peak = _states(system, g, f, mu)
    monkeypatch.setattr(newton, "RHO_STAGES", ())
    real = uzawa.solve_contact_uzawa_condensed
    monkeypatch.setattr(solver, "solve_contact_uzawa_condensed",  # the fallback solver calls
                        lambda *a, **k: real(*a, **{**k, "max_newton": 0}))
    pr = g.interface.pairs
    fb = solver.solve_contact(system, f, -0.01, mu, pr.area, u_ref=rest.u, lam0=rest.force_n,
                              z0=-rest.force_t, alpha0=rest.rigid)
    assert fb.converged and fb.timings["fallback_full"] == 1
    assert np.abs(fb.pressure - peak.pressure).max() < 0.05


def test_without_confirm_a_failed_newton_is_returned_as_it_is(setup):
    """confirm=False: the Newton iteration's failure comes back without the reference
    solver (no fallback in the timings); an equilibrium beyond max_slip is flagged slipped."""
    _, g, _, system, f = setup
    mu, pr = np.full(system.m, 0.05), g.interface.pairs
    rest = solve_contact(system, np.zeros_like(f), -0.001, mu, pr.area)
    start = dict(u_ref=rest.u, lam0=rest.force_n, z0=-rest.force_t, alpha0=rest.rigid)
    c = solve_contact(system, 50.0 * f, -0.001, mu, pr.area, confirm=False, **start)
    assert not c.converged and not c.slipped and "fallback" not in c.timings
    ok = solve_contact(system, f, -0.01, 1.0, pr.area, **start)
    assert ok.converged and not ok.slipped
    tight = 0.5 * np.abs(ok.slip).max()
    s = solve_contact(system, f, -0.01, 1.0, pr.area, max_slip=tight, **start)
    assert s.slipped and not s.converged and "exceeds max_slip" in s.reason


@pytest.mark.parametrize("name", sorted(MODELS))
def test_dissection_order_and_the_lu_give_the_substructured_flexibility(name):
    """The LU's interior order (bisection along the body, separators after the halves) is a
    permutation of the interior, and the LU's W equals the nested dissection's."""
    from hipstab.engines.contact.condensed import _dissection_order

    _, g, K, system, _ = _setup(name, "default")
    body = max(system.bodies, key=lambda b: len(b.dofs))
    Kb = sp.csr_matrix(K)[body.dofs][:, body.dofs]
    xy = g.mesh.nodes[body.dofs // 2]
    idx = np.arange(len(body.dofs))
    order = _dissection_order(Kb, xy, idx, leaf=40)
    assert np.array_equal(np.sort(order), idx)
    sub = Condensation(K, g.fixed_dofs, g.interface.pairs, g.mesh.nodes, method="substructure")
    assert np.abs(sub.W - system.W).max() <= 1e-9 * np.abs(system.W).max()


def test_dissection_order_cuts_a_square_along_both_axes():
    """On a square grid (5-point Laplacian, 40 × 40) the order bisects across whichever extent
    is longer, so its LU fill is half the banded (natural) order's; one axis only (the x
    coordinates squashed) would be worse than the band."""
    from hipstab.engines.contact.condensed import _dissection_order

    n = 40
    T = sp.diags([-1.0, 2.1, -1.0], [-1, 0, 1], (n, n))
    A = sp.csr_matrix(sp.kron(sp.identity(n), T) + sp.kron(T, sp.identity(n)))
    xy = np.array([(i, j) for j in range(n) for i in range(n)], float)

    def fill(order):
        lu = spla.splu(A[order][:, order].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0,
                       options=dict(SymmetricMode=True))
        return lu.L.nnz + lu.U.nnz

    idx = np.arange(n * n)
    order = _dissection_order(A, xy, idx, leaf=20)
    assert np.array_equal(np.sort(order), idx)
    assert fill(order) < 0.6 * fill(idx)
    squashed = xy * [1e-6, 1.0]
    assert fill(_dissection_order(A, squashed, idx, leaf=20)) > fill(idx)


def test_an_uncapped_interlock_mu_infinite_sticks_and_stays_finite(setup):
    """μ = ∞ at half of the pairs (seen with τ_cap "none", the uncapped interlock):
    the semismooth Newton converges without the reference solver and without a NaN or a
    floating-point warning (∞·0 at open pairs), and no closed pair with μ = ∞ slips."""
    import warnings

    from hipstab.engines.contact.solver import SLIP

    _, g, _, system, f = setup
    pairs = g.interface.pairs
    mu = np.full(system.m, 0.5)
    mu[::2] = np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        rest = solve_contact(system, np.zeros_like(f), -0.01, mu, pairs.area)
        peak = solve_contact(system, f, -0.01, mu, pairs.area, u_ref=rest.u, lam0=rest.force_n,
                             z0=-rest.force_t, alpha0=rest.rigid)
    assert rest.converged and peak.converged
    assert not peak.timings.get("fallback", 0) and np.isfinite(peak.u).all()
    bonded = np.isinf(mu) & (peak.force_n > 0)
    assert bonded.any() and (peak.status_code[bonded] != SLIP).all()
    assert np.isfinite(peak.force_t).all()


@pytest.mark.parametrize("mu_kind", ["uniform", "interlocked"])
def test_the_stick_predictor_changes_the_path_not_the_state(setup, mu_kind, monkeypatch):
    """A warm start begins from the stick predictor with its return map: the peak state is
    the one the Newton finds from the rest forces alone (same forces to the solver's
    tolerance), in no more Newton steps than from the rest forces (its own solve counted as
    one more), and the predictor's start lies in the Coulomb cone."""
    import hipstab.engines.contact.newton as newton
    import hipstab.engines.contact.solver as solver

    _, g, _, system, f = setup
    m, pr = system.m, g.interface.pairs
    mu = np.full(m, 0.6) if mu_kind == "uniform" else np.where(np.arange(m) % 3 == 0, 50.0, 0.8)
    rest, with_pred = _states(system, g, f, mu)
    seen = {}
    original = solver._stick_predictor

    def spy(x, *args):
        out, taken = original(x, *args)
        seen["start"] = out
        return out, taken

    monkeypatch.setattr(solver, "_stick_predictor", spy)
    solver.solve_contact(system, f, -0.01, mu, pr.area, u_ref=rest.u, lam0=rest.force_n,
                         z0=-rest.force_t, alpha0=rest.rigid)
    lam, z = seen["start"][:m], seen["start"][m:2 * m]
    assert np.all(lam >= 0) and np.all(np.abs(z) <= mu * lam * (1 + 1e-12) + 1e-12)
    monkeypatch.setattr(solver, "_stick_predictor", lambda x, *a: (x, 0))
    without = solver.solve_contact(system, f, -0.01, mu, pr.area, u_ref=rest.u, lam0=rest.force_n,
                                   z0=-rest.force_t, alpha0=rest.rigid)
    assert with_pred.converged and without.converged
    scale = np.abs(without.force_n).max()
    assert np.abs(with_pred.force_n - without.force_n).max() <= 1e-6 * scale
    assert np.abs(with_pred.force_t - without.force_t).max() <= 1e-6 * scale
    assert with_pred.iterations <= without.iterations + 1, (with_pred.iterations, without.iterations)
