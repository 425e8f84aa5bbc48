import numpy as np

from hipstab.globalmodel import GlobalModel, two_state_analysis
from hipstab.globalmodel.outputs import write_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel


def test_axisym_protocol_analysis_report_and_motion(tmp_path):
    m = AxisymModel()
    assert isinstance(m, GlobalModel)
    g = m.build("coarse", M["steel"])
    r = two_state_analysis(g, 1.0, 0.01, m.loads(g, axial_N=10000.0))
    assert r.equilibrium, r.reason
    assert set(r.stimulus) == {"periosteal", "bone_top", "endosteal"}
    assert np.all(np.isfinite(r.sigma_x)) and np.all(r.micromotion >= 0)
    paths = write_analysis(r, g, tmp_path, {"case": "t"}, s_max=np.ones(len(g.interface)))
    assert all(p.exists() for p in paths.values())
    per = g.surfaces["periosteal"]
    g2 = m.moved(g, {"periosteal": np.tile([0.2, 0.0], (len(per.nodes), 1))})
    assert np.allclose(g2.mesh.nodes[per.nodes, 0], 15.2)
    assert two_state_analysis(g2, 1.0, 0.01, m.loads(g2, axial_N=10000.0)).equilibrium


def test_global_conformance():
    from hipstab.testing.kit import check_global_model

    check_global_model(AxisymModel())
    assert {s.role for s in AxisymModel().build("coarse", M["steel"]).surfaces.values()} == {
        "periosteal", "calcar", "endosteal"}
