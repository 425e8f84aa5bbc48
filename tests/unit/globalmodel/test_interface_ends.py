"""Interface ends that slide along the stem (``[remodeling] interface_ends = "slide"``):
the end node stays on the interface, its zone is re-spaced in proportion to its initial
spacing, the zone's length stays within its bounds, and the pair areas follow."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.engines.fem.quality import check_quality
from hipstab.globalmodel import interface_ends as ie
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel
from hipstab.plugins.global_sideplate.model import SideplateModel

AXISYM = AxisymModel()


@pytest.fixture(scope="module")
def tube():
    return AXISYM.build("default", M["steel"])


def _zero(g):
    return {k: np.zeros((len(s.nodes), 2)) for k, s in g.surfaces.items()}


def _slid(model, g, disp, detached=True):
    detached = np.broadcast_to(detached, len(g.interface))
    d = ie.slide_ends(g, disp, detached)
    zone, pairs = ie.zone_moves(g, d, detached)
    return d, ie.slid_areas(g, model.moved(g, d, node_displacements=zone), pairs)


def _proximal(g):
    itf = g.interface
    return itf.pairs.bone[np.argsort(itf.s)]


def test_the_bone_top_end_slides_down_the_stem_and_its_zone_follows(tube):
    disp = _zero(tube)
    disp["bone_top"][:] = [-0.13, -0.8]  # down, and into the stem
    d, g2 = _slid(AXISYM, tube, disp)
    assert d["bone_top"][-1] == pytest.approx([0.0, -0.8], abs=1e-12)  # no move into the stem
    np.testing.assert_array_equal(d["bone_top"][:-1], disp["bone_top"][:-1])
    b = _proximal(tube)
    before, after = tube.mesh.nodes[b], g2.mesh.nodes[b]
    np.testing.assert_allclose(after[:, 0], before[:, 0], atol=1e-12)  # all on r = r_i
    # the zone (the proximal 13 mm: 4 edges, 9 nodes) keeps its even spacing, 13 → 12.2 mm
    np.testing.assert_allclose(np.diff(after[:9, 1]), -12.2 / 8, rtol=1e-12)
    np.testing.assert_array_equal(after[8:], before[8:])
    # the tributary areas lose the 0.8 mm strip at r_i, spread over the zone's pairs
    lost = tube.interface.pairs.area.sum() - g2.interface.pairs.area.sum()
    assert lost == pytest.approx(0.8 * 2 * np.pi * before[0, 0], rel=1e-12)
    assert check_quality(g2.mesh, "bone", 0.2)[0]


def test_the_zone_stops_at_its_shortest(tube):
    disp = _zero(tube)
    disp["bone_top"][:, 1] = -20.0  # far more than the 13 mm zone
    d, g2 = _slid(AXISYM, tube, disp)
    b = _proximal(tube)
    zone = g2.mesh.nodes[b[8], 1] - g2.mesh.nodes[b[0], 1]
    assert zone == pytest.approx(-ie.MIN_STRETCH * 13.0, rel=1e-12)
    assert d["bone_top"][-1, 1] == pytest.approx(-(1 - ie.MIN_STRETCH) * 13.0, rel=1e-12)


def test_a_zone_with_an_attached_site_follows_its_surface_and_outward_slides_stop_at_the_built_end(tube):
    disp = _zero(tube)
    disp["bone_top"][:] = [-0.13, -0.8]
    detached = np.ones(len(tube.interface), bool)
    detached[np.argsort(tube.interface.s)[3]] = False  # one site of the proximal zone bonded
    d, g2 = _slid(AXISYM, tube, disp, detached)
    np.testing.assert_array_equal(d["bone_top"], disp["bone_top"])  # as "follow"
    np.testing.assert_array_equal(g2.interface.pairs.area, tube.interface.pairs.area)
    b = _proximal(tube)
    np.testing.assert_array_equal(g2.mesh.nodes[b[1:]], tube.mesh.nodes[b[1:]])
    np.testing.assert_allclose(g2.mesh.nodes[b[0]], tube.mesh.nodes[b[0]] + [-0.13, -0.8], atol=1e-12)
    disp["bone_top"][:] = [0.0, 0.5]  # apposing: the interface does not grow past its end
    d, g2 = _slid(AXISYM, tube, disp)
    assert (d["bone_top"][-1] == 0.0).all()


def test_the_stem_tip_end_slides_too(tube):
    disp = _zero(tube)
    disp["endosteal"][:] = [0.3, 0.5]  # resorbing up from the tip, and away from the stem
    d, g2 = _slid(AXISYM, tube, disp)
    assert d["endosteal"][0] == pytest.approx([0.0, 0.5], abs=1e-12)
    b = _proximal(tube)[::-1]
    np.testing.assert_allclose(g2.mesh.nodes[b, 0], tube.mesh.nodes[b, 0], atol=1e-12)
    assert g2.mesh.nodes[b[0], 1] == pytest.approx(tube.mesh.nodes[b[0], 1] + 0.5)


def test_a_surface_that_does_not_move_moves_no_interface_node(tube):
    d, g2 = _slid(AXISYM, tube, _zero(tube))
    np.testing.assert_array_equal(g2.mesh.nodes, tube.mesh.nodes)
    np.testing.assert_array_equal(g2.interface.pairs.area, tube.interface.pairs.area)


@settings(max_examples=30, deadline=None)
@given(st.floats(-15.0, 15.0), st.floats(-15.0, 15.0))
def test_any_end_move_keeps_the_end_on_the_stem_and_the_zone_in_order(dx, dy):
    g = AXISYM.build("coarse", M["steel"])
    disp = _zero(g)
    disp["bone_top"][-1] = [dx, dy]
    d, g2 = _slid(AXISYM, g, disp)
    b = _proximal(g)
    xy = g2.mesh.nodes[b]
    np.testing.assert_allclose(xy[:, 0], g.mesh.nodes[b, 0], atol=1e-9)
    assert np.all(np.diff(xy[:, 1]) < 0)  # still ordered down the stem
    zone0 = ie._ends(g)[0].initial
    zone = xy[0, 1] - g.mesh.nodes[ie._ends(g)[0].chain[-1], 1]
    assert ie.MIN_STRETCH * zone0 - 1e-9 <= zone <= ie.MAX_STRETCH * zone0 + 1e-9
    assert np.all(g2.interface.pairs.area > 0)


def test_sideplate_ends_are_the_bone_tops_and_the_endosteal_surfaces():
    g = SideplateModel().build("coarse", M["steel"])
    ends = {(e.surface, e.index == 0) for e in ie._ends(g)}
    roles = {name: s.role for name, s in g.surfaces.items()}
    assert {roles[name] for name, _ in ends} == {"calcar", "lateral_corner", "endosteal"}
    assert len(ends) == 4


def test_the_resorbed_interface_length_counts_the_stem_the_front_slid_off(tube):
    from hipstab.feedback.metrics import interface_length

    disp = _zero(tube)
    disp["bone_top"][:, 1] = -0.8
    _, g2 = _slid(AXISYM, tube, disp)
    itf = tube.interface
    side = np.full(len(itf), "medial")
    x0, y0 = tube.mesh.nodes[itf.pairs.bone].T
    x, y = g2.mesh.nodes[itf.pairs.bone].T
    none = np.zeros(len(itf), bool)
    assert interface_length(side, itf.s, x, y, none, x0, y0)["medial"] == pytest.approx(0.8)
    assert interface_length(side, itf.s, x, y, none)["medial"] == 0.0
    top = itf.s < 0.1  # the top 6.5 mm resorbed: measured on the slid positions, plus the slide
    assert interface_length(side, itf.s, x, y, top, x0, y0)["medial"] == pytest.approx(
        interface_length(side, itf.s, x, y, top)["medial"] + 0.8)
