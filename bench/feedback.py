"""Time per feedback iteration and its split (global / local / bookkeeping), peak memory.

    python bench/feedback.py [CASE.toml] [--iterations N] [--local direct|database]

Default: Table 6 case 1 on the coarse mesh with direct local simulation (no database
needed). Prints numbers; asserts nothing.
"""

from __future__ import annotations

import argparse
import resource
import shutil
import tempfile
import time
from pathlib import Path

import attrs
import numpy as np

from hipstab.config.case import load_case
from hipstab.feedback import run
from hipstab.feedback.history import History

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case", nargs="?", default=str(ROOT / "cases" / "table6" / "case1.toml"))
    ap.add_argument("--iterations", type=int, default=2)
    ap.add_argument("--local", default="direct", choices=("direct", "database"))
    ap.add_argument("--mesh", default="coarse")
    args = ap.parse_args()
    case = load_case(args.case)
    case = attrs.evolve(case, global_=attrs.evolve(case.global_, mesh=args.mesh, mesh_counts={}),
                        run=attrs.evolve(case.run, max_iterations=args.iterations))
    out = Path(tempfile.mkdtemp()) / "run"
    t0 = time.perf_counter()
    summary = run(case, out, local=args.local, quiet=True)
    total = time.perf_counter() - t0
    h = History.open(out / "history.zarr")
    g, loc = h.scalar("t_global_s"), h.scalar("t_local_s")
    n = len(g)
    print(f"case {args.case} mesh={args.mesh} local={args.local}: {n} iterations, status {summary['status']}")
    print(f"  per iteration (median): global {np.median(g):.3f} s, local {np.median(loc):.3f} s")
    book = total - g.sum() - loc.sum()
    print(f"  total {total:.2f} s = global {g.sum():.2f} + local {loc.sum():.2f} + bookkeeping/output {book:.2f}")
    print(f"  peak memory (max RSS) {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")
    shutil.rmtree(out.parent, ignore_errors=True)


if __name__ == "__main__":
    main()
