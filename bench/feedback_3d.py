"""Benchmark of the 3-D feedback loop (issue 18): seconds per iteration and peak memory.

Run ``python bench/feedback_3d.py [--case cases/global_3d/coarse.toml] [--iterations N]
[--mesh coarse|default] [--local database|direct]``. It runs the case's feedback loop for N
iterations (the databases it needs are built into the cache first, not timed) into a temporary
directory and prints per iteration the wall time split into the global analysis, the local
lookups and the rest (surface moves, mesh motion, quality, history, VTU), then the median
seconds per iteration, the extrapolation to the issue's 100 iterations (target ≤ 15 min) and
the peak resident memory (target ≤ 4 GB). Numbers, not assertions: the machine is shared.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import attrs  # noqa: E402

from hipstab.config.case import load_case  # noqa: E402
from hipstab.hookspecs import hookimpl  # noqa: E402


class _Clock:
    """Observer: wall time between iteration ends and the record's analysis / lookup times."""

    def __init__(self):
        self.rows, self.t = [], time.perf_counter()

    @hookimpl
    def hipstab_iteration(self, state):
        now = time.perf_counter()
        sc = state.scalars
        self.rows.append((state.iteration, now - self.t, sc["t_global_s"], sc["t_local_s"], state.status))
        self.t = now


def main(argv=None) -> None:
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default=os.path.join(here, "..", "cases", "global_3d", "coarse.toml"))
    p.add_argument("--iterations", type=int, default=5)
    p.add_argument("--mesh", default=None, help="override [global] mesh")
    p.add_argument("--local", default=None, help="database | direct (default: the case's)")
    args = p.parse_args(argv)

    from hipstab.feedback import run

    case = load_case(args.case)
    case = attrs.evolve(case, run=attrs.evolve(case.run, max_iterations=args.iterations, vtu_every=10**6))
    if args.mesh:
        case = attrs.evolve(case, global_=attrs.evolve(case.global_, mesh=args.mesh))
    clock = _Clock()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = run(case, os.path.join(tmp, "r"), local=args.local, quiet=True, observers=[clock],
                      file=args.case)
        total = time.perf_counter() - t0
    print(f"case {args.case}, mesh {case.global_.mesh}: {summary['iterations']} iterations, "
          f"status {summary['status']} ({summary['reason']}), total {total:.1f} s")
    print(f"{'iter':>4} {'wall_s':>8} {'global_s':>8} {'local_s':>8} {'other_s':>8}  status")
    for it, wall, tg, tl, status in clock.rows:
        print(f"{it:4d} {wall:8.2f} {tg:8.2f} {tl:8.2f} {wall - tg - tl:8.2f}  {status}")
    walls = [r[1] for r in clock.rows[1:]] or [r[1] for r in clock.rows]  # the first holds set-up
    med = statistics.median(walls)
    peak_gb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2
    print(f"median {med:.2f} s/iteration (after the first); 100 iterations ≈ {100 * med / 60:.1f} min "
          f"(target 15 min); peak RSS {peak_gb:.2f} GB (target 4 GB)")


if __name__ == "__main__":
    main()
