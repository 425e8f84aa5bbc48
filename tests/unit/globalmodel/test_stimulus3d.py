"""The remodeling stimulus of a 3-D analysis: the (…, 6) layout reduces to the 2-D stimuli on a
plane-strain and on an axisymmetric state, a stimulus written for 2-D components is refused,
and the stimulus at the surface points of a compound cylinder (a bone tube shrunk on a rod,
pressed from outside in the peak state: plane strain, quarter) against Lamé's closed form,
through the whole 3-D two-state analysis."""

import attrs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hipstab.science import stimuli
from hipstab.engines.contact.cone import ConePairs
from hipstab.engines.fem import solid3d as S
from hipstab.engines.fem.gmsh3d import rod_in_tube
from hipstab.config.materials import Material
from hipstab.globalmodel import two_state_analysis
from hipstab.globalmodel.protocol import GlobalGeometry, Interface
from hipstab.globalmodel.stimulus3d import components_3d, stimulus_3d, strain_energy_density_3d, volumetric_3d
from hipstab.globalmodel.surface3d import make_surface3d

finite = st.floats(-1e-2, 1e-2, allow_nan=False)


def _sym(a):
    return 0.5 * (a + np.swapaxes(a, -1, -2))


@settings(max_examples=40, deadline=None)
@given(hnp.arrays(float, (5, 3, 3), elements=finite), hnp.arrays(float, (5, 3, 3), elements=st.floats(-50, 50)))
def test_plane_strain_state_gives_the_2d_stimuli(e, s):
    e, s = _sym(e), _sym(s)
    e[:, 2, :] = e[:, :, 2] = 0.0                      # ε_zz = ε_xz = ε_yz = 0
    s[:, 0, 2] = s[:, 2, 0] = s[:, 1, 2] = s[:, 2, 1] = 0.0   # σ_zz free (it does no work)
    e2 = np.column_stack([e[:, 0, 0], e[:, 1, 1], e[:, 0, 1]])
    s2 = np.column_stack([s[:, 0, 0], s[:, 1, 1], s[:, 0, 1]])
    e6, s6 = components_3d(e), components_3d(s)
    assert np.allclose(volumetric_3d(e6, s6, 2.0), stimuli.volumetric(e2, s2, 2.0), rtol=1e-12, atol=0)
    assert np.allclose(strain_energy_density_3d(e6, s6, 2.0), stimuli.strain_energy_density(e2, s2, 2.0),
                       rtol=1e-12, atol=1e-18)


@settings(max_examples=40, deadline=None)
@given(st.floats(0, 2 * np.pi), hnp.arrays(float, (4,), elements=finite), hnp.arrays(float, (4,), elements=st.floats(-50, 50)))
def test_axisymmetric_state_in_its_cylindrical_frame_gives_the_axisymmetric_stimuli(phi, ea, sa):
    """(err, ezz, erz, ett) at angle φ: the Cartesian tensor R diag-block Rᵀ (x, y the radial
    and hoop directions at φ, z the axis) gives the axisymmetric S."""
    def tensor(c):
        t = np.zeros((3, 3))
        t[0, 0], t[2, 2], t[0, 2], t[1, 1] = c[0], c[1], c[2], c[3]
        t[2, 0] = c[2]
        R = np.array([[np.cos(phi), -np.sin(phi), 0], [np.sin(phi), np.cos(phi), 0], [0, 0, 1]])
        return R @ t @ R.T
    e6, s6 = components_3d(tensor(ea)), components_3d(tensor(sa))
    assert np.isclose(volumetric_3d(e6, s6), stimuli.volumetric(ea[None], sa[None])[0], rtol=1e-9, atol=1e-15)
    assert np.isclose(strain_energy_density_3d(e6, s6), stimuli.strain_energy_density(ea[None], sa[None])[0],
                      rtol=1e-9, atol=1e-12)


def test_a_2d_only_stimulus_is_refused_and_a_declared_one_is_taken():
    assert stimulus_3d(stimuli.volumetric) is volumetric_3d
    assert stimulus_3d(stimuli.strain_energy_density) is strain_energy_density_3d

    def plane_trace(e, s, factor=1.0):
        return factor * np.abs(e[..., 0] + e[..., 1])

    with pytest.raises(ValueError, match=r"plane_trace takes 2-D strain components only.*accepts_3d"):
        stimulus_3d(plane_trace)

    def trace6(e, s, factor=1.0):
        return factor * np.abs(e[..., :3].sum(axis=-1))

    trace6.accepts_3d = True
    assert stimulus_3d(trace6) is trace6


# --- the compound cylinder ---------------------------------------------------------------

A, B, L = 10.0, 20.0, 5.0
E_BONE, E_ROD, NU = 17000.0, 110000.0, 0.3
DELTA, Q = 0.01, 5.0            # interference (mm), outer pressure in the peak state (MPa)


def compound_cylinder_trace(q: float) -> float:
    """tr ε in the tube (uniform) of a plane-strain tube (a, b; E_BONE) bonded radially to a
    solid rod (E_ROD) under the outer pressure q: the interface pressure p_c makes the tube's
    and the rod's radial displacements at a equal. Tube: σ_rr = A' − B'/r², σ_θθ = A' + B'/r²
    with A' = (p_c a² − q b²)/(b² − a²), B' = (p_c − q) a² b²/(b² − a²), u_r = (1 + ν)/E
    ((1 − 2ν) A' r + B'/r); rod: u_r = −(1 + ν)(1 − 2ν) p_c r / E_rod. Plane strain
    (ε_zz = 0): tr ε = ε_rr + ε_θθ = 2 (1 + ν)(1 − 2ν) A' / E."""
    d = B * B - A * A

    def u_tube(pc):
        a_, b_ = (pc * A * A - q * B * B) / d, (pc - q) * A * A * B * B / d
        return (1 + NU) / E_BONE * ((1 - 2 * NU) * a_ * A + b_ / A)

    def u_rod(pc):
        return -(1 + NU) * (1 - 2 * NU) * pc * A / E_ROD

    # linear in p_c: solve u_tube(p) − u_rod(p) = 0
    f0, f1 = u_tube(0.0) - u_rod(0.0), u_tube(1.0) - u_rod(1.0)
    pc = -f0 / (f1 - f0)
    return 2 * (1 + NU) * (1 - 2 * NU) * (pc * A * A - q * B * B) / d / E_BONE


@pytest.fixture(scope="module")
def compound():
    solid, names, pp = rod_in_tube(A, B, (0.0, L), (0.0, L), size=4.0, quarter=True)
    solid = attrs.evolve(solid, names=tuple("bone" if n == "tube" else "stem" for n in names))
    P = solid.points
    bp, rp = pp[:, 0], pp[:, 1]
    r = np.hypot(P[bp, 0], P[bp, 1])
    side = np.abs(r - A) < 1e-6
    bp, rp = bp[side], rp[side]
    n = np.column_stack([P[bp, 0], P[bp, 1], np.zeros(len(bp))]) / A
    itf_fac = S.boundary_facets(solid, bp)
    _, lumped = S.facet_area_weights(solid, itf_fac)
    pairs = ConePairs.from_normals(bp, rp, n, lumped[bp])
    bone = solid.region_mask("bone")
    bf = solid.mesh.boundary_facets()
    bf = bf[bone[solid.mesh.f2t[0, bf]]]
    v = P[solid.mesh.facets[:, bf]]                                    # (3, F, 3) vertices
    outer = bf[(np.abs(np.hypot(v[..., 0], v[..., 1]) - B) < 1e-6).all(axis=0)]
    top = bf[(np.abs(v[..., 2] - L) < 1e-9).all(axis=0)]
    surfaces = {"outer": make_surface3d(solid, "outer", outer, role="periosteal"),
                "top": make_surface3d(solid, "top", top, role="calcar")}
    tol = 1e-9
    fixed = np.concatenate([3 * np.flatnonzero(np.abs(P[:, 0]) < tol), 3 * np.flatnonzero(np.abs(P[:, 1]) < tol) + 1,
                            3 * np.flatnonzero(np.abs(P[:, 2]) < tol) + 2, 3 * np.flatnonzero(np.abs(P[:, 2] - L) < tol) + 2])
    g = GlobalGeometry(mesh=solid, axisymmetric=False,
                       materials={"bone": Material(E_BONE, NU), "stem": Material(E_ROD, NU)},
                       interface=Interface(pairs=pairs, side=["medial"] * len(bp), s=P[bp, 2] / L),
                       surfaces=surfaces, fixed_dofs=np.unique(fixed), info={"interface_facets": itf_fac})
    loads = S.traction_load(solid, outer, lambda x, nn: -Q * nn).reshape(-1, 3)
    return g, two_state_analysis(g, 0.4, DELTA, loads, stimulus_factor=3.0), loads


def test_surface_stimulus_of_the_compound_cylinder_matches_lame(compound):
    g, res, _ = compound
    assert res.equilibrium, res.reason
    exact = 3.0 * abs(compound_cylinder_trace(Q))
    assert set(res.stimulus) == {"outer", "top"}
    for name, s in g.surfaces.items():
        v = res.stimulus[name]
        assert v.shape == (len(s.points),) and np.isfinite(v).all() and (v >= 0).all()
        err = np.abs(v / exact - 1)
        print(f"{name}: S / exact in [{v.min() / exact:.4f}, {v.max() / exact:.4f}], "
              f"mean {v.mean() / exact:.4f} (exact S {exact:.4e})")
        assert err.max() < 0.02, name
    # the stimulus is the trace of the nodal strain amplitude at the points, strain and stress
    # recovered alike (σ = λ tr ε I + 2 μ ε inside one material)
    de = res.peak.strain - res.rest.strain
    pts = g.surfaces["outer"].points
    assert np.allclose(res.stimulus["outer"], 3.0 * np.abs(np.trace(de[pts], axis1=1, axis2=2)), rtol=1e-12)
    lam, mu = S.lame(E_BONE, NU)
    ds = res.peak.stress - res.rest.stress
    tr = np.trace(de[pts], axis1=1, axis2=2)
    assert np.allclose(ds[pts], lam * tr[:, None, None] * np.eye(3) + 2 * mu * de[pts], atol=1e-9)


def test_a_2d_only_stimulus_stops_the_3d_analysis_before_it_solves(compound):
    g, _, _ = compound
    with pytest.raises(ValueError, match="2-D strain components only"):
        two_state_analysis(g, 0.4, DELTA, np.zeros((g.mesh.n_points, 3)),
                           stimulus=lambda e, s, f=1.0: np.abs(e[..., 0] + e[..., 1]))


def test_a_warm_started_analysis_is_the_same_analysis(compound):
    """two_state_analysis(warm=WarmStart.of(result)) keeps both warm solves (timings
    warm_rest, warm_peak = 1), in fewer Newton steps, and gives the same states (pressure
    and stimulus to 1e-6 relative)."""
    from hipstab.globalmodel.analysis3d import WarmStart

    g, r, loads = compound
    w = two_state_analysis(g, 0.4, DELTA, loads, stimulus_factor=3.0, warm=WarmStart.of(r))
    assert w.equilibrium and w.timings["warm_rest"] == 1 and w.timings["warm_peak"] == 1
    assert w.timings["contact_iterations"] < r.timings["contact_iterations"]
    for a, b in ((w.rest.pressure, r.rest.pressure), (w.peak.pressure, r.peak.pressure),
                 (w.stimulus["outer"], r.stimulus["outer"])):
        assert np.abs(a - b).max() <= 1e-6 * np.abs(b).max()
