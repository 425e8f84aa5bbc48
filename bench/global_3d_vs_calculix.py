"""hipstab's 3-D two-state analysis against CalculiX on the identical tet10 mesh, in one run.

Run ``python bench/global_3d_vs_calculix.py [--mesh coarse|default] [--around N --along N]
[--runs N] [--penalty P --stick-slope K] [--keep DIR]``. The 3-D
femur of ``plugins/global_3d`` (titanium stem, δ = 0.01 mm, f = 1, M = 80 N·m about the
anterior–posterior axis, as ``bench/global_3d.py``) is written as a CalculiX deck: C3D10
elements (hipstab's points and element numbers + 1; mid-edge nodes matched to CalculiX's
edge order geometrically), the same supports and nodal forces, and the interface as
surface-to-surface penalty contact (slave: the bone's canal facets, master: the stem's) with
Coulomb friction μ = 1. The interference is built into the geometry: each stem interface
node is moved δ along its pair's normal (stem → bone), and CalculiX resolves the overlap in
step 1 (rest); step 2 adds the loads (peak). ``ccx`` runs with 2 threads; hipstab's analysis
with BLAS on 2 threads. The two are run alternately, medians and the median of the per-run
ratios printed, then the two solutions side by side (:func:`compare`).

The penalty (linear pressure–overclosure slope, MPa/mm) and the stick slope are
:data:`PENALTY` = 1e5 and :data:`STICK_SLOPE` = 1e4 unless ``--penalty`` / ``--stick-slope`` say
otherwise. The axisymmetric reference deck's 1e7 / 1e6 do not converge here: on the coarse
femur CalculiX cut the rest increment back 6 times (60 iterations each) and stopped with "too
many cutbacks" after 10 min; 1e6 / 1e6 failed its first two attempts (38 and 60 iterations).
CalculiX's contact is a penalty method: its gaps carry an overclosure of p/PENALTY (6e-5 mm at
6 MPa, 0.6 % of δ) and its stuck pairs an elastic slip of τ/STICK_SLOPE (≈ 5e-4 mm at 5 MPa, the
size of the mean micromotion); hipstab's are exact to ``tol_gap`` = 1e-7 mm.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from hipstab.globalmodel.analysis3d import two_state_analysis_3d  # noqa: E402
from hipstab.config.materials import BUILTIN_MATERIALS as M  # noqa: E402
from hipstab.plugins.global_3d.model import Global3DModel  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DELTA, MU, MOMENT = 0.01, 1.0, 80000.0
PENALTY, STICK_SLOPE = 1.0e5, 1.0e4
_F = "{:.10e}"
#: C3D10 edge order (zero-based corners) of its nodes 5–10
_EDGES = ((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3))
#: C3D10 faces (zero-based corners): S1 1-2-3, S2 1-4-2, S3 2-4-3, S4 3-4-1
_FACES = {1: (0, 1, 2), 2: (0, 3, 1), 3: (1, 3, 2), 4: (2, 3, 0)}


def _deck_helpers():
    spec = importlib.util.spec_from_file_location("ccx_deck", ROOT / "tests/unit/globalmodel/ccx_deck.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def c3d10(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """(E, 10) connectivity in CalculiX's order: corners with positive volume, then each
    C3D10 edge's mid node (the element's mid node nearest the edge's midpoint)."""
    t = tets.copy()
    x = points[t[:, :4]]
    vol = np.einsum("ij,ij->i", np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), x[:, 3] - x[:, 0])
    neg = vol < 0
    t[neg, 1], t[neg, 2] = tets[neg, 2], tets[neg, 1]
    mids = t[:, 4:]
    out = np.empty_like(t)
    out[:, :4] = t[:, :4]
    for k, (a, b) in enumerate(_EDGES):
        c = 0.5 * (points[t[:, a]] + points[t[:, b]])
        d = np.linalg.norm(points[mids] - c[:, None, :], axis=2)
        out[:, 4 + k] = mids[np.arange(len(t)), d.argmin(axis=1)]
    if np.any(np.sort(out[:, 4:], axis=1) != np.sort(mids, axis=1)):
        raise RuntimeError("mid-edge nodes could not be matched to C3D10's edges")
    return out


def _faces_on(conn, points, elems, node_set):
    """(element, face) of ``elems`` whose three corners lie in ``node_set`` and whose normal is
    not along the axis (the canal's lateral surface, as the model's interface)."""
    out = []
    inset = np.zeros(len(points), bool)
    inset[list(node_set)] = True
    for k, (a, b, c) in _FACES.items():
        ok = inset[conn[elems, a]] & inset[conn[elems, b]] & inset[conn[elems, c]]
        e = elems[ok]
        n = np.cross(points[conn[e, b]] - points[conn[e, a]], points[conn[e, c]] - points[conn[e, a]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        out += [(int(i), k) for i in e[np.abs(n[:, 2]) < 0.7]]
    return out


def _lines(values, per_line=8):
    values = list(values)
    return [", ".join(str(v) for v in values[i:i + per_line]) + "," for i in range(0, len(values), per_line)]


def write_deck(path: Path, g, loads: np.ndarray, penalty: float = PENALTY,
               stick_slope: float = STICK_SLOPE) -> None:
    """The CalculiX deck (the module docstring) of a 3-D geometry ``g`` with nodal ``loads``."""
    solid, pairs = g.mesh, g.interface.pairs
    pts = solid.points.copy()
    pts[pairs.stem] += DELTA * pairs.normal
    conn = c3d10(solid.points, solid.tets)
    stem = np.flatnonzero(solid.region_mask("stem"))
    bone = np.setdiff1d(np.arange(solid.n_elements), stem)
    E, nu = g.element_materials()
    L = ["*HEADING", "hipstab global_3d femur, interference fit (bench/global_3d_vs_calculix.py)", "*NODE"]
    L += [f"{i + 1}, {_F.format(x)}, {_F.format(y)}, {_F.format(z)}" for i, (x, y, z) in enumerate(pts)]
    mats = sorted({(float(a), float(b)) for a, b in zip(E, nu)})
    for k, (Ek, nuk) in enumerate(mats):
        ids = np.flatnonzero((E == Ek) & (nu == nuk))
        L.append(f"*ELEMENT, TYPE=C3D10, ELSET=E{k}")
        L += [f"{e + 1}, " + ", ".join(str(n + 1) for n in conn[e]) for e in ids]
        L += [f"*MATERIAL, NAME=M{k}", "*ELASTIC", f"{_F.format(Ek)}, {_F.format(nuk)}",
              f"*SOLID SECTION, ELSET=E{k}, MATERIAL=M{k}"]
    for name, elems, nodes in (("SBONE", bone, pairs.bone), ("SSTEM", stem, pairs.stem)):
        L.append(f"*SURFACE, NAME={name}, TYPE=ELEMENT")
        L += [f"{e + 1}, S{k}" for e, k in _faces_on(conn, solid.points, elems, set(nodes.tolist()))]
    L += ["*SURFACE INTERACTION, NAME=IFIT", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
          _F.format(penalty), "*FRICTION", f"{_F.format(MU)}, {_F.format(stick_slope)}",
          "*CONTACT PAIR, INTERACTION=IFIT, TYPE=SURFACE TO SURFACE", "SBONE, SSTEM", "*BOUNDARY"]
    L += [f"{d // 3 + 1}, {d % 3 + 1}, {d % 3 + 1}" for d in np.asarray(g.fixed_dofs)]
    out = ["*NODE FILE", "U", "*CONTACT FILE", "CDIS, CSTR", "*END STEP"]
    L += ["*STEP, INC=200", "*STATIC", "1.0, 1.0", *out, "*STEP, INC=200", "*STATIC", "1.0, 1.0", "*CLOAD"]
    f = np.asarray(loads, float).reshape(-1, 3)
    L += [f"{p + 1}, {c + 1}, {_F.format(f[p, c])}" for p, c in zip(*np.nonzero(f))]
    L += out
    Path(path).write_text("\n".join(L) + "\n")


def run_ccx(folder: Path) -> float:
    env = dict(os.environ, OMP_NUM_THREADS="2", CCX_NPROC_STIFFNESS="2", CCX_NPROC_EQUATION_SOLVER="2",
               CCX_NPROC_RESULTS="2")
    t0 = time.perf_counter()
    run = subprocess.run(["ccx", "-i", "femur"], cwd=folder, env=env, capture_output=True, text=True, check=False,
                         timeout=3600)
    wall = time.perf_counter() - t0
    if run.returncode != 0 or "*ERROR" in run.stdout:
        raise RuntimeError(run.stdout[-3000:] + run.stderr[-2000:])
    (folder / "ccx.log").write_text(run.stdout)
    return wall


def _attempts(sta: Path) -> tuple[int, int]:
    """(increment attempts, Newton iterations) of a CalculiX run, from its .sta file."""
    att = its = 0
    for line in sta.read_text().splitlines():
        f = line.split()
        if len(f) == 7 and f[0].isdigit() and f[1].isdigit():
            att += 1
            its += int(f[3])
    return att, its


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default="coarse", choices=("coarse", "default"))
    ap.add_argument("--around", type=int, help="interface elements around the canal (with --along: "
                    "bench/global_3d.py's 16 × 24 gives 54 702 unknowns)")
    ap.add_argument("--along", type=int, help="elements along the embedded stem")
    ap.add_argument("--runs", type=int, default=3, help="alternating runs of each")
    ap.add_argument("--penalty", type=float, default=PENALTY, help="pressure-overclosure slope (MPa/mm)")
    ap.add_argument("--stick-slope", type=float, default=STICK_SLOPE, help="friction stick slope (MPa/mm)")
    ap.add_argument("--keep", type=Path, help="write the deck and CalculiX's output here")
    a = ap.parse_args(argv)
    if shutil.which("ccx") is None:
        sys.exit("ccx not on PATH: apt-get install calculix-ccx")
    model = Global3DModel()
    counts = {k: v for k, v in (("around", a.around), ("along", a.along)) if v is not None}
    g = model.build(a.mesh, M["titanium"], counts)
    loads = np.asarray(model.loads(g, moment_Nmm=MOMENT, axial_N=0.0), float)
    m = len(g.interface)
    print(f"3-D femur, mesh {a.mesh}: {g.mesh.n_elements} tet10, {g.mesh.n_dofs} unknowns, {m} pairs")
    folder = a.keep or Path(tempfile.mkdtemp())
    folder.mkdir(parents=True, exist_ok=True)
    write_deck(folder / "femur.inp", g, loads, a.penalty, a.stick_slope)
    t_ccx, t_hip = [], []
    for k in range(a.runs):
        tc = run_ccx(folder)
        t0 = time.perf_counter()
        r = two_state_analysis_3d(g, MU, DELTA, loads)
        th = time.perf_counter() - t0
        t_ccx.append(tc)
        t_hip.append(th)
        print(f"run {k + 1}: ccx {tc:.1f} s   hipstab two-state analysis {th:.1f} s ({r.reason})", flush=True)
    mc, mh = statistics.median(t_ccx), statistics.median(t_hip)
    paired = statistics.median(c / h for c, h in zip(t_ccx, t_hip))
    print(f"\nmedian of {a.runs}: ccx {mc:.1f} s | hipstab {mh:.1f} s | ratio ccx/hipstab {mc / mh:.2f} "
          f"(median of the per-run ratios {paired:.2f})")
    att, its = _attempts(folder / "femur.sta")
    print(f"CalculiX: {att} increment attempts, {its} Newton iterations in all (femur.sta; "
          f"output in {folder})")
    frd = _deck_helpers().read_frd_steps(folder / "femur.frd")
    print(f"\n{'':52s} {'hipstab':>12s} {'CalculiX':>12s} {'rel. diff':>10s}")
    for name, h, c, rel in compare(g, r, frd):
        print(f"{name:52s} {h:12.5g} {c:12.5g} {rel:+10.2%}")


def compare(g, r, frd) -> list[tuple[str, float, float, float]]:
    """(quantity, hipstab, CalculiX, relative difference) of the two solutions, from the
    nodal displacements (CalculiX's nodal CPRESS of quadratic faces is not a pressure to
    compare: it swings between corner and mid-edge nodes, up to 7 357 MPa on the coarse mesh):
    the bone's and the stem's normal displacement at the interface in the rest state (the
    interference's split, set by the pressure), the largest displacement of the stem top
    and of the bone interface at peak, and the micromotion rest → peak (mean and largest
    tangential relative displacement, over the interface and at its ends and middle by s;
    CalculiX's includes the elastic slip of its stick slope)."""
    P = g.interface.pairs
    disp = frd["DISP"]
    uc = [np.array([disp[k][i + 1][:3] for i in range(g.mesh.n_points)]) for k in (0, -1)]
    uh = [r.rest.contact.u.reshape(-1, 3), r.peak.contact.u.reshape(-1, 3)]

    def un(u, pts):
        return float(np.einsum("ij,ij->i", u[pts], P.normal).mean())

    def motion(u):
        d = (u[1][P.bone] - u[1][P.stem]) - (u[0][P.bone] - u[0][P.stem])
        return np.linalg.norm(d - np.einsum("ij,ij->i", d, P.normal)[:, None] * P.normal, axis=1)

    top = g.load_sets["stem_top"]
    rows = [("rest: bone interface u·n, mean (mm)", un(uh[0], P.bone), un(uc[0], P.bone)),
            ("rest: stem interface u·n, mean (mm)", un(uh[0], P.stem), un(uc[0], P.stem)),
            ("peak: stem top, largest |u| (mm)", np.linalg.norm(uh[1][top], axis=1).max(),
             np.linalg.norm(uc[1][top], axis=1).max()),
            ("peak: bone interface, largest |u| (mm)", np.linalg.norm(uh[1][P.bone], axis=1).max(),
             np.linalg.norm(uc[1][P.bone], axis=1).max()),
            ("micromotion rest → peak, mean (mm)", motion(uh).mean(), motion(uc).mean()),
            ("micromotion rest → peak, largest (mm)", motion(uh).max(), motion(uc).max())]
    s = g.interface.s
    for name, k in (("distal end, s > 0.9", s > 0.9), ("proximal end, s < 0.1", s < 0.1),
                    ("middle, 0.3 ≤ s ≤ 0.7", (s >= 0.3) & (s <= 0.7))):
        rows.append((f"micromotion, largest at the {name} (mm)", motion(uh)[k].max(), motion(uc)[k].max()))
    return [(n, float(h), float(c), float((h - c) / c)) for n, h, c in rows]

if __name__ == "__main__":
    main()
