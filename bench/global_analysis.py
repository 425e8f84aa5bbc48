"""Time one two-state analysis per global model and mesh level (median of N runs).

Prints assembly, factorisation and contact-iteration times and peak Python memory
(tracemalloc). Usage: PYTHONPATH=. python bench/global_analysis.py [repeats]
"""

import sys
import time
import tracemalloc

from hipstab.core.globalmodel import two_state_analysis
from hipstab.core.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel
from hipstab.plugins.global_sideplate.model import SideplateModel

CASES = [(AxisymModel(), {"axial_N": 10000.0}, "steel"),
         (SideplateModel(variant="A"), {"moment_Nmm": 80000.0, "axial_N": 100.0}, "titanium"),
         (SideplateModel(variant="B"), {"moment_Nmm": 180000.0, "axial_N": 3150.0,
                                        "abductor_axial_N": 2100.0, "abductor_moment_Nmm": 15000.0}, "titanium")]


def main(repeats: int = 3) -> None:
    print(f"{'model':18s} {'mesh':8s} {'total':>7s} {'asm':>6s} {'fact':>6s} {'contact':>7s} {'iters':>5s} {'MB':>6s}")
    for model, loads, mat in CASES:
        for level in ("coarse", "default", "fine"):
            g = model.build(level, M[mat])
            f = model.loads(g, **loads)
            runs = []
            for _ in range(repeats):
                tracemalloc.start()
                t0 = time.perf_counter()
                r = two_state_analysis(g, 1.0, 0.01, f)
                total = time.perf_counter() - t0
                peak = tracemalloc.get_traced_memory()[1] / 1e6
                tracemalloc.stop()
                runs.append((total, r.timings, peak))
            med = sorted(runs, key=lambda x: x[0])[len(runs) // 2]
            t = med[1]
            name = model.name + ("/" + model.variant if hasattr(model, "variant") else "")
            print(f"{name:18s} {level:8s} {med[0]:7.3f} {t['assembly_s']:6.3f} {t['factorisation_s']:6.3f} "
                  f"{t['contact_s']:7.3f} {t['contact_iterations']:5d} {med[2]:6.1f}  {r.reason}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
