"""Benchmark of the BEM engine: assemble + solve time on a screw-thread-like cell.

Run ``python bench/bem.py [--reference]``.  Prints the median time of repeated runs
(timeit) for the 20-, 26- and 52-element meshes of docs/spec.md §3.3 (five segments: front, flank
roller, side normal stress, top normal stress, symmetry roller) and the time of
``stress_at`` on 20 points along the front at 1 % of an element length; then the fast
assembly against the naive entry-by-entry reference (:mod:`hipstab.engines.bem.reference`) on a
3-element half disk (``--reference``: also on the 20-element cell, minutes).

BLAS threads only add overhead at these matrix sizes (and hurt badly on a busy machine),
so the script defaults ``OMP_NUM_THREADS``/``OPENBLAS_NUM_THREADS`` to 1 before numpy is
imported; the remodeling loop should do the same (or run cases in parallel processes).
"""

from __future__ import annotations

import os
import sys
import time
import timeit

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from hipstab.engines.bem import Arc, Line, Mesh, NormalStress, Roller, Segment, solve  # noqa: E402
from hipstab.engines.bem.assembly import assemble  # noqa: E402
from hipstab.engines.bem.benchmarks import thread_cell  # noqa: E402
from hipstab.engines.bem.reference import assemble_reference  # noqa: E402

PLANS = {
    "20 elements (4, 2, 6, 2, 6)": (4, 2, 6, 2, 6),
    "26 elements (1, 8, 6, 2, 9)": (1, 8, 6, 2, 9),
    "52 elements (2, 16, 12, 4, 18)": (2, 16, 12, 4, 18),
    "40 elements (8, 4, 12, 4, 12)": (8, 4, 12, 4, 12),
}


def _median_ms(fn, number, repeat=15):
    times = timeit.repeat(fn, number=number, repeat=repeat)
    return 1e3 * float(np.median(times)) / number


def main():
    print(f"numpy {np.__version__}; threads: OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")
    print(f"{'mesh':34s} {'nodes':>5s} {'solve [ms]':>11s} {'stress_at(20) [ms]':>19s}")
    for name, plan in PLANS.items():
        mesh = thread_cell(n=plan, h=0.2)
        sol = solve(mesh, 1000.0, 0.3)
        t_solve = _median_ms(lambda: solve(mesh, 1000.0, 0.3), number=10)
        front = sol.segment_slices[0]
        x = np.linspace(0.005, sol.nodes[front][-1, 0] - 0.005, 20)
        elem = np.ptp(sol.nodes[front][:, 0]) / plan[0]
        pts = np.stack([x, np.full_like(x, -0.2 + 0.01 * elem)], -1)
        t_int = _median_ms(lambda: sol.stress_at(pts), number=10)
        print(f"{name:34s} {len(sol.nodes):5d} {t_solve:11.2f} {t_int:19.2f}")

    cases = {"half disk, 3 elements": Mesh([
        Segment(Line((-1.0, 0.0), (1.0, 0.0)), 1, Roller()),
        Segment(Arc((0.0, 0.0), 1.0, 0.0, np.pi), 2, NormalStress(-1.0)),
    ])}
    if "--reference" in sys.argv:
        cases["thread cell, 20 elements"] = thread_cell(n=(4, 2, 6, 2, 6))
    print(f"\n{'fast vs reference':34s} {'fast [ms]':>9s} {'ref [s]':>8s} {'max rel diff H':>15s} {'G':>9s}")
    for name, mesh in cases.items():
        t_fast = _median_ms(lambda: assemble(mesh, 1000.0, 0.3), number=10)
        t0 = time.perf_counter()
        Hr, Gr = assemble_reference(mesh, 1000.0, 0.3)
        t_ref = time.perf_counter() - t0
        H, G = assemble(mesh, 1000.0, 0.3)
        dh = np.abs(H - Hr).max() / np.abs(H).max()
        dg = np.abs(G - Gr).max() / np.abs(G).max()
        print(f"{name:34s} {t_fast:9.2f} {t_ref:8.2f} {dh:15.1e} {dg:9.1e}")


if __name__ == "__main__":
    main()
