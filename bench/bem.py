"""Benchmark of the BEM engine: assemble + solve time on a screw-thread-like cell.

Run ``python bench/bem.py``.  Prints the median time of repeated runs (timeit) for the
20-, 26- and 52-element meshes of SPEC §3.3 (five segments: front, flank roller, side
normal stress, top normal stress, symmetry roller) and, for reference, the time of
``stress_at`` on 20 points along the front at 1 % of an element length.
"""

from __future__ import annotations

import os
import sys
import timeit

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from core.bem import solve  # noqa: E402
from core.bem.benchmarks import thread_cell  # noqa: E402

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


if __name__ == "__main__":
    main()
