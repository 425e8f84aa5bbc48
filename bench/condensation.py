"""The condensation of each shipped geometry: compiled fronts against the SuperLU reference.

For Table 6 case 1, the CalculiX reference mesh, side-plate model A on its default mesh, and
Tables 7 and 8 case 1 (each as its case file builds it), times the whole
``Condensation(method=...)`` — both bodies, rigid modes, W — as the median of N runs in this
process, alternating the two methods twice, and prints the body sizes, both times, their
ratio and the relative difference of the two W. Usage: python bench/condensation.py [repeats]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):   # one BLAS thread, as the CLI
    os.environ.setdefault(_var, "1")

import statistics  # noqa: E402
import sys
import time
from pathlib import Path

import numpy as np

from hipstab.config.case import load_case
from hipstab.feedback.case_analysis import build_geometry
from hipstab.engines.contact.condensed import Condensation
from hipstab.engines.fem.assembly import stiffness
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.config.resolve import resolve
from hipstab.plugins.global_axisym.model import AxisymModel
from hipstab.plugins.global_sideplate.model import SideplateModel

ROOT = Path(__file__).resolve().parents[1]
CCX_COUNTS = {"bone_r": 4, "below": 6, "iface": 39, "stem_r": 4, "top": 9}  # bench/global_vs_calculix.py


def geometries():
    path = ROOT / "cases/table6/case1.toml"
    yield "Table 6 case 1", build_geometry(resolve(load_case(path), str(path)), str(path))
    yield "CalculiX mesh", AxisymModel().build("default", M["steel"], CCX_COUNTS)
    yield "side-plate A default", SideplateModel().build("default", M["titanium"])
    for name in ("table7/case1", "table8/case1"):
        path = ROOT / f"cases/{name}.toml"
        yield name.replace("table", "Table ").replace("/case", " case "), \
            build_geometry(resolve(load_case(path), str(path)), str(path))


def main(repeats: int = 7) -> None:
    print(f"{'geometry':22s} {'body DOFs':>14s} {'fronts ms':>10s} {'SuperLU ms':>11s} {'ratio':>6s} {'W rel diff':>11s}")
    for name, g in geometries():
        E, nu = g.element_materials()
        K = stiffness(g.mesh, E, nu, g.axisymmetric)
        times, W = {"frontal": [], "lu": []}, {}
        for _ in range(2):
            for method in ("frontal", "lu"):
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    c = Condensation(K, g.fixed_dofs, g.interface.pairs, g.mesh.nodes, method=method)
                    times[method].append(time.perf_counter() - t0)
                W[method] = c.W
        tf, tl = (statistics.median(times[k]) * 1e3 for k in ("frontal", "lu"))
        diff = np.abs(W["frontal"] - W["lu"]).max() / np.abs(W["lu"]).max()
        sizes = " + ".join(str(len(b.dofs)) for b in c.bodies)
        print(f"{name:22s} {sizes:>14s} {tf:10.1f} {tl:11.1f} {tl / tf:6.2f} {diff:11.1e}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
