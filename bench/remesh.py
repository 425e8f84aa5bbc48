"""Benchmark of bone remeshing (issue 17): seconds to remesh a side-plate bone mesh.

Run ``python bench/remesh.py [--repeat N] [--size MM]``. For variants A and B on the default
mesh it prints the median wall time (s) of

- ``first``: the first remesh of a run (the built mesh, outline refined to ``--size``);
- ``again``: a remesh of that mesh after a smooth 0.5 mm calcar resorption (what a run
  does when its mesh distorts): gmsh (single-threaded) + resampling + side-plate rebuild;

with the node / bone-element counts and the worst scaled Jacobian of the new mesh.
The target of the issue is ≤ 1 s for the default side-plate mesh (variant A).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from hipstab.config.materials import BUILTIN_MATERIALS  # noqa: E402

TITANIUM = BUILTIN_MATERIALS["titanium"]
from hipstab.engines.fem.quality import check_quality  # noqa: E402
from hipstab.plugins.global_sideplate.model import SideplateModel  # noqa: E402


def _median(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--size", type=float, default=4.0, help="remesh_size_mm (default 4)")
    a = ap.parse_args(argv)
    for variant in ("A", "B"):
        model = SideplateModel(variant=variant)
        g = model.build("default", TITANIUM)
        t_first, first = _median(lambda: model.remeshed(g, a.size, refine=True), a.repeat)
        k = len(first.surfaces["calcar"].nodes)
        pit = np.column_stack([np.zeros(k), -0.5 * np.sin(np.linspace(0, np.pi, k))])
        moved = model.moved(first, {"calcar": pit})
        t_again, again = _median(lambda: model.remeshed(moved, a.size), a.repeat)
        for label, t, geo in (("first", t_first, first), ("again", t_again, again)):
            print(f"variant {variant} default mesh, remesh {label}: {t:.3f} s  "
                  f"({geo.mesh.n_nodes} nodes, {geo.mesh.count('bone')} bone elements, worst "
                  f"scaled Jacobian {check_quality(geo.mesh, 'bone')[1]:.2f})")


if __name__ == "__main__":
    main()
