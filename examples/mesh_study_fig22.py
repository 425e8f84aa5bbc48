"""The dissertation's global mesh study (§5.5, Figs. 22–23): interface stresses of model A with
the stem bonded to the bone, on its coarse and finer meshes, and on hipstab's.

    python examples/mesh_study_fig22.py [--out docs/reproduction]

The dissertation connects "all nodes of the bone mesh and the implant mesh on the
bone–implant interface ... directly" (no contact), loads the stem top with 750 N axially and
80 N·m (two 4000 N forces at its corners), and compares σ along the medial and lateral
endosteal surfaces on a coarse (32 bone / 32 implant / 96 side-plate elements) and a finer
mesh (64 / 128 / 192): the same distributions except at the bone top and the stem tip, the
maximum stresses within 4 MPa. Here the bond is exact (each stem interface DOF is the bone
node's DOF), the stresses are the recovered nodal bone stresses at the interface rotated to
the interface frame (σ_tt along the stem axis, σ_nn normal, τ_nt), and the meshes are the
side-plate levels coarse, fine (the study's two), default (the dissertation's Fig. 24 mesh)
and the shipped bone-top mesh (8 wall columns, 8-row band). Writes ``fig22_23.png`` and
``mesh_study.json`` into ``--out`` and prints the comparison table.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from hipstab.engines.fem.assembly import stiffness
from hipstab.engines.fem.recovery import nodal_fields
from hipstab.engines.fem.solve import solve_linear
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_sideplate.model import SideplateModel

ROOT = Path(__file__).resolve().parents[1]
MESHES = {"coarse": ("coarse", {}), "fine": ("fine", {}), "default (Fig. 24)": ("default", {}),
          "shipped (8 × 8 top)": ("default", {"wall": 8, "band": 8})}
END_MM = 5.0
"""Interface length at each end left out of the away-from-the-ends comparison (mm)."""


def bonded(level: str, counts: dict) -> dict:
    """Model A with the stem bonded at the interface: stresses along each side (MPa) vs y."""
    model = SideplateModel(variant="A")
    g = model.build(level, M["titanium"], counts or None)
    E, nu = g.element_materials()
    K = stiffness(g.mesh, E, nu, False)
    f = model.loads(g, moment_Nmm=80000.0, axial_N=750.0).ravel()
    n = K.shape[0]
    pr = g.interface.pairs
    # P maps the reduced DOFs to all DOFs: a stem interface DOF is its bone node's DOF
    target = np.arange(n)
    for d in range(2):
        target[2 * pr.stem + d] = 2 * pr.bone + d
    keep = np.unique(target)
    col = np.searchsorted(keep, target)
    P = sp.csr_matrix((np.ones(n), (np.arange(n), col)), shape=(n, len(keep)))
    fixed = np.searchsorted(keep, np.intersect1d(g.fixed_dofs, keep))
    u = P @ solve_linear(P.T @ K @ P, P.T @ f, fixed)
    s = nodal_fields(g.mesh, u, E, nu, False, g.mesh.region_mask("bone")).stress[pr.bone]
    t, nn = pr.tangent, pr.normal
    sxx, syy, sxy = s[:, 0], s[:, 1], s[:, 2]
    out = {}
    for side in ("medial", "lateral"):
        k = np.flatnonzero(g.interface.side == side)
        k = k[np.argsort(g.mesh.nodes[pr.bone[k], 1])]
        tt, nv = t[k], nn[k]
        out[side] = {
            "y": g.mesh.nodes[pr.bone[k], 1].tolist(),
            "sigma_tt": (sxx[k] * tt[:, 0] ** 2 + syy[k] * tt[:, 1] ** 2 + 2 * sxy[k] * tt[:, 0] * tt[:, 1]).tolist(),
            "sigma_nn": (sxx[k] * nv[:, 0] ** 2 + syy[k] * nv[:, 1] ** 2 + 2 * sxy[k] * nv[:, 0] * nv[:, 1]).tolist(),
            "tau_nt": (sxx[k] * tt[:, 0] * nv[:, 0] + syy[k] * tt[:, 1] * nv[:, 1]
                       + sxy[k] * (tt[:, 0] * nv[:, 1] + tt[:, 1] * nv[:, 0])).tolist()}
    out["nodes"] = int(g.mesh.n_nodes)
    out["elements"] = dict(g.info["elements"])
    return out


def compare(a: dict, b: dict, lo: float, hi: float) -> dict:
    """Largest |a − b| (MPa) per side and component, b interpolated at a's y: away from the
    ends (lo + END_MM ≤ y ≤ hi − END_MM) and over the whole interface."""
    res = {}
    for side in ("medial", "lateral"):
        ya = np.asarray(a[side]["y"])
        inner = (ya >= lo + END_MM) & (ya <= hi - END_MM)
        for c in ("sigma_tt", "sigma_nn", "tau_nt"):
            d = np.abs(np.asarray(a[side][c]) - np.interp(ya, b[side]["y"], b[side][c]))
            res[f"{side} {c}"] = (float(d[inner].max()), float(d.max()))
    return res


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "reproduction")
    args = ap.parse_args(argv)
    res = {name: bonded(level, counts) for name, (level, counts) in MESHES.items()}
    m = SideplateModel(variant="A")
    lo, hi = m.bone_length - m.embedded_length, m.bone_length
    ref = "shipped (8 × 8 top)"
    print("largest |Δσ| (MPa) against the coarse mesh, away from the ends (≥ 5 mm) / everywhere:")
    print("| mesh | nodes | " + " | ".join(compare(res["fine"], res["coarse"], lo, hi)) + " |")
    for name in MESHES:
        if name == "coarse":
            continue
        cmp = compare(res[name], res["coarse"], lo, hi)
        print(f"| {name} | {res[name]['nodes']} | " + " | ".join(f"{x:.2f} / {y:.2f}" for x, y in cmp.values()) + " |")
    cmp = compare(res["default (Fig. 24)"], res[ref], lo, hi)
    print(f"| default vs {ref} | | " + " | ".join(f"{x:.2f} / {y:.2f}" for x, y in cmp.values()) + " |")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "mesh_study.json").write_text(json.dumps(res))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5), sharey=True)
    styles = dict(zip(MESHES, ("o-", "s--", "-", ":")))
    for ax, side in zip(axes, ("medial", "lateral")):
        for name in MESHES:
            r = res[name][side]
            for c, color in (("sigma_tt", "C0"), ("sigma_nn", "C1"), ("tau_nt", "C2")):
                ax.plot(r[c], r["y"], styles[name], color=color, ms=3, lw=1,
                        label=f"{c} {name}" if side == "medial" else None)
        ax.set_title(f"{side} interface (Fig. {22 if side == 'medial' else 23})")
        ax.set_xlabel("stress in the bone at the interface (MPa)")
        ax.axvline(0, color="0.7", lw=0.5)
    axes[0].set_ylabel("y (mm); bone top at 160, stem tip at 60")
    fig.legend(loc="lower center", ncol=4, fontsize=7)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    fig.savefig(args.out / "fig22_23.png", dpi=110)
    print(f"wrote {args.out / 'fig22_23.png'}")


if __name__ == "__main__":
    main()
