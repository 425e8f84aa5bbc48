"""global_3d: the femur geometry (matched pairs, frames, quadrants, fractions, supports),
its loads (resultant and moment), and a two-state analysis through the GlobalModel protocol:
bending signs, rest pressure against the axisymmetric model of the same tube, the case-file
path (segments by quadrant)."""

import numpy as np
import pytest

from hipstab.engines.fem import solid3d as S
from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.registry import get_registry
from hipstab.plugins.global_3d.model import Global3DModel
from hipstab.testing import check_global_model


@pytest.fixture(scope="module")
def femur():
    m = Global3DModel()
    return m, m.build("coarse", M["titanium"])


def test_registered_as_a_global_model():
    assert get_registry().global_model("global_3d") is Global3DModel


def test_the_kit_takes_its_declared_capabilities():
    """The kit's global checks that apply in 3-D: declared ranges, capabilities ("3d" for the
    Solid it builds, "slide_ends" for moved's node_displacements) and loads of shape (N, 3)."""
    assert Global3DModel.capabilities == {"3d", "slide_ends"}
    check_global_model(Global3DModel())


def test_interface_pairs_are_matched_with_orthonormal_frames(femur):
    m, g = femur
    pr = g.interface.pairs
    P = g.mesh.points
    assert len(pr) > 100
    assert np.allclose(P[pr.bone], P[pr.stem])
    assert set(g.mesh.region[np.isin(g.mesh.tets, pr.bone).any(axis=1)]) == {g.mesh.names.index("bone")}
    for a, b in ((pr.normal, pr.normal), (pr.t1, pr.t1), (pr.t2, pr.t2)):
        assert np.allclose(np.einsum("ij,ij->i", a, b), 1.0)
    assert np.allclose(np.einsum("ij,ij->i", pr.normal, pr.t1), 0.0, atol=1e-12)
    # the normal points from the stem into the bone (away from the axis) ...
    radial = P[pr.bone, :2] / np.linalg.norm(P[pr.bone, :2], axis=1, keepdims=True)
    assert (np.einsum("ij,ij->i", pr.normal[:, :2], radial) > 0.9).all()
    # ... and t1 runs along the axis (up to the taper's slope)
    assert (pr.t1[:, 2] > 0.98).all()


def test_sides_by_quadrant_and_fractions(femur):
    m, g = femur
    itf = g.interface
    P = g.mesh.points[itf.pairs.bone]
    assert set(itf.side) == {"medial", "lateral", "anterior", "posterior"}
    assert (P[itf.side == "medial", 0] < 0).all() and (P[itf.side == "lateral", 0] > 0).all()
    assert (P[itf.side == "anterior", 1] > 0).all() and (P[itf.side == "posterior", 1] < 0).all()
    assert itf.s.min() == pytest.approx(0.0, abs=1e-6) and itf.s.max() == pytest.approx(1.0, abs=1e-6)
    # the calcar cut: each side's interface ends on the cut plane, the medial one lower
    for side in ("medial", "lateral", "anterior", "posterior"):
        Q = P[itf.side == side]
        top = Q[np.argmax(Q[:, 2])]
        assert top[2] == pytest.approx(float(m._z_end(top[0])), abs=1e-6)
    assert P[itf.side == "lateral", 2].max() - P[itf.side == "medial", 2].max() > 0.5 * m.calcar_drop


def test_loads_resultant_and_moment(femur):
    m, g = femur
    f = m.loads(g, moment_Nmm=80000.0, axial_N=750.0)
    top = g.load_sets["stem_top"]
    assert np.abs(np.delete(f, top, axis=0)).max() < 1e-12 * np.abs(f).max()
    assert np.abs(f[:, :2]).max() == 0.0
    assert f[:, 2].sum() == pytest.approx(-750.0)
    x = g.mesh.points[:, 0]
    # medial compression: the couple pushes the medial side (x < 0) down
    assert (x * f[:, 2]).sum() == pytest.approx(80000.0, rel=1e-9)
    assert f[top[x[top] < 0], 2].sum() < 0 < f[top[x[top] > 0], 2].sum()


def test_rounded_rectangular_stem_builds():
    m = Global3DModel(section="rounded_rectangle", canal_radius=9.0, canal_depth=7.0, corner_radius=3.0)
    g = m.build("coarse", M["titanium"])
    assert g.info["inverted_elements"] == 0      # the corner arcs resolved (geometry.CORNER_ELEMENTS)
    P = g.mesh.points[g.interface.pairs.bone]
    assert set(g.interface.side) == {"medial", "lateral", "anterior", "posterior"}
    assert np.abs(P[:, 1]).max() < 7.0 + m.taper + 1e-6 and np.abs(P[:, 0]).max() > 9.0 - 1e-6


def test_the_stem_floats_with_six_rigid_modes(femur):
    from hipstab.engines.contact.condensed import _candidate_modes

    m, g = femur
    E, nu = g.element_materials()
    K = S.stiffness(g.mesh, E, nu)
    stem = g.mesh.dofs(g.mesh.region_nodes("stem")).ravel()
    assert not np.isin(stem, g.fixed_dofs).any()            # no support on the stem
    R = _candidate_modes(g.mesh.points, stem)
    assert R.shape[1] == 6
    Ks = K[stem][:, stem]
    assert np.abs(Ks @ R).max() < 1e-9 * abs(Ks).max()


@pytest.mark.slow
def test_two_state_analysis_bends_and_matches_the_axisymmetric_rest_pressure():
    from hipstab.plugins.global_axisym.model import AxisymModel

    m = Global3DModel(taper=0.0, calcar_drop=0.0)
    g = m.build("coarse", M["titanium"], {"around": 10, "along": 14})   # along 10 folds 6 tet10s
    assert g.info["inverted_elements"] == 0
    r = two_state_analysis(g, 1.0, 0.01, m.loads(g, moment_Nmm=80000.0))
    assert r.equilibrium, r.reason
    itf = g.interface
    mid = np.abs(itf.s - 0.5) < 0.2
    # medial compression / lateral tension along the stem axis under the frontal moment
    assert r.sigma_x[mid & (itf.side == "medial")].mean() < -2.0
    assert r.sigma_x[mid & (itf.side == "lateral")].mean() > 2.0
    assert np.all(np.isfinite(r.micromotion)) and r.micromotion.max() < 0.05    # mm, bonded-ish fit
    # rest pressure: the same tube as the axisymmetric model (rest state needs no bending)
    ax = AxisymModel(bone_inner_radius=10.0, bone_outer_radius=15.0, bone_length=160.0,
                     stem_tip_z=60.0, stem_top_z=175.0)
    g2 = ax.build("default", M["titanium"])
    r2 = two_state_analysis(g2, 1.0, 0.01, ax.loads(g2, axial_N=0.0))
    p2 = r2.rest.pressure[np.abs(g2.interface.s - 0.5) < 0.2].mean()
    p3 = r.rest.pressure[mid].mean()
    print(f"rest pressure at mid-interface: 3-D {p3:.3f} MPa, axisymmetric {p2:.3f} MPa")
    assert abs(p3 / p2 - 1) < 0.03, (p3, p2)


def test_feedback_setup_takes_a_3d_case_and_refuses_a_2d_only_stimulus_before_any_database():
    """The feedback loop runs 3-D cases (docs/global3d.md); its set-up refuses a stimulus that
    takes 2-D components only with an InputError naming ``remodeling.stimulus``, before a
    database is built or a lookup made."""
    from pathlib import Path

    import attrs

    from hipstab.config.case import load_case
    from hipstab.support.errors import InputError
    from hipstab.feedback.run import setup
    from hipstab.config.resolve import resolve

    path = Path(__file__).resolve().parents[2] / "cases" / "examples" / "global_3d_quadrants.toml"
    resolved = resolve(load_case(path), str(path))
    ctx, geometry = setup(resolved, "direct", build=False, increment=lambda *a: None)
    assert geometry.mesh.dim == 3 and ctx.quality_reference is not None
    assert len(ctx.quality_reference) == int(geometry.mesh.region_mask("bone").sum())

    def plane_only(e, s, factor=1.0):
        return factor * np.abs(e[..., 0] + e[..., 1])

    with pytest.raises(InputError, match=r"c\.toml: remodeling\.stimulus: stimulus .*plane_only"):
        setup(attrs.evolve(resolved, stimulus=plane_only), "database", file="c.toml")


def test_analyze_refuses_a_stimulus_of_2d_components_before_solving(monkeypatch):
    """``hipstab analyze`` of a 3-D case whose stimulus takes only 2-D components: an
    InputError naming ``remodeling.stimulus``, raised after the build, before any solve."""
    from pathlib import Path

    import attrs

    import hipstab.config.resolve as R
    from hipstab.feedback import case_analysis
    from hipstab.config.case import load_case
    from hipstab.support.errors import InputError

    def plane_only(e, s, factor=1.0):
        return factor * np.abs(e[..., 0] + e[..., 1])

    real = R.resolve
    monkeypatch.setattr(R, "resolve", lambda case, file: attrs.evolve(real(case, file), stimulus=plane_only))
    solved = []
    monkeypatch.setattr("hipstab.globalmodel.analysis.two_state_analysis", lambda *a, **k: solved.append(1))
    path = Path(__file__).resolve().parents[2] / "cases" / "examples" / "global_3d_quadrants.toml"
    with pytest.raises(InputError, match=r"remodeling\.stimulus: stimulus .*plane_only takes 2-D strain"):
        case_analysis.analyze_case(load_case(path), str(path))
    assert not solved


def test_a_mesh_with_inverted_quadratic_elements_warns_with_its_counts(femur):
    """8 around, 6 along: gmsh's curved edge points invert 37 tetrahedra (worst scaled Jacobian
    −1.1); the build names the counts and the remedy, and records them in its info. The
    shipped coarse and default meshes have none."""
    from hipstab.plugins.global_3d.model import MeshWarning

    with pytest.warns(MeshWarning, match=r"37 of .* inverted .* around=8, along=6, high_order='none'.*elastic"):
        g = Global3DModel().build("coarse", M["titanium"], {"around": 8, "along": 6})
    assert g.info["inverted_elements"] == 37 and g.info["worst_scaled_jacobian"] < -1.0
    assert femur[1].info["inverted_elements"] == 0


def test_interface_csv_of_a_3d_geometry_has_x_y_z(femur, tmp_path):
    """interface.csv of a 3-D analysis: the bone points' x, y and z (a ``z`` column after
    ``y``), the quadrant as side; a failed state writes NaN columns, not nothing."""
    import csv

    from hipstab.globalmodel.analysis import GlobalResult
    from hipstab.globalmodel.outputs import write_analysis

    m, g = femur
    k = len(g.interface)
    nan = np.full(k, np.nan)
    res = GlobalResult(equilibrium=False, reason="rest state: test", rest=None, peak=None,
                       micromotion=nan, sigma_x=nan, sigma_y=nan, stimulus={}, f_eff=np.ones(k),
                       interference=np.full(k, 0.01), timings={})
    paths = write_analysis(res, g, tmp_path, plot=False, vtu=False)
    rows = list(csv.DictReader(open(paths["csv"])))
    assert list(rows[0])[:6] == ["side", "s", "x", "y", "z", "status"] and len(rows) == k
    xyz = np.array([[float(r[c]) for c in "xyz"] for r in rows])
    assert np.allclose(xyz, g.mesh.points[g.interface.pairs.bone], atol=1e-8)
    assert {r["side"] for r in rows} == {"medial", "lateral", "anterior", "posterior"}
