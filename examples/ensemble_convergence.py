"""The statistics' own error (docs/ensemble.md): P(failure by t) of a toy ensemble at n = 16, 64
and 256 members, against its known answer.

The toy is a smooth axisymmetric stem under a 3000 N axial load: it slips off at the first
analysis (a mechanical failure) iff the interference is below a threshold δ*, found here by
bisection with single analyses; the interference is uniform on [0.001, 0.006] mm, so
P(failure by t) = (δ* − 0.001)/0.005 at every t. Each member is one global analysis.

Run ``python examples/ensemble_convergence.py [--workers N] [--out DIR]``; prints, per sampler
and n, the estimate, its 95 % Wilson interval and width, and the error against the answer.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import hipstab  # noqa: E402
from hipstab.runs.ensemble import run_ensemble  # noqa: E402

LOW, HIGH = 0.001, 0.006
BASE = """
title = "smooth axisymmetric stem under an axial load"
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = 3000.0
[interface]
interference_mm = 0.01
coulomb_f = 0.3
[[interface.segments]]
model = "smooth"
[run]
max_iterations = 1
"""
ENSEMBLE = """
base = "toy.toml"
[sample]
method = "{method}"
n = {n}
seed = 1
[distributions]
"interface.interference_mm" = {{ dist = "uniform", low = {low}, high = {high} }}
[members]
capacity_every = -1
"""


def threshold(case) -> float:
    """δ* by bisection on single analyses (to 0.005/2¹⁴ mm)."""
    def holds(d):
        return hipstab.analyze(hipstab.override(case, {"interface.interference_mm": d})).equilibrium

    lo, hi = LOW, HIGH
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if holds(mid) else (mid, hi)
    return 0.5 * (lo + hi)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--methods", default="sobol,random")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="ensemble_convergence_"))
    out.mkdir(parents=True, exist_ok=True)
    (out / "toy.toml").write_text(BASE)
    p_true = (threshold(hipstab.load_case(out / "toy.toml")) - LOW) / (HIGH - LOW)
    print(f"known answer: P(failure by t) = {p_true:.4f}")
    print("| sampler | n | P(failure by t) | 95 % interval | width | error |")
    print("|---|---|---|---|---|---|")
    for method in args.methods.split(","):
        for n in (16, 64, 256):
            f = out / f"{method}_{n}.toml"
            f.write_text(ENSEMBLE.format(method=method, n=n, low=LOW, high=HIGH))
            t0 = time.perf_counter()
            r = run_ensemble(f, out / f"{method}_{n}", workers=args.workers, quiet=True)
            p = r["p_failure"]
            print(f"| {method} | {n} | {p['p'][-1]:.4f} | [{p['ci_low'][-1]:.3f}, "
                  f"{p['ci_high'][-1]:.3f}] | {p['ci_width'][-1]:.3f} | "
                  f"{p['p'][-1] - p_true:+.4f} |  ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
