"""Cold start: the README's main job with an empty numba cache against the same job warm.

    python bench/cold_start.py [CASE.toml] [--no-baseline]

Runs ``hipstab run CASE --out …`` as whole processes, each with an empty database cache
(``HIPSTAB_CACHE``), in one invocation, side by side:

1. cold, warm-up off (``HIPSTAB_WARMUP=0``): an empty numba cache (``NUMBA_CACHE_DIR``),
   every process compiling what it uses on first use (the code before the warm-up);
2. cold: an empty numba cache, the database build's workers compiling the kernel groups side
   by side (:mod:`hipstab.warmup`);
3. warm: the numba cache job 2 left.

Prints the wall times, the ratios cold / warm (target ≤ 2), each job's time breakdown
(``summary.json`` ``timings``) and the machine's load. ``--no-baseline`` skips job 1.
Asserts nothing. Default case: ``cases/examples/quickstart.toml``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def job(case: str, scratch: Path, name: str, numba_dir: Path, warmup: bool) -> tuple[float, dict]:
    env = dict(os.environ, HIPSTAB_CACHE=str(scratch / f"db-{name}"), NUMBA_CACHE_DIR=str(numba_dir),
               HIPSTAB_WARMUP="1" if warmup else "0")
    hipstab = Path(sys.executable).with_name("hipstab")
    out = scratch / f"run-{name}"
    t0 = time.perf_counter()
    subprocess.run([str(hipstab), "run", case, "--out", str(out), "--quiet"], env=env, check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    return wall, json.loads((out / "summary.json").read_text()).get("timings", {})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case", nargs="?", default=str(ROOT / "cases" / "examples" / "quickstart.toml"))
    ap.add_argument("--no-baseline", action="store_true")
    args = ap.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="hipstab-cold-"))
    load0 = os.getloadavg()[0]
    rows = []
    if not args.no_baseline:
        rows.append(("cold, no warm-up", *job(args.case, scratch, "base", scratch / "numba-base", False)))
    rows.append(("cold", *job(args.case, scratch, "cold", scratch / "numba", True)))
    rows.append(("warm", *job(args.case, scratch, "warm", scratch / "numba", True)))
    warm = rows[-1][1]
    print(f"case {args.case}; load average {load0:.1f} before, {os.getloadavg()[0]:.1f} after "
          f"({os.cpu_count()} cores)")
    for name, wall, t in rows:
        parts = ", ".join(f"{k} {v:.1f}" for k, v in t.items() if k != "total" and abs(v) >= 0.05)
        print(f"{name:17s} {wall:6.1f} s  ({wall / warm:.2f} × warm)   {parts}")


if __name__ == "__main__":
    main()
