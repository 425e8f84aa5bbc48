"""Global sensitivity behind docs/reproduction.md's §6.1 rows (axisymmetric, Table 6).

    python examples/reproduce_global.py [--out docs/reproduction/global.json] [--jobs 2]
                                        [--max-iterations 80]

Runs Table 6 case 1 (steel, screw threads, δ0 0.01 mm, h_i 0.25 mm) and case 3 (h_i 0.48 mm)
at coarse settings (mesh coarse, 5 MPa databases, at most ``--max-iterations``) with the
shipped choices and with each option of issue 12 that §6.1 depends on: τ_cap "none", the
"resorption" and "until_resorbed" interference rules, and beads in place of screws (h_i 0.25 mm). Run directories
go to ``$HIPSTAB_RUNS`` (default /tmp/hipstab-repro-runs); the summary JSON is what
reproduce.py renders.
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import attrs

ROOT = Path(__file__).resolve().parents[1]

VARIANTS = {  # name: (case file, interface changes, segment changes)
    "case1 screw (shipped choices)": ("table6/case1.toml", {}, {}),
    "case1 screw, tau_cap none": ("table6/case1.toml", {"tau_cap_MPa": "none"}, {}),
    "case1 screw, interference resorption": ("table6/case1.toml", {"interference_rule": "resorption"}, {}),
    "case1 screw, interference until_resorbed": ("table6/case1.toml", {"interference_rule": "until_resorbed"}, {}),
    "case1 beads": ("table6/case1.toml", {}, {"model": "bead"}),
    "case3 screw (shipped choices)": ("table6/case3.toml", {}, {}),
    "case3 screw, tau_cap none": ("table6/case3.toml", {"tau_cap_MPa": "none"}, {}),
}


def run_variant(name: str, iters: int, base: str) -> dict:
    from hipstab.config.case import load_case
    from hipstab.feedback import run

    path, itf, seg = VARIANTS[name]
    case = load_case(ROOT / "cases" / path)
    segs = tuple(attrs.evolve(s, **seg) for s in case.interface.segments)
    case = attrs.evolve(case, global_=attrs.evolve(case.global_, mesh="coarse", mesh_counts={}),
                        interface=attrs.evolve(case.interface, segments=segs, **itf),
                        run=attrs.evolve(case.run, max_iterations=iters, database_step_MPa=5.0))
    out = Path(base) / name.replace(" ", "_").replace(",", "")
    if (out / "summary.json").exists():
        return json.loads((out / "summary.json").read_text())
    return run(case, out, quiet=True, file=str(path))


def verdicts(runs: dict) -> dict:
    """§6.1 / §6.4 a verdicts from the runs (failure = mechanical failure of the interface)."""
    fail = {k: v["status"] == "failure" for k, v in runs.items()}
    shipped = [k for k in runs if "shipped" in k]
    out = {}
    n_fail = sum(fail[k] for k in shipped)
    others = [k for k in runs if "shipped" not in k and "beads" not in k]
    flips = [f"{k} ({runs[k]['status']} at {runs[k]['iterations']})" for k in others if fail[k]]
    holds = [f"{k} ({runs[k]['status']} at {runs[k]['iterations']})" for k in others if not fail[k]]
    flip = ("fails with: " + "; ".join(flips) if flips else "no option of the study makes it fail") + (
        "; does not fail with: " + "; ".join(holds) if holds else "")
    ok = n_fail == len(shipped)
    out["§6.1"] = dict(number=f"shipped choices: {n_fail} of {len(shipped)} screw cases fail ("
                       + ", ".join(f"{k.split()[0]} {runs[k]['status']} at {runs[k]['iterations']}"
                                   for k in shipped) + ")",
                       verdict="agrees" if ok else "disagrees", flip="" if ok else flip)
    out["§6.4 a"] = dict(out["§6.1"])
    bead = next((k for k in runs if "beads" in k), None)
    if bead and "case1 screw (shipped choices)" in runs:
        s1 = runs["case1 screw (shipped choices)"]
        bf, sf = fail[bead], fail["case1 screw (shipped choices)"]
        easier = bf and (not sf or runs[bead]["iterations"] < s1["iterations"])
        out["§6.1 beads"] = dict(number=f"beads {runs[bead]['status']} at {runs[bead]['iterations']}, screws "
                                 f"{s1['status']} at {s1['iterations']}; load capacity beads "
                                 f"{runs[bead]['capacity_kN'][0]} → {runs[bead]['capacity_kN'][1]} kN, screws "
                                 f"{s1['capacity_kN'][0]} → {s1['capacity_kN'][1]} kN",
                                 verdict="agrees" if easier else "disagrees",
                                 flip="" if easier else "no option of the study; beads lose capacity faster")
    return out


def run_all(path: Path, jobs: int = 2, iters: int = 80) -> dict:
    base = os.environ.get("HIPSTAB_RUNS", "/tmp/hipstab-repro-runs")
    with ProcessPoolExecutor(jobs) as pool:
        futs = {n: pool.submit(run_variant, n, iters, base) for n in VARIANTS}
        runs = {}
        for n, f in futs.items():
            s = f.result()
            cap = s.get("metrics", {}).get("load_capacity_N", {})
            runs[n] = {k: s.get(k) for k in ("status", "iterations", "reason")}
            runs[n]["capacity_kN"] = [round(cap.get("initial", 0.0) / 1e3, 1), round(cap.get("last", 0.0) / 1e3, 1)]
    v = verdicts(runs)
    data = dict(note=f"Axisymmetric Table 6 cases at coarse settings (mesh coarse, 5 MPa databases, at most "
                     f"{iters} iterations): not the converged outcomes, which docs/convergence.md studies.",
                runs=runs, verdicts=v)
    Path(path).write_text(json.dumps(data, indent=1))
    return data


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "reproduction" / "global.json"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--max-iterations", type=int, default=80)
    ap.add_argument("--only", nargs="*", help="run only these variants (names as in VARIANTS)")
    a = ap.parse_args()
    if a.only:
        for k in list(VARIANTS):
            if k not in a.only:
                del VARIANTS[k]
    print(json.dumps(run_all(Path(a.out), a.jobs, a.max_iterations), indent=1))


if __name__ == "__main__":
    main()
