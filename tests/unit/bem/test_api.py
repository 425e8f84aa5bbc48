"""The public surface of hipstab.engines.bem used by the local-remodeling code."""

import numpy as np
import pytest

import hipstab.engines.bem as bem
from hipstab.engines.bem import solve
from hipstab.engines.bem.benchmarks import E, NU, thread_cell


def test_public_names():
    for name in ("Line", "Arc", "Segment", "Mesh", "solve", "Traction", "NormalStress",
                 "Displacement", "Roller", "Fixed", "Free"):
        assert hasattr(bem, name)


def test_solution_layout_on_thread_cell():
    plan = (1, 8, 6, 2, 9)
    mesh = thread_cell(n=plan)
    sol = solve(mesh, E, NU)
    n = sum(2 * k + 1 for k in plan)
    for arr, width in ((sol.nodes, 2), (sol.normals, 2), (sol.displacement, 2), (sol.traction, 2),
                       (sol.boundary_stress, 3)):
        assert arr.shape == (n, width)
    assert [s.stop - s.start for s in sol.segment_slices] == [2 * k + 1 for k in plan]
    for k, seg in enumerate(mesh.segments):
        rows = sol.segment_slices[k]
        assert np.allclose(sol.nodes[rows][0], seg.curve.start)
        assert np.allclose(sol.nodes[rows][-1], seg.curve.end)
    # unit outward normals; front AB (y = −h, travelled in +x) has n = (0, −1)
    assert np.allclose(np.linalg.norm(sol.normals, axis=1), 1.0)
    assert np.allclose(sol.normals[sol.segment_slices[0]], [0.0, -1.0])
    # corner B: two rows, same point, each with its own normal and traction
    b_front, b_flank = sol.segment_slices[0].stop - 1, sol.segment_slices[1].start
    assert np.allclose(sol.nodes[b_front], sol.nodes[b_flank])
    assert not np.allclose(sol.normals[b_front], sol.normals[b_flank])
    assert np.allclose(sol.traction[b_front], 0.0)
    # displacement of the two copies agrees to discretisation accuracy
    scale = np.abs(sol.displacement).max()
    assert np.abs(sol.displacement[b_front] - sol.displacement[b_flank]).max() < 0.05 * scale


def test_free_surface_stress_is_tangential():
    sol = solve(thread_cell(), E, NU)
    rows = sol.segment_slices[0]
    s = sol.boundary_stress[rows]
    n = sol.normals[rows]
    t = np.stack([s[:, 0] * n[:, 0] + s[:, 2] * n[:, 1], s[:, 2] * n[:, 0] + s[:, 1] * n[:, 1]], -1)
    assert np.abs(t).max() < 1e-12


def test_solution_arrays_are_read_only():
    sol = solve(thread_cell(), E, NU)
    with pytest.raises(ValueError):
        sol.displacement[0, 0] = 1.0


def test_stress_at_accepts_single_point():
    sol = solve(thread_cell(), E, NU)
    assert sol.stress_at((0.05, 0.3)).shape == (1, 3)
