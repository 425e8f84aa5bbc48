"""Benchmark: full screw trajectories (σx = 0, σy = −20 and −25 MPa from h = 0.02).

Run: ``python bench/local.py [N_RUNS]``. Prints, per load, the step count, final h_b and
status, and the median over the runs of the wall time and of the process CPU time (per
trajectory and per step; CPU time is the steadier number on a shared machine); then the
split of one step (mesh, BEM solve, stimulus sampling, the rest) at the middle of the
σy = −20 trajectory, as the minimum of repeated calls.

BLAS threads only add overhead at these sizes, so ``OMP_NUM_THREADS`` and
``OPENBLAS_NUM_THREADS`` default to 1 before numpy is imported (as in the CLI).
"""

import os
import statistics
import sys
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from hipstab.local import simulate  # noqa: E402
from hipstab.plugins.screw.model import ScrewModel  # noqa: E402


def _best_ms(fn, n=30):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return 1e3 * best


def step_split(model, result):
    """Milliseconds of the parts of one step at the middle front of ``result``."""
    from hipstab.engines.bem import solve
    from hipstab.local.cell import build_mesh, surface_runs, surface_state
    from hipstab.local.front import resample
    from hipstab.local.simulation import _outline
    from hipstab.local.sampling import sample_points
    from hipstab.config.materials import BONE
    from hipstab.protocols import plan_for

    k = len(result.fronts) // 2
    front = result.fronts[k]
    plan = plan_for(model.mesh_plans(), result.h_b[k])
    cell = _outline(model, front, (), "roller", 0.0, -20.0)
    mesh = build_mesh(cell, plan)
    sol = solve(mesh, BONE.E_MPa, BONE.nu)
    x, n = surface_state(sol, surface_runs(cell)[0])
    pts = sample_points(x, n, 0.005)
    return {
        "outline + mesh": _best_ms(lambda: build_mesh(_outline(model, front, (), "roller", 0.0, -20.0), plan)),
        "BEM solve": _best_ms(lambda: solve(mesh, BONE.E_MPa, BONE.nu)),
        f"stress_at ({len(pts)} points)": _best_ms(lambda: sol.stress_at(pts)),
        "re-seed (spline)": _best_ms(lambda: resample(front, len(front))),
    }, mesh.n_elements


def main(n=5):
    model = ScrewModel()
    for sy in (-20.0, -25.0):
        wall, cpu = [], []
        for _ in range(int(n)):
            t0, c0 = time.perf_counter(), time.process_time()
            r = simulate(model, 0.0, sy, 0.02)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        mw, mc = statistics.median(wall), statistics.median(cpu)
        steps = max(r.steps, 1)
        print(f"screw σy = {sy:g}: {r.steps} steps, {r.status}, h_b = {r.h_b[-1]:.4f}; median of "
              f"{len(wall)}: wall {mw:.2f} s ({1e3 * mw / steps:.1f} ms/step), "
              f"CPU {mc:.2f} s ({1e3 * mc / steps:.1f} ms/step)")
        if sy == -20.0:
            split, n_el = step_split(model, r)
    print(f"one step at the middle of the σy = -20 trajectory ({n_el} elements), best of 30:")
    for name, ms in split.items():
        print(f"  {name:24s} {ms:6.2f} ms")


if __name__ == "__main__":
    main(*sys.argv[1:])
