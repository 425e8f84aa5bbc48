"""The feedback loop's 3-D branches (``src/hipstab/feedback/iteration3d.py``) on the coarse femur, without
an analysis: free-surface moves (zero rate ⇒ zero move, held points unmoved, one row per
shared point, moves along the normals and linear in Δt), the interface stimulus of a known
strain amplitude, the relative quality criterion, the 3-D end zones and the refused options."""

import types

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hipstab.config.case import loads
from hipstab.support.errors import InputError
from hipstab.feedback import iteration3d as loop3d
from hipstab.feedback.ends import apply_end_zone, end_zone_map_3d
from hipstab.feedback import dimension
from hipstab.globalmodel.surface3d import surface_neighbours
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.science.stimuli import volumetric
from hipstab.plugins.global_3d.model import Global3DModel


@pytest.fixture(scope="module")
def femur():
    return Global3DModel().build("coarse", M["titanium"])


def _rates(g, value):
    return {k: np.full(len(s.points), float(value)) for k, s in g.surfaces.items()}


@settings(max_examples=15, deadline=None)
@given(dt=st.floats(0.0, 1e6), seed=st.integers(0, 2**16))
def test_zero_rate_gives_zero_move(femur, dt, seed):
    rng = np.random.default_rng(seed)
    rates = _rates(femur, 0.0)
    name = rng.choice(sorted(rates))              # one surface moves, the others have rate 0
    rates[name] = rng.uniform(-1e-3, 1e-3, len(rates[name]))
    d = loop3d.free_moves(femur, rates, dt)
    for k, s in femur.surfaces.items():
        shared = np.isin(s.points, femur.surfaces[name].points)
        if k != name:
            assert not np.any(d[k][~shared]), k   # points of rate-0 surfaces alone stay
    assert all(not np.any(v) for v in loop3d.free_moves(femur, _rates(femur, 0.0), dt).values())


def test_moves_hold_interface_and_support_and_agree_at_shared_points(femur):
    g = femur
    rng = np.random.default_rng(1)
    rates = {k: rng.uniform(-1e-3, 1e-3, len(s.points)) for k, s in g.surfaces.items()}
    d = dimension.of(g).free_moves(g, rates, 50.0)   # the loop's dispatch
    held = loop3d.held_points(g)
    at = {}
    for k, s in g.surfaces.items():
        assert d[k].shape == (len(s.points), 3)
        assert not np.any(d[k][np.isin(s.points, held)]), k
        for p, row in zip(s.points.tolist(), d[k]):
            if p in at:
                assert np.array_equal(at[p], row), (k, p)   # one displacement per point
            at[p] = row
    d2 = loop3d.free_moves(g, rates, 100.0)                    # linear in Δt
    for k in d:
        assert np.allclose(d2[k], 2.0 * d[k], rtol=0, atol=1e-15)


def test_a_uniform_rate_moves_inner_points_along_the_normal_by_rate_dt(femur):
    g = femur
    s = g.surfaces["periosteal"]
    d = loop3d.free_moves(g, _rates(g, -1e-3), 100.0)["periosteal"]
    # points whose neighbours are all off the held points and off other surfaces
    others = np.concatenate([loop3d.held_points(g)] + [t.points for k, t in g.surfaces.items() if k != "periosteal"])
    free = ~np.isin(s.points, others)
    graph = surface_neighbours(g.mesh, s)
    inner = free & (np.asarray(graph @ (~free).astype(float)).ravel() == 0)
    assert inner.sum() > 50
    assert np.allclose(d[inner], -0.1 * s.normals[inner], rtol=0, atol=1e-14)


def test_interface_stimulus_is_the_trace_of_the_strain_amplitude(femur):
    g = femur
    P = g.mesh.n_points
    de = np.zeros((P, 3, 3))
    de[:, 0, 0], de[:, 1, 1], de[:, 2, 2], de[:, 0, 1] = 1e-4, -3e-4, 5e-4, 7e-4
    state = lambda e: types.SimpleNamespace(strain=e, stress=np.zeros((P, 3, 3)))   # noqa: E731
    result = types.SimpleNamespace(rest=state(np.zeros((P, 3, 3))), peak=state(de))
    assert dimension.of(g) is loop3d                 # the loop's dispatch
    s = dimension.of(g).interface_stimulus(volumetric, 2.0, g, result)
    assert s.shape == (len(g.interface),)
    assert np.allclose(s, 2.0 * 3e-4, rtol=1e-12)


def test_relative_quality_keeps_the_initial_mesh_and_stops_a_squashed_element(femur):
    import attrs

    g = femur
    ref = loop3d.initial_quality(g)
    ok, worst, why = loop3d.relative_quality(g.mesh, ref, 0.2)
    assert ok and worst == pytest.approx(ref.min()) and why == ""
    assert ref.min() < 0.2                           # the absolute criterion would stop at once
    bone = np.flatnonzero(g.mesh.region_mask("bone"))
    e = int(np.argmax(ref))                          # squash the best bone element
    pts = g.mesh.points.copy()
    tet = g.mesh.tets[bone[e]]
    c = pts[tet[:4]].mean(axis=0)
    pts[tet] = c + (pts[tet] - c) * np.array([1.0, 1.0, 0.02])
    ok, worst, why = loop3d.relative_quality(attrs.evolve(g.mesh, points=pts), ref, 0.2)
    assert not ok and "bone element" in why and "0.9 × min" in why


def test_end_zone_3d_takes_the_nearest_regular_site_of_the_side():
    rng = np.random.default_rng(0)
    z = rng.uniform(0.0, 40.0, 600)
    phi = rng.uniform(-np.pi, np.pi, 600)
    xyz = np.column_stack([10 * np.cos(phi), 10 * np.sin(phi), z])
    z[:60], z[60:120] = 40.0, 0.0                      # the end rings
    xyz[:, 2] = z
    s = (40.0 - z) / 40.0
    side = np.where(np.cos(phi) > 0, "lateral", "medial")
    zmap = end_zone_map_3d(side, s, xyz, 5.0)
    sites, i0, i1, w = zmap
    assert np.array_equal(i0, i1) and not np.any(w)
    assert np.all((z[sites] > 34.5) | (z[sites] < 5.5))     # ℓ is 40 mm to the ring spacing
    assert np.all((z[i0] >= 4.5) & (z[i0] <= 35.5))
    assert len(sites) > 0.2 * 480 * 10 / 40
    assert np.array_equal(side[sites], side[i0])
    v = apply_end_zone(zmap, z)
    assert np.array_equal(v[sites], z[i0])
    assert end_zone_map_3d(side, s, xyz, 0.0) is None


CASE = """
[global]
model = "global_3d"
mesh = "coarse"
[interface]
interference_mm = 0.01
[[interface.segments]]
side = "both"
model = "smooth"
[remodeling]
{extra}
"""


@pytest.mark.parametrize("extra, field", [('interface_ends = "slide"', "remodeling.interface_ends"),
                                          ("offset_corners = true", "remodeling.offset_corners"),
                                          ("stimulus_length_mm = 2.0", "remodeling.stimulus_length_mm")])
def test_2d_only_options_are_refused_before_any_output(tmp_path, extra, field):
    from hipstab.feedback import run

    with pytest.raises(InputError) as err:
        run(loads(CASE.format(extra=extra)), tmp_path / "r", quiet=True, file="c.toml")
    assert err.value.field == field and "2-D only" in str(err.value)
    assert not (tmp_path / "r").exists()


def test_remesh_is_refused_for_a_3d_model():
    case = loads(CASE.format(extra="") + "[run]\nremesh = true\n")
    with pytest.raises(InputError) as err:
        loop3d.refuse_2d_options(case, "c.toml")
    assert err.value.field == "run.remesh"
