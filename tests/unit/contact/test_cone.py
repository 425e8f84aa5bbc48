"""3-D contact with the isotropic Coulomb cone: a shrink-fit cylinder's rest pressure against
Lamé, the cone law at every pair (property test: no tension, no penetration, |τ| ≤ μp, stick
pairs do not slip, slipping pairs sit on the cone opposing their slip), the push-out failure
report, and agreement with the 2-D axisymmetric model of the same cylinder."""

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from hipstab.engines.contact import pardiso
from hipstab.engines.contact.condensed import Condensation
from hipstab.engines.contact.cone import ConePairs, solve_cone
from hipstab.engines.fem import solid3d as S
from hipstab.engines.fem.gmsh3d import rod_in_tube
from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel

E_TUBE, E_ROD, NU = 17000.0, 110000.0, 0.3
SIZE_AXISYM = 4.0


def _pairs(solid, pp):
    bp, rp = pp[:, 0], pp[:, 1]
    P = solid.points
    r = np.hypot(P[bp, 0], P[bp, 1])
    on_side = np.abs(r - r.max()) < 1e-6        # the cylindrical face (not the rod's end face)
    bp, rp = bp[on_side], rp[on_side]
    n = np.column_stack([P[bp, 0], P[bp, 1], np.zeros(len(bp))]) / r[on_side, None]
    fac = S.boundary_facets(solid, bp)
    _, lumped = S.facet_area_weights(solid, fac)
    return ConePairs.from_normals(bp, rp, n, lumped[bp]), fac


def _materials(solid, names):
    return np.where(solid.region == names.index("tube"), E_TUBE, E_ROD)


def lame_shrink_fit(delta, R, b):
    """Plane-strain interference pressure of a solid rod (E_ROD) in a tube (E_TUBE)."""
    A, B = R * R / (b * b - R * R), R * R * b * b / (b * b - R * R)
    tube = (1 + NU) / E_TUBE * ((1 - 2 * NU) * A * R + B / R)
    rod = -(1 + NU) * (1 - 2 * NU) * R / E_ROD
    return delta / (tube - rod)


def test_shrink_fit_rest_pressure_matches_lame():
    R, b, L, delta = 10.0, 20.0, 5.0, 0.01
    solid, names, pp = rod_in_tube(R, b, (0.0, L), (0.0, L), size=4.0, quarter=True)
    P = solid.points
    tol = 1e-9
    fixed = np.concatenate([3 * np.flatnonzero(np.abs(P[:, 0]) < tol), 3 * np.flatnonzero(np.abs(P[:, 1]) < tol) + 1,
                            3 * np.flatnonzero(np.abs(P[:, 2]) < tol) + 2, 3 * np.flatnonzero(np.abs(P[:, 2] - L) < tol) + 2])
    pairs, fac = _pairs(solid, pp)
    system = Condensation(S.stiffness(solid, _materials(solid, names), NU), fixed, pairs, P)
    st_ = solve_cone(system, np.zeros(solid.n_dofs), -delta, 0.4, pairs.area)
    assert st_.converged, st_.reason
    p = lame_shrink_fit(delta, R, b)
    F = np.zeros(solid.n_points)
    F[pairs.bone] = st_.force_n
    pt = S.patch_traction(solid, fac, F)[pairs.bone]
    assert np.isclose(st_.force_n.sum(), p * np.pi / 2 * R * L, rtol=2e-3)
    assert np.abs(pt / p - 1).max() < 0.02, (pt.min() / p, pt.max() / p)
    # no load: no sizeable slip (only vertex pairs, whose consistent force on a quadratic
    # facet is ≈ 0 and whose cone is therefore tiny, slip by round-off-sized amounts)
    assert st_.slip_magnitude.max() < 1e-3 * delta
    check_cone_law(st_, 0.4)


@pytest.fixture(scope="module")
def plug():
    return build_plug()


def build_plug():
    """A rod (floating: six rigid modes) pressed into a tube held at its outer surface."""
    R, b, L = 5.0, 9.0, 10.0
    solid, names, pp = rod_in_tube(R, b, (0.0, L), (0.0, L + 3.0), size=3.5)
    P = solid.points
    r = np.hypot(P[:, 0], P[:, 1])
    tube_pts = np.unique(solid.tets[solid.region == names.index("tube")])
    fixed = solid.dofs(tube_pts[np.abs(r[tube_pts] - b) < 1e-6]).ravel()
    pairs, _ = _pairs(solid, pp)
    system = Condensation(S.stiffness(solid, _materials(solid, names), NU), fixed, pairs, P)
    rod_pts = np.unique(solid.tets[solid.region == names.index("rod")])
    top = rod_pts[np.abs(P[rod_pts, 2] - (L + 3.0)) < 1e-6]
    fac = S.boundary_facets(solid, top)
    return dict(solid=solid, system=system, pairs=pairs, top_facets=fac, R=R, b=b, L=L)


def _top_load(plug, Fz, Fx, Mz):
    """Uniform axial and lateral traction and a torsional one (τ ∝ r) on the rod's top face."""
    R = plug["R"]
    area, polar = np.pi * R**2, np.pi * R**4 / 2

    def traction(x, n):
        return np.stack([Fx / area - Mz * x[1] / polar, -Mz * x[0] / polar * -1.0 + 0 * x[0],
                         -Fz / area + 0 * x[0]])

    return S.traction_load(plug["solid"], plug["top_facets"], traction)


def check_cone_law(state, mu, tol_gap=1e-6):
    p, tau, gap = state.force_n, state.force_t, state.gap
    mu = np.broadcast_to(np.asarray(mu, float), p.shape)      # a scalar or one per pair
    tmag = np.linalg.norm(tau, axis=1)
    smag = state.slip_magnitude
    assert np.all(gap >= -tol_gap)                                # no penetration
    assert np.all(p >= 0)                                         # no tension
    assert np.all(p[gap > 10 * tol_gap] == 0)                     # open pairs carry nothing
    assert np.all(tmag <= mu * p * (1 + 1e-9) + 1e-12)            # inside the isotropic cone
    stick, slip = state.status == "stick", state.status == "slip"
    assert np.all(smag[stick] <= 1e-5)
    # slipping pairs: on the cone (to the solver tolerance) and opposing the slip
    big = slip & (smag > 1e-5)
    assert np.allclose(tmag[big], mu[big] * p[big], rtol=2e-3, atol=1e-3 * p.max())
    cos = np.einsum("ij,ij->i", tau[big], state.slip[big]) / np.maximum(tmag[big] * smag[big], 1e-300)
    assert np.all(cos[tmag[big] > 1e-3 * p.max()] < -0.99)


@settings(max_examples=8, deadline=None, phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mu=st.floats(0.1, 1.0), delta=st.floats(0.002, 0.02), fz=st.floats(-0.6, 0.6),
       fx=st.floats(-0.3, 0.3), mz=st.floats(-0.3, 0.3))
def test_cone_law_holds_at_every_pair(plug, mu, delta, fz, fx, mz):
    system, pairs = plug["system"], plug["pairs"]
    rest = solve_cone(system, np.zeros(plug["solid"].n_dofs), -delta, mu, pairs.area)
    assert rest.converged, rest.reason
    check_cone_law(rest, mu)
    cap = mu * rest.force_n.sum()          # what the interface's friction can carry, N
    f = _top_load(plug, fz * cap, fx * cap, mz * cap * plug["R"])
    peak = solve_cone(system, f, -delta, mu, pairs.area, u_ref=rest.u, lam0=rest.force_n,
                      z0=-rest.force_t, alpha0=rest.rigid)
    assert peak.converged, peak.reason
    check_cone_law(peak, mu)
    # equilibrium of the rod: the pair forces balance the applied load, to what the solver's
    # final projection onto the cone (open pairs to 0, |τ| to μp) may move them: at most the
    # gap tolerance 1e-7 mm times each pair row's stiffness 1/W_ii (a hypothesis example,
    # μ 0.12, δ 0.002, fz 0.2, was off by 1.35e-6 of its capacity, 5.4e-4 N, against this
    # bound's 0.9 N; a lost force component would be off by O(cap))
    fb = -(peak.force_n[:, None] * pairs.normal + peak.force_t[:, :1] * pairs.t1 + peak.force_t[:, 1:] * pairs.t2)
    projection = 1e-7 * (1.0 / np.diag(system.W)).sum()
    assert np.allclose(fb.sum(axis=0) + f.reshape(-1, 3).sum(axis=0), 0.0, atol=1e-6 * cap + projection)


def test_push_out_beyond_capacity_is_reported(plug):
    system, pairs = plug["system"], plug["pairs"]
    mu, delta = 0.3, 0.01
    rest = solve_cone(system, np.zeros(plug["solid"].n_dofs), -delta, mu, pairs.area)
    cap = mu * rest.force_n.sum()
    below = solve_cone(system, _top_load(plug, 0.8 * cap, 0.0, 0.0), -delta, mu, pairs.area,
                       u_ref=rest.u, lam0=rest.force_n, z0=-rest.force_t, alpha0=rest.rigid)
    assert below.converged, below.reason
    above = solve_cone(system, _top_load(plug, 1.5 * cap, 0.0, 0.0), -delta, mu, pairs.area,
                       u_ref=rest.u, lam0=rest.force_n, z0=-rest.force_t, alpha0=rest.rigid)
    assert not above.converged
    assert "friction capacity exceeded" in above.reason


def test_agrees_with_the_axisymmetric_model_of_the_same_cylinder():
    model = AxisymModel(bone_length=30.0, stem_tip_z=10.0, stem_top_z=40.0)
    mu, delta, axial = 0.4, 0.01, 2000.0
    g = model.build("default", M["titanium"])
    r2 = two_state_analysis(g, mu, delta, model.loads(g, axial_N=axial))
    assert r2.equilibrium, r2.reason
    s = g.interface.s
    mid = np.abs(s - 0.5) < 0.2
    p2 = r2.rest.pressure[mid].mean()
    top2 = g.load_sets["stem_top"]
    w2 = r2.peak.u.reshape(-1, 2)[top2, 1].mean() - r2.rest.u.reshape(-1, 2)[top2, 1].mean()

    ri, ro = model.bone_inner_radius, model.bone_outer_radius
    solid, names, pp = rod_in_tube(ri, ro, (0.0, 30.0), (10.0, 40.0), size=SIZE_AXISYM)
    P = solid.points
    tube_pts = np.unique(solid.tets[solid.region == names.index("tube")])
    bottom = tube_pts[np.abs(P[tube_pts, 2]) < 1e-9]
    # bottom u_z = 0 (as in 2-D) plus three determinate pins against the in-plane rigid modes,
    # each along the hoop direction at its point (zero there by symmetry)
    def at(x, y):
        return bottom[np.argmin(np.hypot(P[bottom, 0] - x, P[bottom, 1] - y))]
    fixed = np.concatenate([3 * bottom + 2, [3 * at(0.0, ro), 3 * at(0.0, -ro), 3 * at(ro, 0.0) + 1]])
    pairs, fac = _pairs(solid, pp)
    mat = {"tube": M["bone"], "rod": M["titanium"]}
    E = np.array([mat[names[k]].E_MPa for k in solid.region])
    nu = np.array([mat[names[k]].nu for k in solid.region])
    system = Condensation(S.stiffness(solid, E, nu), fixed, pairs, P)
    assert system.k == 6                                  # the stem floats
    rest = solve_cone(system, np.zeros(solid.n_dofs), -delta, mu, pairs.area)
    assert rest.converged, rest.reason
    rod_pts = np.unique(solid.tets[solid.region == names.index("rod")])
    top = rod_pts[np.abs(P[rod_pts, 2] - 40.0) < 1e-9]
    f = S.traction_load(solid, S.boundary_facets(solid, top),
                        lambda x, n: np.stack([0 * x[0], 0 * x[0], -axial / (np.pi * ri**2) + 0 * x[0]]))
    peak = solve_cone(system, f, -delta, mu, pairs.area, u_ref=rest.u, lam0=rest.force_n,
                      z0=-rest.force_t, alpha0=rest.rigid)
    assert peak.converged, peak.reason
    F = np.zeros(solid.n_points)
    F[pairs.bone] = rest.force_n
    pt = S.patch_traction(solid, fac, F)[pairs.bone]
    zb = P[pairs.bone, 2]
    s3 = (30.0 - zb) / 20.0
    p3 = pt[np.abs(s3 - 0.5) < 0.2].mean()
    assert abs(p3 / p2 - 1) < 0.03, (p3, p2)
    w3 = (peak.u - rest.u).reshape(-1, 3)[top, 2].mean()
    print(f"3-D vs axisymmetric: rest pressure {p3:.3f} / {p2:.3f} MPa, push-in {w3 * 1e3:.3f} / {w2 * 1e3:.3f} µm")
    assert abs(w3 / w2 - 1) < 0.05, (w3, w2)


@pytest.mark.parametrize("method", ["substructure", "pardiso"])
def test_substructured_condensation_equals_the_natural_order_lu(plug, method):
    """The slab Schur complement (:mod:`hipstab.engines.contact.schur`) and PARDISO's
    (:mod:`hipstab.engines.contact.pardiso`) are the same W, and the same pinned solves, as the
    trailing block of the natural-order LU."""
    if method == "pardiso" and not pardiso.available():
        pytest.skip("MKL PARDISO is not installed here")
    lu = plug["system"]
    solid = plug["solid"]
    sub = Condensation(lu.K, lu.fixed, lu.pairs, solid.points, method=method)
    assert sub.k == lu.k == 6
    assert np.allclose(sub.W, lu.W, rtol=0, atol=1e-9 * np.abs(lu.W).max())
    f = _top_load(plug, 100.0, 30.0, 50.0)
    r = np.random.default_rng(1).standard_normal(lu.B.shape[0])
    # pinned solutions differ only by rigid modes when the pins differ; compare B K⁺ (f + Bᵀr)
    # on a self-equilibrated load (the contact's unknowns make it so)
    a = lu.B @ lu.particular(f + lu.B.T @ r)
    b = sub.B @ sub.particular(f + sub.B.T @ r)
    diff = a - b
    # the difference lies in the span of B R (rigid-mode differences between the pinnings)
    coef = np.linalg.lstsq(lu.BR, diff, rcond=None)[0]
    assert np.abs(diff - lu.BR @ coef).max() < 1e-8 * np.abs(a).max()


def probe_peak(plug):
    """(probe, x) of the plug's loaded peak problem (μ 0.4, δ 0.006 mm, 0.3 / 0.1 of the
    capacity axially / laterally, a torque): solve_cone's equations (``_probe``: residual,
    dense jacobian, blocks, ρ) and the rest state's unknowns x."""
    system, pairs = plug["system"], plug["pairs"]
    mu, delta = 0.4, 0.006
    rest = solve_cone(system, np.zeros(plug["solid"].n_dofs), -delta, mu, pairs.area)
    cap = mu * rest.force_n.sum()
    f = _top_load(plug, 0.3 * cap, 0.1 * cap, 0.2 * cap * plug["R"])
    probe = {}
    solve_cone(system, f, -delta, mu, pairs.area, u_ref=rest.u, max_newton=0, _probe=probe)
    return probe, np.concatenate([rest.force_n, -rest.force_t[:, 0], -rest.force_t[:, 1], rest.rigid])


def test_jacobian_matches_finite_differences_of_the_residual(plug):
    """The generalised Jacobian of the cone equations (slip rows with the turning direction)
    against central differences, at a state where pairs slip (FEBio's element self-check)."""
    probe, x = probe_peak(plug)
    res, jac, rho = probe["residual"], probe["jacobian"], probe["rho"]
    rng = np.random.default_rng(0)
    x = x + rng.standard_normal(len(x)) * 0.05 * np.abs(x).max()
    C, aux = res(x, *rho)
    assert aux[3].sum() > 20                      # many slipping pairs: the curved rows are tested
    J = jac(aux, *rho)
    v = rng.standard_normal(len(x)) * np.abs(x).max()
    h = 1e-8
    fd = (res(x + h * v, *rho)[0] - res(x - h * v, *rho)[0]) / (2 * h)
    # the sets must not change within ±h·v (else the check would cross a kink)
    for sign in (1, -1):
        a2 = res(x + sign * h * v, *rho)[1]
        assert all(np.array_equal(a2[i], aux[i]) for i in (1, 2, 3))
    assert np.abs(fd - J @ v).max() < 1e-5 * np.abs(J @ v).max()


def _same_state(a, b, scale):
    assert a.converged and b.converged, (a.reason, b.reason)
    assert np.array_equal(a.status_code, b.status_code)
    assert np.abs(a.force_n - b.force_n).max() <= 1e-8 * scale
    assert np.abs(a.force_t - b.force_t).max() <= 1e-8 * scale
    assert np.abs(a.pressure - b.pressure).max() <= 1e-8 * a.pressure.max()
    assert np.abs(a.shear - b.shear).max() <= 1e-8 * a.pressure.max()
    assert np.abs(a.u - b.u).max() <= 1e-10                  # mm; the tolerance is 1e-7 mm
    assert a.iterations == b.iterations


def test_mixed_and_double_paths_give_the_same_states(plug):
    system, pairs = plug["system"], plug["pairs"]
    mu, delta = 0.4, 0.01
    states = {}
    for mixed in (True, False):
        rest = solve_cone(system, np.zeros(plug["solid"].n_dofs), -delta, mu, pairs.area, mixed=mixed)
        cap = mu * rest.force_n.sum()
        f = _top_load(plug, 0.5 * cap, 0.2 * cap, 0.2 * cap * plug["R"])
        peak = solve_cone(system, f, -delta, mu, pairs.area, u_ref=rest.u, lam0=rest.force_n,
                          z0=-rest.force_t, alpha0=rest.rigid, mixed=mixed)
        over = solve_cone(system, _top_load(plug, 1.5 * cap, 0.0, 0.0), -delta, mu, pairs.area,
                          u_ref=rest.u, lam0=rest.force_n, z0=-rest.force_t, alpha0=rest.rigid,
                          mixed=mixed)
        states[mixed] = (rest, peak, over)
    (rest, peak, over), (rest0, peak0, over0) = states[True], states[False]
    assert rest.timings["steps_woodbury"] > 0 and "steps_woodbury" not in rest0.timings
    scale = rest0.force_n.max()
    _same_state(rest, rest0, scale)
    _same_state(peak, peak0, scale)
    assert (peak.status == "slip").any() and (peak.status == "stick").any()
    assert not over.converged and over.reason == over0.reason
    assert "friction capacity exceeded" in over.reason


@pytest.mark.parametrize("mu0, load", [(0.6, (0.7, 0.3, 0.2)), (3.0, (0.4, 0.2, 0.2))])
def test_a_start_from_a_nearby_solution_skips_the_predictor(plug, mu0, load):
    """The feedback loop's warm start: the peak state of friction μ (×(1 ± 3 %) per pair) from
    the converged peak forces of μ, without the elastic predictor, converges in ≤ 3 Newton
    steps (from rest: 7–9) to the same state (statuses equal; forces within 1e-4 of the
    largest normal force, both solves' tolerances), and obeys the cone law."""
    system, pairs = plug["system"], plug["pairs"]
    n, m = plug["solid"].n_dofs, len(pairs.area)
    mu = np.full(m, mu0)
    rest = solve_cone(system, np.zeros(n), -0.01, mu, pairs.area)
    cap = (mu * rest.force_n).sum()
    f = _top_load(plug, load[0] * cap, load[1] * cap, load[2] * cap * plug["R"])
    p1 = solve_cone(system, f, -0.01, mu, pairs.area, u_ref=rest.u, lam0=rest.force_n,
                    z0=-rest.force_t, alpha0=rest.rigid)
    mu2 = mu * (1 + 0.03 * np.random.default_rng(1).uniform(-1, 1, m))
    r2 = solve_cone(system, np.zeros(n), -0.01, mu2, pairs.area)
    cold = solve_cone(system, f, -0.01, mu2, pairs.area, u_ref=r2.u, lam0=r2.force_n,
                      z0=-r2.force_t, alpha0=r2.rigid)
    warm = solve_cone(system, f, -0.01, mu2, pairs.area, u_ref=r2.u, lam0=p1.force_n,
                      z0=-p1.force_t, alpha0=p1.rigid, predictor=False)
    assert cold.converged and warm.converged, (cold.reason, warm.reason)
    assert warm.iterations <= 3 < cold.iterations
    assert (warm.status == cold.status).all() and (warm.status == "slip").any()
    scale = cold.force_n.max()
    assert np.abs(warm.force_n - cold.force_n).max() < 1e-4 * scale
    assert np.abs(warm.force_t - cold.force_t).max() < 1e-4 * scale
    check_cone_law(warm, mu2)
