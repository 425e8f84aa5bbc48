"""The sensed surface stimulus (src/hipstab/feedback/sensing.py): an arc-length window average."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.feedback.sensing import node_lengths, sensed


def _chain(k_edges: int, length: float = 10.0, bend: float = 0.0) -> np.ndarray:
    """A quad8 surface chain of k edges along a (bent) arc of the given length (mm)."""
    s = np.linspace(0.0, length, 2 * k_edges + 1)
    if bend == 0.0:
        return np.column_stack([s, np.zeros_like(s)])
    r = length / bend
    return np.column_stack([r * np.sin(s / r), r * (1 - np.cos(s / r))])


@given(k=st.integers(1, 30), c=st.floats(-5, 5), L=st.floats(0.01, 20.0), bend=st.one_of(st.just(0.0), st.floats(0.05, 2.0)))
@settings(max_examples=60, deadline=None)
def test_a_constant_is_sensed_unchanged(k, c, L, bend):
    xy = _chain(k, bend=bend)
    assert np.allclose(sensed(np.full(len(xy), c), xy, L), c, atol=1e-12)


@given(k=st.integers(1, 30), L=st.floats(0.01, 20.0), seed=st.integers(0, 2**16))
@settings(max_examples=60, deadline=None)
def test_the_sensed_values_lie_within_the_window(k, L, seed):
    xy = _chain(k)
    v = np.random.default_rng(seed).normal(size=len(xy))
    out = sensed(v, xy, L)
    assert (out >= v.min() - 1e-12).all() and (out <= v.max() + 1e-12).all()


def test_no_length_is_the_nodal_stimulus():
    xy = _chain(5)
    v = np.arange(len(xy), dtype=float) ** 2
    assert sensed(v, xy, 0.0) is v or np.array_equal(sensed(v, xy, 0.0), v)


def test_node_lengths_sum_to_the_chain_length():
    xy = _chain(7, length=12.0)
    assert node_lengths(xy).sum() == pytest.approx(12.0, rel=1e-14)


def test_the_average_converges_to_the_window_integral_at_second_order():
    # cos(s) averaged with the hat window 1 - |d|/L around s0 = 5 (L = 2): the exact value is
    # 2 (1 - cos L) cos(s0) / L² (the hat's Fourier transform)
    L, s0 = 2.0, 5.0
    exact = 2.0 * (1.0 - np.cos(L)) * np.cos(s0) / L**2
    errors = []
    for k in (10, 20, 40, 80):
        xy = _chain(k)
        i = int(np.argmin(np.abs(xy[:, 0] - s0)))
        errors.append(abs(sensed(np.cos(xy[:, 0]), xy, L)[i] - exact))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-3 and (rates > 1.8).all(), (errors, rates)


def test_a_singular_corner_value_is_sensed_mesh_independently():
    # s^(-0.4) from a corner at s = 0 (the nodal value at the corner itself is the last
    # element's, as recovery gives a finite one): the nodal value at the corner node grows
    # with refinement, the sensed one converges to the window integral
    L, a = 2.0, 0.4
    exact = (1.0 / (1 - a) - 1.0 / (2 - a)) * L ** (1 - a) / (L / 2)
    nodal, sens = [], []
    for k in (20, 80, 320):
        xy = _chain(k)
        s = xy[:, 0].copy()
        s[0] = s[1] / 2  # a finite corner value, growing as h shrinks
        v = s ** -a
        nodal.append(v[0])
        sens.append(sensed(v, xy, L)[0])
    assert nodal[-1] > 2.5 * nodal[0]
    assert abs(sens[-1] - exact) < 0.5 * abs(sens[0] - exact) and abs(sens[-1] - exact) / exact < 0.05


CASE = """
[global]
model = "global_sideplate"
mesh = "coarse"
implant_material = "titanium"
[interface]
interference_mm = 0.01
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[remodeling]
stimulus_length_mm = {length}
[run]
max_iterations = 1
capacity_every = -1
"""


def _fixed_ingrowth(g, h, sx, sy, m, dt, dt_max=None):
    return h, 0


def test_a_run_moves_its_surfaces_by_the_sensed_stimulus(tmp_path):
    from hipstab.config.case import loads
    from hipstab.feedback import run
    from hipstab.feedback.history import History

    moves = {}
    for length in (0.0, 3.0):
        case = loads(CASE.format(length=length))
        run(case, tmp_path / str(length), increment=_fixed_ingrowth, quiet=True, figures=False)
        h = History.open(tmp_path / str(length) / "history.zarr")
        moves[length] = {s: h.surface(s, "displacement")[0] for s in h.attrs["surfaces"]}
    differ = [s for s in moves[0.0] if not np.allclose(moves[0.0][s], moves[3.0][s])]
    assert differ  # the first iteration's moves: same analysis, other rates
    # each surface's move is smoother: its largest node-to-node change is not larger
    for s in moves[0.0]:
        d0 = np.abs(np.diff(np.linalg.norm(moves[0.0][s], axis=1))).max(initial=0.0)
        d3 = np.abs(np.diff(np.linalg.norm(moves[3.0][s], axis=1))).max(initial=0.0)
        assert d3 <= d0 + 1e-12, s
