"""global_sideplate: Table 5 dimensions, meshes, coarse-vs-fine interface stresses."""

import numpy as np
import pytest

from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_sideplate.model import SideplateModel
from hipstab.testing import check_global_model


@pytest.mark.parametrize("variant, expect", [("A", (11.78, 14.18, 4.202)), ("B", (11.78, 14.73, 9.204))])
def test_table5_dimensions(variant, expect):
    d = SideplateModel(variant=variant).dimensions()
    assert (round(d["w_i"], 2), round(d["w_b"], 2), round(d["w_p"], 3)) == expect


@pytest.mark.parametrize("variant", ["A", "B"])
def test_passes_the_kit(variant):
    """Declared ranges, capabilities (remesh, remesh_surface_size, slide_ends), mesh, interface,
    surfaces, loads and motion."""
    check_global_model(SideplateModel(variant=variant))


def test_mesh_counts_and_sharing():
    g = SideplateModel().build("coarse", M["titanium"])
    assert g.info["elements"] == {"bone": 32, "stem": 32, "plate": 96, "interface": 20}
    plate = g.mesh.region_nodes("plate")
    assert len(np.intersect1d(plate, g.mesh.region_nodes("stem"))) == 0   # never to the stem
    assert len(np.intersect1d(plate, g.mesh.region_nodes("bone"))) > 0    # shares bone DOFs
    g2 = SideplateModel().build("fine", M["titanium"])
    assert g2.info["elements"] == {"bone": 64, "stem": 128, "plate": 192, "interface": 40}


def test_variant_b_runs_with_abductor():
    m = SideplateModel(variant="B")
    g = m.build("coarse", M["titanium"])
    f = m.loads(g, moment_Nmm=180000.0, axial_N=3150.0, abductor_axial_N=2100.0, abductor_moment_Nmm=15000.0)
    assert np.isclose(f[:, 1].sum(), -3150.0 + 2100.0)
    r = two_state_analysis(g, 1.0, 0.01, f)
    assert r.equilibrium, r.reason
    assert set(r.stimulus) >= {"periosteal_medial", "periosteal_lateral", "calcar", "lateral_corner"}


def test_coarse_vs_fine_interface_stress():
    m = SideplateModel()
    res = {}
    for lvl in ("coarse", "fine"):
        g = m.build(lvl, M["titanium"])
        r = two_state_analysis(g, 1.0, 0.01, m.loads(g, moment_Nmm=80000.0, axial_N=750.0))
        assert r.equilibrium, r.reason
        res[lvl] = (g, r)
    worst = 0.0
    for side in ("medial", "lateral"):
        gc, rc = res["coarse"]
        gf, rf = res["fine"]
        mc, mf = gc.interface.side == side, gf.interface.side == side
        sc, sf = gc.interface.s[mc], gf.interface.s[mf]
        away = (sc > 0.15) & (sc < 0.85)  # away from the bone top and the stem tip
        for q in ("sigma_t", "sigma_n"):
            vc = getattr(rc.peak, q)[mc][away]
            vf = np.interp(sc[away], sf, getattr(rf.peak, q)[mf])
            worst = max(worst, np.abs(vc - vf).max())
    assert worst < 4.0, worst


@pytest.mark.parametrize("variant", ["A", "B"])
def test_global_conformance(variant):
    from hipstab.config.materials import BUILTIN_MATERIALS
    from hipstab.testing.kit import check_global_model

    check_global_model(SideplateModel(variant=variant))
    g = SideplateModel(variant=variant).build("coarse", BUILTIN_MATERIALS["titanium"])
    assert {(s.role, s.side) for s in g.surfaces.values()} == {
        ("periosteal", "medial"), ("periosteal", "lateral"), ("calcar", "medial"),
        ("lateral_corner", "lateral"), ("endosteal", "medial"), ("endosteal", "lateral")}
