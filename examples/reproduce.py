"""Regenerate docs/reproduction.md: the dissertation's local results, result by result.

    python examples/reproduce.py [--quick] [--jobs N] [--out docs/reproduction.md]
                                 [--from-json FILE] [--global] [--loop RUNS]

Runs every local simulation the report quotes (slot Table 1 and Figs. 9–11 at three sampling
depths d_s, the mesh refinement, the traction-free wall; screw Fig. 13, Fig. 14, fixed vs
free flank; Table 5 dimensions), writes the numbers to ``<out dir>/reproduction/results.json``
and the figures next to it, then renders the Markdown from those numbers only: every value in
the document comes from this run. ``--from-json`` re-renders from a saved results file
without computing; ``--quick`` uses a coarser movement limit and fewer stresses (minutes
instead of tens of minutes; its numbers are labelled as such). The §5.5 global mesh study
comes from ``<out dir>/reproduction/mesh_study.json`` (``examples/mesh_study_fig22.py``, run
when missing, seconds). Global-loop observations (§6.1–6.4, §7.2) are reported from
``<out dir>/reproduction/loop.json`` (written by ``--loop RUNS``: the 26 shipped cases and
three variants at shipped settings, equal remodeling time, with the sensitivity runs;
``examples/reproduce_loop.py``) when present; otherwise they are listed as not re-run.
``--global`` adds the older coarse-settings axisymmetric study (``reproduce_global.py``,
``global.json``), whose §6.1 verdicts the loop's shipped-settings ones replace.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

DS = (0.0025, 0.005, 0.01)          # sampling depths of the study, mm
DS_FINEST = 0.00125                 # the study's smallest d_s (Table 1 and three screw stresses)
TABLE1 = (  # X_i, wall, corner, dissertation X_m, X_b (Table 1; "free" row: the Fig. 8b wall)
    (0.01, "fixed", "none", -0.0249, 0.0247),
    (0.05, "fixed", "none", -0.0148, 0.0548),
    (0.05, "fixed", "sharp", -0.0080, 0.0571),
    (0.05, "fixed", "rounded", -0.0074, 0.0576),
    (0.10, "fixed", "none", -0.0003, 0.1000),
    (0.10, "free", "none", 0.0553, 0.0000),
    (0.10, "fixed", "sharp", -0.0071, 0.1000),
    (0.10, "fixed", "rounded", -0.0090, 0.1000),
)
FIG13 = (0.0, 5.0, 10.0, 15.0, 20.0, 23.0, 25.0, 30.0)
FIG13_QUICK = (5.0, 10.0, 20.0, 23.0, 27.5)


def _task(job):
    """One local simulation; returns a JSON-able dict (plus the shapes when asked)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from hipstab.local import LocalSettings, simulate
    from hipstab.plugins.screw.model import ScrewModel
    from hipstab.plugins.slot.model import SlotModel

    kind, sx, sy, h0, wall, ds, plan, step, keep = job
    model = ScrewModel() if kind == "screw" else SlotModel(corner=kind.split(":")[1])
    settings = LocalSettings(sampling_depth_mm=ds, plan=plan, max_step_mm=step)
    t0 = time.perf_counter()
    try:
        r = simulate(model, sx, sy, h0, wall, settings)
    except ValueError as exc:
        return dict(job=list(job[:-1]), error=str(exc))
    out = dict(job=list(job[:-1]), h_b=float(r.h_b[-1]), h_m=float(r.h_m[-1]), status=r.status,
               steps=r.steps, seconds=time.perf_counter() - t0,
               stim_min=float(r.stimulus.min()), stim_max=float(r.stimulus.max()))
    if keep:
        out["t"] = r.t.tolist()
        out["h_b_t"] = r.h_b.tolist()
        out["h_m_t"] = r.h_m.tolist()
        k = sorted({0, len(r.fronts) // 4, len(r.fronts) // 2, 3 * len(r.fronts) // 4, len(r.fronts) - 1})
        out["fronts"] = [r.fronts[i].tolist() for i in k]
        out["cavities"] = [[s.tolist() for s in r.surfaces[i]] for i in k] if r.surfaces else []
    return out


def jobs(quick: bool):
    """Every simulation of the report: (kind, σx, σy, h0, wall, d_s, plan, max_step, keep)."""
    from hipstab.local import SAMPLING_DEPTH_MM as D0

    t1_step = 0.004 if quick else 0.002
    ds_set = (0.0025, 0.005) if quick else DS
    out = []
    for xi, wall, corner, _, _ in TABLE1:
        kind = f"slot:{corner}"
        for ds in ds_set:
            out.append((kind, -20.0, -20.0, xi, wall, ds, "default", t1_step, ds == D0))
            if wall == "free":    # the roller wall, today's reading of "free"
                out.append((kind, -20.0, -20.0, xi, "roller", ds, "default", t1_step, False))
        if not quick:             # mesh refinement (the §3.2 48-element check) at the default d_s
            out.append((kind, -20.0, -20.0, xi, wall, D0, "fine", t1_step, False))
    if not quick:                 # does Table 1 settle as d_s → 0?
        for xi, wall, corner, _, _ in TABLE1:
            out.append((f"slot:{corner}", -20.0, -20.0, xi, wall, DS_FINEST, "default", t1_step, False))
        for s in (10.0, 20.0, 25.0):
            out.append(("screw", 0.0, -s, 0.02, "roller", DS_FINEST, "default", 0.005, False))
    sig = FIG13_QUICK if quick else FIG13
    for ds in ds_set:
        for s in sig:
            out.append(("screw", 0.0, -s, 0.02, "roller", ds, "default", 0.005, False))
    for ds in (D0,):
        for s in (10.0, 20.0, 25.0):
            out.append(("screw", 0.0, -s, 0.02, "roller", ds, "fine", 0.005, False))
    for h0 in (0.02, 0.48):     # Fig. 14
        out.append(("screw", -10.0, -5.0, h0, "roller", D0, "default", 0.005, True))
    # §7.1(b): HA-coated (fixed) vs smooth threads; the smooth flank is the roller of Fig. 13
    # (zero shear; a traction-free flank would leave the screw cell unsupported)
    for s in ((10.0, 20.0) if quick else (10.0, 15.0, 20.0, 25.0)):
        out.append(("screw", 0.0, -s, 0.02, "fixed", D0, "default", 0.005, False))
    return out


def _run(todo, n_jobs, journal: Path):
    """Results of ``todo`` in order; finished ones are journalled so a killed run resumes."""
    done = {}
    if journal.exists():
        for line in journal.read_text().splitlines():
            r = json.loads(line)
            done[tuple(r["job"])] = r
    missing = [j for j in todo if tuple(j[:-1]) not in done]
    with ProcessPoolExecutor(n_jobs) as pool, open(journal, "a") as fh:
        for r in pool.map(_task, missing, chunksize=1):
            done[tuple(r["job"])] = r
            fh.write(json.dumps(r) + "\n")
            fh.flush()
            n = sum(tuple(j[:-1]) in done for j in todo)
            print(f"{n}/{len(todo)} {r['job'][:6]} {r.get('status', r.get('error'))}", flush=True)
    return [done[tuple(j[:-1])] for j in todo]


TROCHANTER = {  # name: (side-plate params, abductor couple M2 in N·mm)
    "15 × 40 block, P2 at the top's middle node, M2 22.5 N·m (shipped)": ({}, 22500.0),
    "M2 = 0 (§5.3's other value)": ({}, 0.0),
    "P2 spread over the top": ({"abductor_spread": "top"}, 22500.0),
    "taper 0.5": ({"trochanter_taper": 0.5}, 22500.0),
    "8 × 20 block": ({"trochanter_width": 8.0, "trochanter_height": 20.0}, 22500.0),
    "medial component 0.653 P2 (Table 4)": ({"abductor_medial_ratio": 0.653}, 22500.0),
    "taper 0.5 + spread + medial": ({"trochanter_taper": 0.5, "abductor_spread": "top",
                                     "abductor_medial_ratio": 0.653}, 22500.0),
}


def trochanter():
    """Model B, first two-state analysis (coarse mesh, Table 8 case 1 loads, δ0 0.015 mm,
    f_eff 1): stimulus on the trochanter block's periosteal nodes (x > R) per option."""
    import numpy as np

    from hipstab.globalmodel import two_state_analysis
    from hipstab.config.materials import BUILTIN_MATERIALS
    from hipstab.science.remodeling import RemodelingLaw
    from hipstab.plugins.global_sideplate.model import SideplateModel

    law = RemodelingLaw()
    out = {}
    for name, (params, m2) in TROCHANTER.items():
        m = SideplateModel(variant="B", **params)
        g = m.build("coarse", BUILTIN_MATERIALS["titanium"])
        f = m.loads(g, moment_Nmm=180000.0, axial_N=3150.0, abductor_axial_N=2100.0, abductor_moment_Nmm=m2)
        r = two_state_analysis(g, 1.0, 0.015, f)
        surf = g.surfaces["periosteal_lateral"]
        block = g.mesh.nodes[surf.nodes][:, 0] > m.dimensions()["R"] + 1e-6
        s = np.asarray(r.stimulus["periosteal_lateral"])[block]
        out[name] = dict(nodes=int(block.sum()), resorbing=int((s < law.s0_minus).sum()),
                         depositing=int((s > law.s0_plus).sum()), median=float(np.median(s)),
                         equilibrium=bool(r.equilibrium))
    return out


def table5():
    from hipstab.plugins.global_sideplate.model import SideplateModel

    return {v: SideplateModel(variant=v).dimensions() for v in ("A", "B")}


def figures(results, outdir: Path):
    """Figs. 9–11 shapes, Fig. 13 and Fig. 14 as PNGs; returns their file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = {}
    shapes = [r for r in results if r["job"][0].startswith("slot") and "fronts" in r]
    if shapes:
        fig, axes = plt.subplots(2, 4, figsize=(12, 5.5))
        for ax, r in zip(axes.flat, shapes):
            kind, _, _, xi, wall = r["job"][:5]
            for i, f in enumerate(r["fronts"]):
                f = list(zip(*f))
                ax.plot(f[0], f[1], color=str(0.7 - 0.7 * i / max(1, len(r["fronts"]) - 1)))
            for i, cav in enumerate(r.get("cavities") or []):
                for c in cav:
                    c = list(zip(*c))
                    ax.plot(c[0], c[1], color="tab:red", alpha=0.3 + 0.7 * i / max(1, len(r["cavities"]) - 1))
            ax.plot([0.1, 0.1, 0.2], [-0.2, 0.0, 0.0], "k-", lw=2)
            ax.set_title(f"X_i {xi}, {wall}, {kind.split(':')[1]}", fontsize=8)
            ax.set_xlim(0, 0.2)
            ax.set_ylim(-0.15, 0.1)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6)
        fig.suptitle(f"Figs. 9–11: slot fronts (grey: initial → black: final; red: corner cavity), d_s {shapes[0]['job'][5] * 1000:g} µm")
        fig.tight_layout()
        fig.savefig(outdir / "fig9-11_shapes.png", dpi=110)
        plt.close(fig)
        names["shapes"] = "fig9-11_shapes.png"
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for ds, mark in zip(DS, "os^"):
        rows = sorted((-r["job"][2], r["h_m"] / 0.5, r["h_b"] / 0.5) for r in results
                      if r["job"][0] == "screw" and r["job"][3] == 0.02 and r["job"][1] == 0.0
                      and r["job"][4] == "roller" and r["job"][5] == ds and r["job"][6] == "default"
                      and "h_b" in r)
        if rows:
            s, hm, hb = zip(*rows)
            ax.plot(s, hm, mark + "-", label=f"h_m/H, d_s {ds * 1000:g} µm")
            ax.plot(s, hb, mark + "--", alpha=0.5, label=f"h_b/H, d_s {ds * 1000:g} µm")
    ax.axvspan(23, 30, color="0.9")
    ax.axvline(10, color="0.6", ls=":")
    ax.set_xlabel("compressive σ (MPa), σx = 0")
    ax.set_ylabel("final ingrowth / H")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(outdir / "fig13.png", dpi=110)
    plt.close(fig)
    names["fig13"] = "fig13.png"
    f14 = [r for r in results if r["job"][0] == "screw" and r["job"][1] == -10.0 and "t" in r]
    if f14:
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
        for ax, r in zip(axes, f14):
            ax.plot(r["t"], r["h_b_t"], label="h_b")
            ax.plot(r["t"], r["h_m_t"], label="h_m")
            ax.plot(r["t"], [(a + b) / 2 for a, b in zip(r["h_b_t"], r["h_m_t"])], ":", label="h_a")
            ax.set_xscale("symlog", linthresh=1.0)
            ax.set_title(f"h_i = {r['job'][3]} mm", fontsize=9)
            ax.set_xlabel("time")
            ax.legend(fontsize=7)
        axes[0].set_ylabel("ingrowth (mm)")
        fig.tight_layout()
        fig.savefig(outdir / "fig14.png", dpi=110)
        plt.close(fig)
        names["fig14"] = "fig14.png"
    return names


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse movement limit, fewer runs")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "reproduction.md"))
    ap.add_argument("--from-json", help="render from this results.json without computing")
    ap.add_argument("--global", dest="run_global", action="store_true",
                    help="also run the axisymmetric global sensitivity (see reproduce_global.py)")
    ap.add_argument("--loop", metavar="RUNS",
                    help="also compare the 26 shipped cases at equal remodeling time (reproduce_loop.py), "
                         "running the ones missing in RUNS")
    a = ap.parse_args(argv)
    out = Path(a.out)
    outdir = out.parent / "reproduction"
    outdir.mkdir(parents=True, exist_ok=True)
    if a.from_json:
        data = json.loads(Path(a.from_json).read_text())
    else:
        todo = jobs(a.quick)
        t0 = time.perf_counter()
        results = _run(todo, a.jobs, outdir / ("partial-quick.jsonl" if a.quick else "partial.jsonl"))
        data = dict(quick=a.quick, seconds=time.perf_counter() - t0, results=results,
                    created=time.strftime("%Y-%m-%d %H:%M"))
    if "trochanter" not in data or "table5" not in data:
        data.update(table5=table5(), trochanter=trochanter())
        (outdir / "results.json").write_text(json.dumps(data))
    if a.run_global:
        from reproduce_global import run_all

        run_all(outdir / "global.json", jobs=a.jobs)
    if a.loop:
        from reproduce_loop import main as loop_main

        loop_main(["--runs", a.loop, "--jobs", str(a.jobs), "--out", str(outdir / "loop.json")])
    mpath = outdir / "mesh_study.json"
    if not mpath.exists() or not (outdir / "fig22_23.png").exists():
        from mesh_study_fig22 import main as mesh_main

        mesh_main(["--out", str(outdir)])
    data["mesh_study"] = json.loads(mpath.read_text())
    gpath, lpath = outdir / "global.json", outdir / "loop.json"
    data["global"] = json.loads(gpath.read_text()) if gpath.exists() else None
    data["loop"] = json.loads(lpath.read_text()) if lpath.exists() else None
    data["figures"] = figures(data["results"], outdir)
    from reproduce_text import render

    out.write_text(render(data, TABLE1, (DS_FINEST,) + DS if not data.get("quick") else DS[:2]))
    print(f"wrote {out} ({len(data['results'])} local runs, {data['seconds']:.0f} s)")


if __name__ == "__main__":
    main()
