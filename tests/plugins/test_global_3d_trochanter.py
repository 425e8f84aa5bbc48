"""global_3d variant B: the trochanter block (where it is, that the canal stays clear, its top
face as a load set), the abductor and Table 4's force vectors (resultants and moments exact),
a two-state analysis under Table 4's loads, and the case-file path of the force vectors."""

import numpy as np
import pytest

from hipstab.config.case import loads as load_case_text
from hipstab.support.errors import InputError
from hipstab.engines.fem import solid3d as S
from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.config.resolve import resolve
from hipstab.plugins.global_3d.geometry import trochanter_box
from hipstab.plugins.global_3d.model import Global3DModel

H, A = (1492.0, 915.0, -2925.0), (-1342.0, -832.0, 2055.0)   # Table 4 (Keaveny 1991), N


@pytest.fixture(scope="module")
def femur_b():
    m = Global3DModel(variant="B")
    return m, m.build("coarse", M["titanium"])


def _volume(solid, region):
    """mm³ of a region (its tetrahedra's straight-sided volumes: exact for flat faces)."""
    mask = solid.region_mask(region)
    P = solid.points[solid.tets[mask][:, :4]]
    return np.abs(np.einsum("ei,ei->e", np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), P[:, 3] - P[:, 0])).sum() / 6


def test_the_block_sits_on_the_lateral_wall_and_leaves_the_canal_clear(femur_b):
    m, g = femur_b
    d = m.dimensions()
    x0, y0, z0, dx, dy, dz = trochanter_box(d)
    P = g.mesh.points
    bone = P[g.mesh.region_nodes("bone")]
    assert bone[:, 0].max() == pytest.approx(m.outer_radius + m.trochanter_width)
    out = bone[bone[:, 0] > m.outer_radius + m.taper + 1e-6]     # beyond the tube: the block only
    assert (out[:, 2] >= z0 - 1e-6).all() and (np.abs(out[:, 1]) <= dy / 2 + 1e-6).all()
    # the stem (the canal) is the same as without the block: same interface, same stem volume
    a = Global3DModel().build("coarse", M["titanium"])
    assert _volume(g.mesh, "stem") == pytest.approx(_volume(a.mesh, "stem"), rel=1e-3)
    assert abs(len(g.interface) - len(a.interface)) < 0.1 * len(a.interface)
    # the bone gains the block's volume outside the tapered tube (between 0 and the whole box)
    gain = _volume(g.mesh, "bone") - _volume(a.mesh, "bone")
    assert 0.3 * dx * dy * dz < gain < dx * dy * dz


def test_trochanter_top_is_the_block_top_face(femur_b):
    m, g = femur_b
    tt = g.load_sets["trochanter_top"]
    P = g.mesh.points[tt]
    assert len(tt) > 10 and np.allclose(P[:, 2], m.bone_length)
    fac = S.boundary_facets(g.mesh, tt)
    area = S.facet_area_weights(g.mesh, fac)[0].sum()
    x0, y0, _, dx, dy, _ = trochanter_box(m.dimensions())
    # the box top minus the canal's circle where it reaches in (r + taper at the top)
    assert 0.8 * dx * dy < area <= dx * dy * (1 + 1e-9)


def test_table4_forces_and_abductor_couples_have_exact_resultants(femur_b):
    m, g = femur_b
    P = g.mesh.points
    f = m.loads(g, moment_Nmm=0.0, head_force_N=H)
    assert np.allclose(f.sum(axis=0), H, atol=1e-9)
    assert not f[g.load_sets["trochanter_top"]].any()
    fa = m.loads(g, moment_Nmm=0.0, abductor_force_N=A, abductor_axial_N=2100.0)
    assert np.allclose(fa.sum(axis=0), np.add(A, (0, 0, 2100.0)), atol=1e-9)
    assert np.abs(fa[g.load_sets["trochanter_top"]]).sum() == pytest.approx(np.abs(fa).sum())
    fm = m.loads(g, moment_Nmm=0.0, abductor_moment_Nmm=15000.0)
    assert np.allclose(fm.sum(axis=0), 0.0, atol=1e-9)
    assert (fm[:, 2] * P[:, 0]).sum() == pytest.approx(15000.0)    # frontal couple, about y
    # variant A has no trochanter: abductor loads are refused
    a = Global3DModel()
    ga = a.build("coarse", M["titanium"])
    with pytest.raises(ValueError, match="variant 'B'"):
        a.loads(ga, abductor_force_N=A)


@pytest.mark.slow
def test_two_state_analysis_under_table4_loads(femur_b):
    m, g = femur_b
    f = m.loads(g, moment_Nmm=180000.0, axial_N=0.0, head_force_N=H, abductor_force_N=A)
    r = two_state_analysis(g, 1.0, 0.01, f)
    assert r.equilibrium, r.reason
    pk = r.peak
    assert (pk.pressure >= -1e-9).all()
    assert (np.abs(pk.shear) <= 1.0 * pk.pressure + 1e-6).all()


CASE = """
[global]
model = "{model}"
implant_material = "titanium"
mesh = "coarse"
{params}
[loads]
moment_Nmm = 180000.0
head_force_N = [1492, 915, -2925]
{abductor}
[[interface.segments]]
model = "smooth"
"""


def test_force_vectors_from_the_case_file_reach_the_model():
    case = load_case_text(CASE.format(model="global_3d", params='[global.params]\nvariant = "B"',
                                      abductor="abductor_force_N = [-1342, -832, 2055]"))
    res = resolve(case, "case.toml")
    assert res.loads["head_force_N"] == H and res.loads["abductor_force_N"] == A


def test_a_model_without_force_vectors_refuses_them_naming_the_key():
    case = load_case_text(CASE.format(model="global_sideplate", params="", abductor=""))
    with pytest.raises(InputError, match="loads.head_force_N"):
        resolve(case, "case.toml")
