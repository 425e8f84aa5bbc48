"""Uniform stress patch: quadratic elements on straight sides reproduce it to round-off."""

import numpy as np
from hypothesis import given, settings, strategies as st

from hipstab.engines.bem import Displacement, Fixed, Line, Mesh, Segment, Traction, solve
from hipstab.engines.bem.benchmarks import E, NU, rectangle, uniform_displacement


def _interior_points(w, h, elem_len):
    """Centre, quarter points and points at 1 % of an element length from each side."""
    d = 0.01 * elem_len
    return np.array([
        (0.5 * w, 0.5 * h), (0.25 * w, 0.7 * h), (0.8 * w, 0.3 * h),
        (0.37 * w, d), (w - d, 0.41 * h), (0.63 * w, h - d), (d, 0.52 * h),
        (0.5 * w, d), (w - d, 0.5 * h),  # opposite a node
        (0.9 * w, h - 0.1 * d),  # 0.1 % near a corner
    ])


def test_rectangle_reproduces_uniform_field():
    w, h, sx, sy = 2.0, 1.0, 10.0, -5.0
    sol = solve(rectangle(w, h, sx, sy, n=(3, 2, 3, 2)), E, NU)
    scale = max(abs(sx), abs(sy))
    exact = np.array([sx, sy, 0.0])
    assert np.abs(sol.boundary_stress - exact).max() <= 1e-6 * scale
    assert np.abs(sol.displacement - uniform_displacement(sol.nodes, sx, sy)).max() <= 1e-6 * np.abs(
        uniform_displacement([(w, h)], sx, sy)
    ).max()
    pts = _interior_points(w, h, elem_len=h / 2)
    assert np.abs(sol.stress_at(pts) - exact).max() <= 1e-6 * scale


def test_simple_shear_with_traction_and_displacement():
    """u = (0, γx): Fixed on x = 0, Displacement on x = w, shear Traction on the others."""
    gamma, w, h = 1e-3, 1.5, 1.0
    tau = E / (2 * (1 + NU)) * gamma
    c = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
    segs = [
        Segment(Line(c[0], c[1]), 3, Traction(-tau, 0.0)),
        Segment(Line(c[1], c[2]), 2, Displacement(0.0, gamma * w)),
        Segment(Line(c[2], c[3]), 3, Traction(tau, 0.0)),
        Segment(Line(c[3], c[0]), 2, Fixed()),
    ]
    sol = solve(Mesh(segs), E, NU)
    assert np.abs(sol.boundary_stress - [0.0, 0.0, tau]).max() <= 1e-6 * tau
    assert np.abs(sol.displacement - sol.nodes[:, ::-1] * [0.0, gamma]).max() <= 1e-6 * gamma * w
    assert np.abs(sol.stress_at([(0.7, 0.4), (0.005, 0.6), (1.2, 0.995)]) - [0.0, 0.0, tau]).max() <= 1e-6 * tau


def test_displacement_conditions_patch():
    """Field with ∂u/∂y = 0 (uniaxial strain along x plus rotation): u is constant on x = 0."""
    exx = 2e-3
    lam = E * NU / ((1 + NU) * (1 - 2 * NU))
    mu = E / (2 * (1 + NU))
    # u = (exx x, 0): strain (exx, 0, 0); plane strain stress
    sxx, syy = (lam + 2 * mu) * exx, lam * exx
    c = [(0.0, 0.0), (1.5, 0.0), (1.5, 1.0), (0.0, 1.0)]
    segs = [
        Segment(Line(c[0], c[1]), 3, Traction(0.0, -syy)),
        Segment(Line(c[1], c[2]), 2, Displacement(1.5 * exx, 0.0)),
        Segment(Line(c[2], c[3]), 3, Traction(0.0, syy)),
        Segment(Line(c[3], c[0]), 2, Fixed()),
    ]
    sol = solve(Mesh(segs), E, NU)
    assert np.abs(sol.boundary_stress - [sxx, syy, 0.0]).max() <= 1e-6 * sxx
    assert np.abs(sol.displacement - sol.nodes * [exx, 0.0]).max() <= 1e-6 * 1.5 * exx
    assert np.abs(sol.stress_at([(0.7, 0.4), (0.005, 0.6)]) - [sxx, syy, 0.0]).max() <= 1e-6 * sxx


@settings(max_examples=25, deadline=None)
@given(
    sx=st.floats(-100.0, 100.0),
    sy=st.floats(-100.0, 100.0),
    w=st.floats(0.05, 20.0),
    aspect=st.floats(0.2, 5.0),
    n=st.tuples(*[st.integers(1, 4)] * 4),
)
def test_uniform_patch_property(sx, sy, w, aspect, n):
    h = w * aspect
    sol = solve(rectangle(w, h, sx, sy, n=n), E, NU)
    scale = max(abs(sx), abs(sy), 1e-3)
    exact = np.array([sx, sy, 0.0])
    assert np.abs(sol.boundary_stress - exact).max() <= 1e-6 * scale
    pts = _interior_points(w, h, elem_len=min(w / n[0], h / n[1], w / n[2], h / n[3]))
    assert np.abs(sol.stress_at(pts) - exact).max() <= 1e-6 * scale
