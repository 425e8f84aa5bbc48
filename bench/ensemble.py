"""Benchmark of ensembles (issue 32): the per-member cost and a 64-member Table 7 case 1 wall time.

Run ``python bench/ensemble.py [--part ratio|table7|all] [--workers N] [--out DIR]``
(``HIPSTAB_CACHE`` as for any run: the databases are built first if missing, and that time is
printed apart). It prints

- ``ratio``: the quick-start ensemble (``cases/examples/ensemble_quickstart.toml``, 16 members
  of 40 iterations) on ``--workers`` dask workers: per member the task's wall time over its own
  global analyses + local lookups (the run's ``timings``: ``global`` + ``local``), median, min
  and max, the first task of each worker (numba's compilation) shown apart, and the rest of
  the member's wall time split into λ* (load-capacity bisections), outputs (history writes)
  and set-up; and the same ratio with λ* counted among the global analyses;
- ``table7``: a 64-member Sobol' ensemble of Table 7 case 1 at its shipped settings, each member
  to remodeling time 3000 (the inputs of ``cases/examples/ensemble_table7_case1.toml``): the
  command's wall time, from the dask cluster's start to ensemble.json and the figures, and
  P(failure by 3000) with its interval.

The issue's targets: ratio ≤ 1.5; the 64 members in ≤ 5 min on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from hipstab.runs.ensemble import run_ensemble  # noqa: E402
from hipstab.runs.ensemble_file import load_ensemble  # noqa: E402
from hipstab.runs.tasks import build_databases  # noqa: E402


def _databases(path: Path) -> float:
    t0 = time.perf_counter()
    ens = load_ensemble(path)
    build_databases([m.resolved for m in ens.members], None, quiet=False, build=True)
    return time.perf_counter() - t0


def ratio(out: Path, workers: int) -> None:
    path = ROOT / "cases" / "examples" / "ensemble_quickstart.toml"
    print(f"databases ready in {_databases(path):.1f} s")
    t0 = time.perf_counter()
    run_ensemble(path, out, workers=workers, quiet=True)
    wall = time.perf_counter() - t0
    timings = json.loads((out / "timings.json").read_text())
    rows = []
    for name, t in timings.items():
        summary = json.loads((out / name / "summary.json").read_text())
        rows.append((name, t["task_wall_s"], t["global"], t["local"], t["outputs"],
                     t["total"], summary["timings"].get("capacity", float("nan"))))
    # the first member each worker ran pays numba's compilation: members start in order, so
    # the first `workers` members are those
    first, rest = rows[:workers], rows[workers:]
    r = [w / (g + lo) for _, w, g, lo, *_ in rest]
    print(f"quick-start ensemble, {len(rows)} members on {workers} workers: {wall:.1f} s wall")
    print(f"member wall / (global + local), members after each worker's first: median "
          f"{statistics.median(r):.2f}, min {min(r):.2f}, max {max(r):.2f}")
    r_cap = [w / (g + lo + cap) for _, w, g, lo, _, _, cap in rest]
    print(f"member wall / (global + local + λ*, its trials being two-state analyses too): "
          f"median {statistics.median(r_cap):.2f}, min {min(r_cap):.2f}, max {max(r_cap):.2f}")
    for name, w, g, lo, *_ in first:
        print(f"  first on its worker: {name}: wall {w:.1f} s, global {g:.1f} s, local {lo:.2f} s "
              f"(ratio {w / (g + lo):.2f})")
    w = statistics.median(x[1] for x in rest)
    g = statistics.median(x[2] for x in rest)
    lo = statistics.median(x[3] for x in rest)
    o = statistics.median(x[4] for x in rest)
    tot = statistics.median(x[5] for x in rest)
    cap = statistics.median(x[6] for x in rest)
    print(f"median member: wall {w:.2f} s = global {g:.2f} + local {lo:.2f} + metrics and λ* "
          f"{cap:.2f} + outputs {o:.2f} + set-up and summary {tot - g - lo - o - cap:.2f} + "
          f"task overhead {w - tot:.2f}")


def table7(out: Path, workers: int) -> None:
    src = (ROOT / "cases" / "examples" / "ensemble_table7_case1.toml").read_text()
    text = src.replace('method = "saltelli"\nn = 8', 'method = "sobol"\nn = 64')
    text = text.replace('base = "../table7/case1.toml"',
                        f'base = "{(ROOT / "cases" / "table7" / "case1.toml").as_posix()}"')
    path = out.parent / "table7_case1_64.toml"
    path.write_text(text)
    print(f"databases ready in {_databases(path):.1f} s")
    t0 = time.perf_counter()
    result = run_ensemble(path, out, workers=workers, quiet=True)
    wall = time.perf_counter() - t0
    p = result["p_failure"]
    c = result["outcomes"]["counts"]
    print(f"Table 7 case 1, {result['n_members']} members to t 3000 on {workers} workers: "
          f"{wall:.1f} s wall ({wall / 60:.1f} min)")
    print(f"outcomes {c}; P(failure by {p['times'][-1]:g}) = {p['p'][-1]:.3f} "
          f"[{p['ci_low'][-1]:.3f}, {p['ci_high'][-1]:.3f}] (n known {p['n_known'][-1]})")
    timings = json.loads((out / "timings.json").read_text())
    walls = [t["task_wall_s"] for t in timings.values()]
    gl = [t["global"] + t["local"] for t in timings.values()]
    print(f"member wall: median {statistics.median(walls):.1f} s, sum {sum(walls):.0f} s; "
          f"global + local: median {statistics.median(gl):.1f} s, sum {sum(gl):.0f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("ratio", "table7", "all"), default="all")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="where the ensembles go (default: a "
                    "temporary directory)")
    args = ap.parse_args()
    base = args.out or Path(tempfile.mkdtemp(prefix="bench_ensemble_"))
    base.mkdir(parents=True, exist_ok=True)
    if args.part in ("ratio", "all"):
        ratio(base / "quickstart", args.workers)
    if args.part in ("table7", "all"):
        table7(base / "table7_case1", args.workers)


if __name__ == "__main__":
    main()
