"""Benchmark: one full screw trajectory (σx = 0, σy = −20 MPa from h = 0.02), median of runs.

Run: ``python bench/local.py [N_RUNS]``.
"""

import statistics
import sys
import time

from core.local import simulate
from plugins.screw.model import ScrewModel


def main(n=3):
    times = []
    for _ in range(int(n)):
        t0 = time.perf_counter()
        r = simulate(ScrewModel(), 0.0, -20.0, 0.02)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    print(f"screw trajectory: {r.steps} steps, status {r.status}, median {med:.2f} s "
          f"({1e3 * med / max(r.steps, 1):.0f} ms/step) over {len(times)} runs")


if __name__ == "__main__":
    main(*sys.argv[1:])
