"""Two-state analysis per global model and mesh level: the condensed solver against the old one.

For every model (axisymmetric; side-plate A and B at their case loads) and mesh level it times
``two_state_analysis`` (assembly, one condensation per geometry, rest and peak contact
states, stress recovery; no process start, no output writing) as the median of N runs, wall
and CPU (process) time, with the split and the Newton steps of both states; then the
reference Uzawa solver of ``hipstab.engines.contact.uzawa`` (refactorising at every Newton step,
the solver used until 2026-12) on the same stiffness, and the ratio.

Targets (issue "global contact at the physical limit"): axisymmetric default ≤ 50 ms,
side-plate A and B default ≤ 100 ms. Usage: python bench/global_analysis.py [repeats]
"""

import statistics
import sys
import time

import numpy as np

from hipstab.engines.contact.uzawa import solve_contact_uzawa
from hipstab.engines.fem.assembly import stiffness
from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel
from hipstab.plugins.global_sideplate.model import SideplateModel

CASES = [("axisym", AxisymModel(), {"axial_N": 10000.0}, "steel"),
         ("sideplate A", SideplateModel(variant="A"), {"moment_Nmm": 80000.0, "axial_N": 100.0}, "titanium"),
         ("sideplate B", SideplateModel(variant="B"), {"moment_Nmm": 180000.0, "axial_N": 3150.0,
                                                       "abductor_axial_N": 2100.0, "abductor_moment_Nmm": 22500.0}, "titanium")]
TARGET_MS = {"axisym": 50.0, "sideplate A": 100.0, "sideplate B": 100.0}


def timed(fn, repeats):
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def old_two_state(g, f):
    E, nu = g.element_materials()
    K = stiffness(g.mesh, E, nu, g.axisymmetric)
    pr = g.interface.pairs
    rest = solve_contact_uzawa(K, np.zeros(K.shape[0]), g.fixed_dofs, pr, -0.01, 1.0)
    return solve_contact_uzawa(K, f, g.fixed_dofs, pr, -0.01, 1.0, u_ref=rest.u,
                               lam0=rest.force_n, z0=-rest.force_t)


def main(repeats: int = 5) -> None:
    print(f"{'model':12s} {'mesh':8s} {'dofs':>5s} {'pairs':>5s} | {'new ms':>7s} {'cpu ms':>7s} {'asm':>5s} "
          f"{'cond':>5s} {'cont':>5s} {'newton':>6s} | {'old ms':>7s} {'ratio':>6s} | target")
    for name, model, loads, mat in CASES:
        for level in ("coarse", "default", "fine"):
            g = model.build(level, M[mat])
            f = model.loads(g, **loads)
            two_state_analysis(g, 1.0, 0.01, f)  # warm caches
            wall, cpu, r = timed(lambda: two_state_analysis(g, 1.0, 0.01, f), repeats)
            t = r.timings
            its = f"{r.rest.contact.iterations}+{r.peak.contact.iterations}" if r.peak is not None else "-"
            old_wall, _, old = timed(lambda: old_two_state(g, f.ravel()), max(1, repeats // 2))
            target = f"≤ {TARGET_MS[name]:.0f} ms: {'met' if wall * 1e3 <= TARGET_MS[name] else 'missed'}" if level == "default" else ""
            print(f"{name:12s} {level:8s} {2 * g.mesh.n_nodes:5d} {len(g.interface):5d} | {wall * 1e3:7.1f} {cpu * 1e3:7.1f} "
                  f"{t['assembly_s'] * 1e3:5.1f} {t['factorisation_s'] * 1e3:5.1f} {t['contact_s'] * 1e3:5.1f} {its:>6s} | "
                  f"{old_wall * 1e3:7.1f} {old_wall / wall:6.1f} | {target}  {r.reason if not r.equilibrium else ''}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
