"""Benchmark of the 3-D global model (issue 18): a two-state analysis, timed, with its memory.

Run ``python bench/global_3d.py [--around N] [--along N] [--compare]``. Prints the unknowns,
interface pairs, the time of each phase (mesh, assembly, condensation, rest and peak contact
solves) and the peak resident memory of the process. ``--compare`` also runs side-plate
model A and the 3-D model of the same bone (no taper, no calcar cut) under the same moment
and prints σ_tt, σ_nn and the contact pressure along the medial and lateral lines of the
frontal mid-plane (3-D: the pairs within half an interface element of y = 0) against s.

Threads: BLAS may use both cores here (the dense interface algebra is most of the time); set
``OMP_NUM_THREADS=1`` to compare with the single-threaded 2-D benchmarks.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from hipstab.globalmodel.analysis import analyze, two_state_analysis  # noqa: E402
from hipstab.config.materials import BUILTIN_MATERIALS as M  # noqa: E402
from hipstab.plugins.global_3d.model import Global3DModel  # noqa: E402

MOMENT, AXIAL, DELTA, F_EFF = 80000.0, 0.0, 0.01, 1.0


def timed_analysis(model, around, along):
    t0 = time.perf_counter()
    g = model.build("default", M["titanium"], {"around": around, "along": along})
    t_mesh = time.perf_counter() - t0
    f = model.loads(g, moment_Nmm=MOMENT, axial_N=AXIAL)
    r = two_state_analysis(g, F_EFF, DELTA, f)
    return g, r, t_mesh


def mid_plane_lines(g, r, size):
    """(side → (s, σ_tt, Δσ_tt, σ_nn, Δσ_nn, p)) of the 3-D pairs on the frontal mid-plane
    (peak state; Δ = peak − rest, the amplitudes the local models get), sorted by s."""
    xyz = g.mesh.points[g.interface.pairs.bone]
    out = {}
    for side in ("medial", "lateral"):
        k = (g.interface.side == side) & (np.abs(xyz[:, 1]) < 0.5 * size)
        o = np.argsort(g.interface.s[k])
        out[side] = tuple(a[k][o] for a in (g.interface.s, r.peak.sigma_t, r.sigma_x, r.peak.sigma_n,
                                            r.sigma_y, r.peak.pressure))
    return out


def compare(around, along):
    from hipstab.plugins.global_sideplate.model import SideplateModel

    g2, r2 = analyze(SideplateModel(variant="A"), "default", M["titanium"],
                     {"moment_Nmm": MOMENT, "axial_N": AXIAL}, DELTA, F_EFF)
    m3 = Global3DModel(taper=0.0, calcar_drop=0.0)
    g3, r3, _ = timed_analysis(m3, around, along)
    print(f"\n2-D side-plate A vs 3-D (same radii, no taper, no calcar cut), M = {MOMENT:g} N·mm, "
          f"δ = {DELTA} mm, f = {F_EFF}")
    print(f"  2-D: {r2.reason}; 3-D: {r3.reason}")
    if not (r2.equilibrium and r3.equilibrium):
        return
    lines = mid_plane_lines(g3, r3, g3.info["interface_size_mm"])
    grid = np.linspace(0.1, 0.9, 9)
    names = ("σ_tt", "Δσ_tt", "σ_nn", "Δσ_nn", "p")
    print("  peak state; Δ = peak − rest (the amplitudes the local models get); MPa; 2D | 3D")
    print(f"  {'side':8s} {'s':>5s} " + " ".join(f"| {n + ' 2D':>9s} {n + ' 3D':>9s} " for n in names))
    for side in ("medial", "lateral"):
        k2 = g2.interface.side == side
        o2 = np.argsort(g2.interface.s[k2])
        s2 = g2.interface.s[k2][o2]
        a2 = [np.interp(grid, s2, v[k2][o2]) for v in (r2.peak.sigma_t, r2.sigma_x, r2.peak.sigma_n,
                                                         r2.sigma_y, r2.peak.pressure)]
        s3, *v3 = lines[side]
        a3 = [np.interp(grid, s3, v) for v in v3]
        for i, s in enumerate(grid):
            print(f"  {side:8s} {s:5.2f} " + " ".join(f"| {a2[j][i]:9.2f} {a3[j][i]:9.2f} " for j in range(5)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--around", type=int, default=16, help="interface elements around the canal")
    ap.add_argument("--along", type=int, default=24, help="elements along the embedded stem")
    ap.add_argument("--compare", action="store_true", help="also compare with side-plate model A")
    a = ap.parse_args(argv)
    g, r, t_mesh = timed_analysis(Global3DModel(), a.around, a.along)
    t = r.timings
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"3-D two-state analysis (global_3d defaults, around={a.around}, along={a.along}): {r.reason}")
    print(f"  unknowns            {g.mesh.n_dofs}")
    print(f"  interface pairs     {len(g.interface)}  (condensed unknowns {3 * len(g.interface) + 6})")
    print(f"  mesh (gmsh)         {t_mesh:7.2f} s")
    print(f"  assembly            {t['assembly_s']:7.2f} s")
    print(f"  condensation        {t['factorisation_s']:7.2f} s")
    print(f"  contact rest+peak   {t['contact_s']:7.2f} s  ({t.get('newton_rest', 0)} + {t.get('newton_peak', 0)} Newton steps)")
    print(f"  analysis total      {t['total_s']:7.2f} s  (+ mesh: {t['total_s'] + t_mesh:.2f} s)")
    print(f"  peak memory (RSS)   {rss:7.0f} MB")
    print(f"  load average        {os.getloadavg()[0]:.1f} (2 cores)")
    if a.compare:
        compare(a.around, a.along)


if __name__ == "__main__":
    main()
