"""Run the dissertation's 26 cases (cases/table6..8) and print the summary table.

    python examples/run_dissertation_cases.py --out runs/cases [--mesh coarse]
        [--max-iterations 100] [--db-step 5] [--jobs 2] [--only table7] [--at-time T]

``--mesh``, ``--max-iterations`` and ``--db-step`` override the case files (the shipped
cases use the default mesh — Tables 7 and 8 with 8 wall columns and the 8-row top band of
``[global.mesh_counts]`` — 300 iterations and the 1 MPa databases; ``--mesh`` drops the
case files' counts); the overrides are printed with the table so a reader knows what was
run.

Runs stop at different remodeling times (the movement limits set Δt, and it differs
between cases), so the first table — at each run's stop — does not compare like with
like. The second table gives the resorption metrics and Σ S_max·A of every case at one
common remodeling time: ``--at-time T``, or by default the earliest stop time of the
cases shown (read from each run's metrics series in its history).
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import attrs

ROOT = Path(__file__).resolve().parents[1]


def run_one(path: str, out: str, mesh: str | None, iters: int | None, step: float | None) -> dict:
    from hipstab.config.case import load_case
    from hipstab.feedback import run

    case = load_case(path)
    g, r = case.global_, case.run
    case = attrs.evolve(case, global_=attrs.evolve(g, mesh=mesh or g.mesh,
                                                           mesh_counts={} if mesh else g.mesh_counts),
                        run=attrs.evolve(r, max_iterations=iters or r.max_iterations,
                                         database_step_MPa=step or r.database_step_MPa))
    t0 = time.perf_counter()
    summary = run(case, out, quiet=True, file=path)
    summary["wall_s"] = time.perf_counter() - t0
    return summary


def row(name: str, s: dict) -> str:
    m = s.get("metrics", {})
    irl = m.get("interface_resorbed_length_mm", {})
    hump = m.get("periosteal_hump_mm", {})
    cap = m.get("interface_shear_capacity_N", m.get("load_capacity_N", {}))
    lam = m.get("load_capacity_factor", {})
    return (f"| {name} | {s['status']} | {s['iterations']} | {m.get('calcar_resorption_mm2', 0):.3f} | "
            f"{m.get('lateral_corner_resorption_mm2', 0):.3f} | "
            f"{irl.get('medial', 0):.1f} / {irl.get('lateral', 0):.1f} | "
            f"{hump.get('medial', 0):.4f} / {hump.get('lateral', 0):.4f} | "
            f"{cap.get('initial', 0) / 1e3:.1f} → {cap.get('last', 0) / 1e3:.1f} | "
            f"{_num(lam.get('initial'))} → {_num(lam.get('last'))} | {s['time']:.0f} | {s['wall_s']:.0f} |")


def _num(v) -> str:
    return "–" if v is None else f"{v:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "cases")
    ap.add_argument("--mesh", default=None, help="mesh level for every case, with the level's "
                    "own counts (the case files' [global.mesh_counts] dropped)")
    ap.add_argument("--max-iterations", type=int, default=None)
    ap.add_argument("--db-step", type=float, default=None)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default=None, help="table6 | table7 | table8")
    ap.add_argument("--at-time", type=float, default=None, help="common remodeling time of the "
                    "equal-time table (default: the earliest stop time)")
    args = ap.parse_args()
    paths = sorted((ROOT / "cases").glob("table*/case*.toml"),
                   key=lambda p: (p.parent.name, int(p.stem[4:])))
    if args.only:
        paths = [p for p in paths if p.parent.name == args.only]
    jobs = {}
    with ProcessPoolExecutor(args.jobs) as pool:
        for p in paths:
            out = args.out / p.parent.name / p.stem
            if (out / "summary.json").exists():
                continue
            jobs[p] = pool.submit(run_one, str(p), str(out), args.mesh, args.max_iterations, args.db_step)
        for p, fut in jobs.items():
            s = fut.result()
            (args.out / p.parent.name / p.stem / "summary_with_wall.json").write_text(json.dumps(s, indent=2))
    print(f"overrides: mesh={args.mesh} max_iterations={args.max_iterations} db_step={args.db_step}")
    print("| case | status | iterations | calcar mm² | lateral corner mm² | interface resorbed mm (med / lat) "
          "| periosteal hump mm (med / lat) | Σ S_max·A kN (initial → last) | load capacity λ* (initial → last) "
          "| t stop | run s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for p in paths:
        d = args.out / p.parent.name / p.stem
        f = d / "summary_with_wall.json"
        if f.exists():
            print(row(f"{p.parent.name}/{p.stem}", json.loads(f.read_text())))
    print_solver_statistics(args.out, paths)
    equal_time_table(args.out, paths, args.at_time)


def print_solver_statistics(out: Path, paths) -> None:
    """Contact Newton steps per state over every iteration of every case, and the time split."""
    import numpy as np

    from hipstab.feedback.history import History

    steps = {"rest": [], "peak": []}
    split = {"global": 0.0, "local": 0.0, "outputs": 0.0, "total": 0.0}
    failures = []
    for p in paths:
        d = out / p.parent.name / p.stem
        if not (d / "history.zarr").exists():
            continue
        h = History.open(d / "history.zarr")
        for state in steps:
            v = h.scalar(f"newton_{state}")
            steps[state].extend(v[np.isfinite(v)].tolist())
        s = json.loads((d / "summary.json").read_text())
        for k in split:
            split[k] += s.get("timings", {}).get(k, 0.0)
        if s["status"] == "failure" and "converge" in s.get("reason", ""):
            failures.append(f"{p.parent.name}/{p.stem}: {s['reason']}")
    for state, v in steps.items():
        if v:
            print(f"contact Newton steps, {state} state: median {np.median(v):.0f}, max {max(v):.0f} "
                  f"over {len(v)} analyses")
    if split["total"]:
        rest = split["total"] - split["global"] - split["local"] - split["outputs"]
        print(f"time split over all cases: global {split['global']:.0f} s, local {split['local']:.0f} s, "
              f"outputs (history, VTU, progress) {split['outputs']:.0f} s, other {rest:.0f} s, "
              f"total {split['total']:.0f} s (sum of per-case run times)")
    print("contact non-convergence: " + ("; ".join(failures) if failures else "none"))


def equal_time_table(out: Path, paths, at_time: float | None) -> None:
    """Print the metrics of every finished case at one common remodeling time."""
    from hipstab.feedback.outputs.summary import metrics_at

    done = [(p, out / p.parent.name / p.stem) for p in paths
            if (out / p.parent.name / p.stem / "summary_with_wall.json").exists()]
    if not done:
        return
    stops = [json.loads((d / "summary_with_wall.json").read_text())["time"] for _, d in done]
    t = at_time if at_time is not None else min(stops)
    print(f"\nat equal remodeling time t = {t:.0f}")
    print("| case | stop t | iteration at t | calcar mm² | lateral corner mm² | interface resorbed mm "
          "(med / lat) | Σ S_max·A kN |")
    print("|---|---|---|---|---|---|---|")
    for (p, d), stop in zip(done, stops):
        m = metrics_at(d, [t])[0]
        if not m.get("reached"):
            print(f"| {p.parent.name}/{p.stem} | {stop:.0f} | stopped before t | – | – | – | – |")
            continue
        print(f"| {p.parent.name}/{p.stem} | {stop:.0f} | {m['iteration']} | {m['calcar_resorption_mm2']:.3f} | "
              f"{m['lateral_corner_resorption_mm2']:.3f} | {m['interface_resorbed_medial_mm']:.1f} / "
              f"{m['interface_resorbed_lateral_mm']:.1f} | {m['interface_shear_capacity_N'] / 1e3:.1f} |")


if __name__ == "__main__":
    main()
