"""``[global.mesh_counts]``: explicit element counts, e.g. the CalculiX reference mesh."""

import numpy as np
import pytest

from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel
from hipstab.plugins.global_sideplate.model import SideplateModel

REFERENCE = {"bone_r": 4, "below": 6, "iface": 39, "stem_r": 4, "top": 9}


def test_axisym_reference_deck_mesh():
    g = AxisymModel().build("default", M["steel"], REFERENCE)
    assert g.info["elements"] == {"bone": 4 * 45, "stem": 4 * 48, "interface": 39}
    z = g.mesh.nodes[g.interface.pairs.bone, 1]
    assert len(z) == 2 * 39 + 1
    assert np.allclose(np.diff(np.sort(z)), 65.0 / 78)      # 39 elements of 5/3 mm, mid-nodes
    assert np.allclose(g.mesh.nodes[g.interface.pairs.bone], g.mesh.nodes[g.interface.pairs.stem])


def test_counts_override_only_what_they_name():
    m = SideplateModel()
    a = m.build("default", M["titanium"])
    b = m.build("default", M["titanium"], {"iface": 40})
    assert len(b.interface) > len(a.interface)
    assert m.mesh_count_names == ("wall", "stem", "inner", "below", "iface", "top", "band")


@pytest.mark.parametrize("variant", ["A", "B"])
def test_top_band_rows_under_the_bone_top(variant):
    """``band`` rows of the wall's thickness under the bone top (square elements with
    ``wall = band``); band 0, the levels' value, is the dissertation's mesh unchanged."""
    m = SideplateModel(variant=variant)
    d = m.dimensions()
    a = m.build("default", M["titanium"])
    assert m.build("default", M["titanium"], {"band": 0}).mesh.n_nodes == a.mesh.n_nodes
    g = m.build("default", M["titanium"], {"wall": 4, "band": 4})
    L, t = m.bone_length, d["R"] - d["r"]
    y = np.unique(np.round(g.mesh.nodes[g.interface.pairs.bone, 1], 9))
    top = y[y >= L - t - 1e-9]
    assert np.allclose(np.diff(top), t / 8)                  # 4 rows with mid-nodes
    assert len(g.interface) == len(a.interface) + 2 * 2 * 4   # both sides, 2 nodes per row
    assert g.info["elements"]["interface"] == 2 * (32 + 4)
    calcar = g.mesh.nodes[g.surfaces["calcar"].nodes]
    assert len(calcar) == 2 * 4 + 1 and np.allclose(calcar[:, 1], L)


@pytest.mark.parametrize("counts", [{"nope": 3}, {"iface": 0}, {"iface": 2.5}])
def test_bad_counts_are_refused(counts):
    with pytest.raises(ValueError, match="mesh count"):
        AxisymModel().build("coarse", M["steel"], counts)
