"""Run a shipped case with and without bone remeshing, past the old distortion stop (issue 17).

    python examples/remeshing/long_runs.py CASE.toml --out DIR [--remesh] [--size MM]
        [--surface-size MM] [--below J] [--every N] [--max-iterations N] [--max-time T] [--db-step 5]
        [--mesh default] [--count NAME=N ...] [--offset-corners] [--slide-ends] [--stimulus-length MM]
        [--capacity-every -1|0|N]

The overrides are dotted case keys (``hipstab.override``) and are printed with the result:
status, reason, iterations, remodeling time, remeshes, calcar and lateral-corner resorption
(mm²), interface resorbed length (mm), λ* first → last, wall time. The 5 MPa screw/bead
databases are built into the cache on first use (minutes) or reused.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--out", required=True)
    ap.add_argument("--remesh", action="store_true")
    ap.add_argument("--size", type=float, default=4.0)
    ap.add_argument("--surface-size", type=float, default=0.0,
                    help="[run] remesh_surface_size_mm (0: remesh_size_mm)")
    ap.add_argument("--below", type=float, default=0.3)
    ap.add_argument("--every", type=int, default=0)
    ap.add_argument("--max-iterations", type=int, default=300)
    ap.add_argument("--max-time", type=float, default=None)
    ap.add_argument("--db-step", type=float, default=5.0)
    ap.add_argument("--mesh", default=None)
    ap.add_argument("--count", action="append", default=[],
                    help="[global.mesh_counts] NAME=N (e.g. band=8: the initial mesh's interface "
                         "rows under the bone top), repeatable")
    ap.add_argument("--offset-corners", action="store_true",
                    help="[remodeling] offset_corners = true (kinks keep their angle)")
    ap.add_argument("--stimulus-length", type=float, default=0.0,
                    help="[remodeling] stimulus_length_mm (free surfaces sense the stimulus "
                         "averaged over this length; 0: nodal)")
    ap.add_argument("--slide-ends", action="store_true",
                    help='[remodeling] interface_ends = "slide" (interface ends slide along the stem)')
    ap.add_argument("--capacity-every", type=int, default=0)
    a = ap.parse_args(argv)

    import hipstab

    changes = {"run.max_iterations": a.max_iterations, "run.database_step_MPa": a.db_step,
               "run.capacity_every": a.capacity_every, "run.remesh": a.remesh}
    if a.remesh:
        changes |= {"run.remesh_size_mm": a.size, "run.remesh_below_scaled_jacobian": a.below,
                    "run.remesh_every": a.every, "run.remesh_surface_size_mm": a.surface_size}
    if a.offset_corners:
        changes["remodeling.offset_corners"] = True
    if a.slide_ends:
        changes["remodeling.interface_ends"] = "slide"
    if a.stimulus_length:
        changes["remodeling.stimulus_length_mm"] = a.stimulus_length
    if a.max_time is not None:
        changes["run.max_time"] = a.max_time
    if a.mesh:
        changes["global.mesh"] = a.mesh
    for item in a.count:
        name, _, n = item.partition("=")
        changes[f"global.mesh_counts.{name}"] = int(n)
    case = hipstab.load_case(a.case, changes)
    t0 = time.perf_counter()
    s = hipstab.run(case, a.out, quiet=True).summary
    m = s["metrics"]
    lam = m.get("load_capacity_factor", {})
    row = {"case": a.case, "overrides": changes, "status": s["status"], "reason": s["reason"],
           "iterations": s["iterations"], "time": s["time"], "remeshes": m.get("remeshes", 0),
           "calcar_mm2": m.get("calcar_resorption_mm2"),
           "lateral_corner_mm2": m.get("lateral_corner_resorption_mm2"),
           "interface_resorbed_mm": m.get("interface_resorbed_length_mm"),
           "load_factor": [lam.get("initial"), lam.get("last")], "wall_s": time.perf_counter() - t0}
    print(json.dumps(row))
    (Path(a.out) / "long_run.json").write_text(json.dumps(row, indent=2))


if __name__ == "__main__":
    main()
