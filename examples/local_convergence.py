"""Sampling-rule study (docs/spec.md §2): stimulus convergence with the mesh at fixed d_s, and how
results move with d_s (2.5, 5, 10 µm). Screw cell, σx = 0, σy = −20 MPa.

Run: ``python examples/local_convergence.py``. Prints (1) the front-averaged stimulus per
MPa on the straight initial front (the docs/spec.md §2 calibration numbers) and the largest
nodal change of S between the default, fine (×2) and ×4 plans, interpolated along the
front; (2) final h_b, h_m of full trajectories for plan default/fine and d_s = 2.5/5/10 µm.
"""

import numpy as np

from hipstab.engines.bem import solve
from hipstab.local import LocalSettings, simulate
from hipstab.local.cell import build_mesh, surface_runs, surface_state
from hipstab.local.sampling import surface_stimulus
from hipstab.config.materials import BONE
from hipstab.protocols import plan_for
from hipstab.science.remodeling import RemodelingLaw
from hipstab.plugins.screw.model import ScrewModel


def static_stimulus(model, h, factor, depth=0.005, sigma=-1.0):
    plan = plan_for(model.mesh_plans(), h).refined(factor) if factor > 1 else plan_for(model.mesh_plans(), h)
    front = model.initial_front(h, 2 * plan.count("AB") + 1)
    cell = model.outline(front, "roller", 0.0, sigma)
    sol = solve(build_mesh(cell, plan), BONE.E_MPa, BONE.nu)
    x, n = surface_state(sol, surface_runs(cell)[0])
    s = surface_stimulus(sol, x, n, depth, BONE, RemodelingLaw())
    u = np.linspace(0, 1, len(s))
    return u, s


def main():
    m = ScrewModel()
    print("(1) static screw front, sigma_y = -1 MPa, d_s = 5 um")
    print("   h     mean S/MPa [ue]: default  fine   x4   | max |dS|/S default-x4  fine-x4")
    for h in (0.02, 0.1, 0.2, 0.3, 0.4, 0.48):
        res = {f: static_stimulus(m, h, f) for f in (1, 2, 4)}
        ref_u, ref_s = res[4]
        means = [np.trapezoid(s, u) * 1e6 for u, s in res.values()]
        errs = [np.max(np.abs(np.interp(res[f][0], ref_u, ref_s) - res[f][1]) / ref_s.mean())
                for f in (1, 2)]
        print(f"  {h:4.2f}   {means[0]:7.1f} {means[1]:7.1f} {means[2]:7.1f} |   "
              f"{100 * errs[0]:5.2f}%   {100 * errs[1]:5.2f}%")
    print("(2) trajectories from h0 = 0.02, sigma_y = -20 MPa")
    for label, st in (("default d_s=5um", LocalSettings()),
                      ("fine    d_s=5um", LocalSettings(plan="fine")),
                      ("default d_s=2.5um", LocalSettings(sampling_depth_mm=0.0025)),
                      ("default d_s=10um", LocalSettings(sampling_depth_mm=0.010)),
                      ("default max_step=2.5um", LocalSettings(max_step_mm=0.0025))):
        r = simulate(m, 0.0, -20.0, 0.02, settings=st)
        print(f"  {label:24s} h_b={r.h_b[-1]:.4f} h_m={r.h_m[-1]:.4f} {r.status} ({r.steps} steps)")


if __name__ == "__main__":
    main()
