"""hipstab's two-state axisymmetric analysis against CalculiX on the identical mesh, in one run.

The mesh is the CalculiX reference deck's (``[global.mesh_counts]`` of ``global_axisym``):
bone 4 radial × 45 axial elements (6 below the stem tip), stem 4 × 48, 39 interface elements
of 5/3 mm with matching nodes; steel stem, δ = 0.01 mm, μ = 1, rest state (interference) and
peak state (+ 10 kN axial). CalculiX (``ccx``, 2 threads) solves the same two steps with
surface-to-surface penalty contact (tests/unit/globalmodel/ccx_deck.py). The two are run
alternately; medians, their ratio and the median of the per-run ratios (robust to the machine's
drift) are printed, then the results side by side: rest pressure
at mid-interface, peak pressure at z = 50 mm, the slip zone and the largest micromotion.

hipstab's time is the two-state analysis (assembly, factorisation, both contact states,
stress recovery) in this process, without process start and output writing; the whole
``hipstab analyze`` process is timed too. Usage: python bench/global_vs_calculix.py [runs]
"""

from __future__ import annotations

import os

# BLAS threads only add overhead at these sizes: one thread before numpy loads, as the CLI
# does (hipstab.cli.main); ccx gets its two threads in its own environment (run_ccx)
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import importlib.util  # noqa: E402
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_axisym.model import AxisymModel

ROOT = Path(__file__).resolve().parents[1]
COUNTS = {"bone_r": 4, "below": 6, "iface": 39, "stem_r": 4, "top": 9}
DELTA, MU, AXIAL = 0.01, 1.0, 10000.0
CASE = f"""title = "CalculiX reference mesh: axisymmetric, steel, interference {DELTA} mm, {AXIAL:g} N"
[global]
model = "global_axisym"
implant_material = "steel"
[global.mesh_counts]
{chr(10).join(f'{k} = {v}' for k, v in COUNTS.items())}
[loads]
axial_N = {AXIAL}
[interface]
interference_mm = {DELTA}
initial_f_eff = {MU}
[[interface.segments]]
model = "smooth"
coulomb_f = {MU}
"""


def _deck():
    spec = importlib.util.spec_from_file_location("ccx_deck", ROOT / "tests/unit/globalmodel/ccx_deck.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run_ccx(deck, geometry, folder: Path) -> tuple[float, dict]:
    inp = folder / "ref.inp"
    deck.write_deck(inp, geometry, DELTA, MU, axial_N=AXIAL)
    env = dict(os.environ, OMP_NUM_THREADS="2", CCX_NPROC_STIFFNESS="2", CCX_NPROC_EQUATION_SOLVER="2")
    t0 = time.perf_counter()
    run = subprocess.run(["ccx", "-i", inp.stem], cwd=folder, env=env, capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - t0
    if run.returncode != 0 or "*ERROR" in run.stdout:
        raise RuntimeError(run.stdout[-2000:] + run.stderr[-2000:])
    return wall, deck.read_frd_steps(folder / "ref.frd")


def run_hipstab(geometry, loads) -> tuple[float, object]:
    t0 = time.perf_counter()
    r = two_state_analysis(geometry, MU, DELTA, loads)
    return time.perf_counter() - t0, r


def run_analyze_process(case: Path, out: Path) -> tuple[float, float]:
    """Wall time of a whole ``hipstab analyze`` process, and its own analysis time (the
    uncompiled one-shot path: numpy assembly, SuperLU condensation) from analysis.json."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "hipstab.cli.main", "analyze", str(case), "--out", str(out)],
                   check=True, capture_output=True)
    wall = time.perf_counter() - t0
    return wall, json.loads((out / "analysis.json").read_text())["timings"]["total_s"]


def main(runs: int = 3) -> None:
    if shutil.which("ccx") is None:
        sys.exit("ccx not on PATH: apt-get install calculix-ccx")
    deck = _deck()
    model = AxisymModel()
    g = model.build("default", M["steel"], COUNTS)
    loads = model.loads(g, axial_N=AXIAL)
    print(f"mesh: {g.info['elements']} elements, {g.mesh.n_nodes} nodes, {len(g.interface)} interface pairs")
    run_hipstab(g, loads)  # compile/warm caches once
    t_ccx, t_hip, t_proc, t_one = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        case = tmp / "ref.toml"
        case.write_text(CASE)
        for k in range(runs):
            tc, frd = run_ccx(deck, g, tmp)
            th, r = run_hipstab(g, loads)
            tp, to = run_analyze_process(case, tmp / f"an{k}")
            t_ccx.append(tc), t_hip.append(th), t_proc.append(tp), t_one.append(to)
            print(f"run {k + 1}: ccx {tc:.2f} s   hipstab analysis {th * 1e3:.1f} ms   hipstab analyze "
                  f"process {tp:.2f} s (its uncompiled analysis {to * 1e3:.1f} ms)", flush=True)
    mc, mh, mp, mo = (statistics.median(x) for x in (t_ccx, t_hip, t_proc, t_one))
    paired = statistics.median(c / h for c, h in zip(t_ccx, t_hip))
    print(f"\nmedian of {runs}: ccx {mc:.2f} s | hipstab two-state analysis {mh * 1e3:.1f} ms "
          f"(ratio {mc / mh:.0f}x; median of the per-run ratios {paired:.0f}x) | hipstab analyze "
          f"whole process {mp:.2f} s (ratio {mc / mp:.1f}x), its uncompiled analysis "
          f"{mo * 1e3:.1f} ms (ratio {mc / mo:.0f}x)")
    print(f"hipstab split: {', '.join(f'{k} {v * 1e3:.1f} ms' if k.endswith('_s') else f'{k} {v}' for k, v in r.timings.items())}")

    # results side by side
    itf = g.interface
    bone = itf.pairs.bone
    z = g.mesh.nodes[bone, 1]
    contact = frd["CONTACT"]  # per step: COPEN, CSLIP1, CSLIP2, CPRESS, CSHEAR1, CSHEAR2
    p_rest_c = np.array([contact[0][n + 1][3] for n in bone])
    p_peak_c = np.array([contact[-1][n + 1][3] for n in bone])
    # micromotion from the nodal displacements: Δ(u_bone − u_stem)·t between the two steps
    # (CalculiX's CSLIP/CSTR tangential output is unusable with CAX elements, LIBNOTES)
    disp = frd["DISP"]
    rel = np.array([(disp[-1][b + 1][:2] - disp[-1][s + 1][:2]) - (disp[0][b + 1][:2] - disp[0][s + 1][:2])
                    for b, s in zip(itf.pairs.bone, itf.pairs.stem)])
    slip_c = np.einsum("ij,ij->i", rel, itf.pairs.tangent)
    mid = np.abs(itf.s - 0.5) < 0.15
    at50 = np.argmin(np.abs(z - 50.0))
    mm_h = r.micromotion
    def zone(mm):
        on = mm > 0.01 * mm.max()
        return f"z {z[on].min():.1f}–{z[on].max():.1f} mm ({int(on.sum())} of {len(mm)} pairs)" if on.any() else "none"

    rows = [("rest pressure, mid-interface mean (MPa)", r.rest.pressure[mid].mean(), p_rest_c[mid].mean()),
            (f"peak pressure at z = {z[at50]:.2f} mm (MPa)", r.peak.pressure[at50], p_peak_c[at50]),
            ("largest micromotion rest→peak (mm)", mm_h.max(), np.abs(slip_c).max())]
    print(f"\n{'quantity':45s} {'hipstab':>12s} {'CalculiX':>12s} {'rel. diff':>10s}")
    for name, h, c in rows:
        print(f"{name:45s} {h:12.5g} {c:12.5g} {(h - c) / c:+10.2%}")
    print(f"{'slip zone (micromotion > 1% of the largest)':45s} hipstab {zone(mm_h)} | CalculiX {zone(np.abs(slip_c))}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
