"""Convergence study of loop outcomes: mesh × database step (+ halved movement limits).

    python examples/convergence.py --out runs/convergence [--cases t6c1,t7c1,t7c6,t8c1]
        [--meshes coarse,default,fine] [--steps 5,2,1] [--halved default:1[,coarse:5]]
        [--max-iterations 300] [--max-time T] [--jobs 2] [--doc docs/convergence.md]
        [--set interface.end_zone_mm=5] [--capacity]

Every (case, mesh, step) combination, plus the case at ``--halved MESH:STEP`` with both
movement limits halved, runs into ``OUT/<case>/<mesh>-<step>MPa[-half]`` (a finished run
is read back, not recomputed). The table gives, per run: stop reason and iteration, the
remodeling time of the stop, calcar and lateral-corner resorption, interface resorption
(the ingrowth lost, medial / lateral, mm²), the load capacity λ* (first → last iteration), and the same
resorption metrics at the case's *common time* — the earliest stop time over its runs —
so rows compare at equal remodeling time. ``--doc`` writes the tables as Markdown into a
marked section of that file (``--label`` names the section, e.g. before / after a fix).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {"t6c1": "cases/table6/case1.toml", "t7c1": "cases/table7/case1.toml",
         "t7c6": "cases/table7/case6.toml", "t8c1": "cases/table8/case1.toml"}


def _evolve_path(obj, dotted: str, value):
    import attrs

    head, _, rest = dotted.partition(".")
    name = {"global": "global_"}.get(head, head)
    if not rest:
        return attrs.evolve(obj, **{name: value})
    return attrs.evolve(obj, **{name: _evolve_path(getattr(obj, name), rest, value)})


def mesh_spec(spec: str) -> tuple[str, dict[str, int]]:
    """``LEVEL[+NAME=COUNT...]`` → (level, mesh counts), e.g. ``default+wall=8+band=8``: the
    level's element counts with the named ones replaced. They replace the case file's
    ``[global.mesh_counts]``: ``default`` is the dissertation's default mesh."""
    level, *counts = spec.split("+")
    return level, {k: int(v) for k, v in (c.split("=", 1) for c in counts)}


def run_one(path: str, out: str, mesh: str, step: float, half: bool, iters: int,
            max_time: float | None, sets: tuple[tuple[str, float], ...]) -> dict:
    import attrs

    from hipstab.config.case import load_case
    from hipstab.feedback import run

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    case = load_case(str(ROOT / path))
    r, rm = case.run, case.remodeling
    level, counts = mesh_spec(mesh)
    case = attrs.evolve(
        case, global_=attrs.evolve(case.global_, mesh=level, mesh_counts=counts),
        run=attrs.evolve(r, max_iterations=iters, database_step_MPa=step, capacity_every=-1,
                         max_time=max_time if max_time else r.max_time),
        remodeling=attrs.evolve(rm, max_step_interface_mm=rm.max_step_interface_mm * (0.5 if half else 1),
                                max_step_free_mm=rm.max_step_free_mm * (0.5 if half else 1)))
    for key, value in sets:
        case = _evolve_path(case, key, value)
    t0 = time.perf_counter()
    summary = run(case, out, quiet=True, file=path)
    summary["wall_s"] = time.perf_counter() - t0
    (Path(out) / "summary_with_wall.json").write_text(json.dumps(summary, indent=2))
    return summary


def start_capacity(path: str, mesh: str, out: str) -> dict:
    """λ* of the case's first-iteration configuration on ``mesh`` (independent of the
    database step and the movement limits), cached in ``out``."""
    from hipstab.config.case import load_case
    from hipstab.feedback.sites import build_sites
    from hipstab.globalmodel.capacity import load_capacity_factor
    from hipstab.config.resolve import resolve

    f = Path(out) / "capacity_start.json"
    if f.exists():
        return json.loads(f.read_text())
    case = load_case(str(ROOT / path))
    r = resolve(case, path)
    level, counts = mesh_spec(mesh)
    geo = r.global_model.build(level, r.implant, mesh_counts=counts or None)
    sites = build_sites(r, geo.interface.side, geo.interface.s)
    t0 = time.perf_counter()
    cap = load_capacity_factor(geo, sites.initial_f_eff(case.interface.initial_f_eff), sites.interference,
                               r.global_model.loads(geo, **r.loads), max_slip=case.interface.max_slip_mm)
    cap["wall_s"] = time.perf_counter() - t0
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps(cap))
    return cap


def _row(label: str, s: dict, at: dict, d: Path) -> str:
    m = s["metrics"]
    irl = m.get("interface_resorption_area_mm2", {})
    lam = m.get("load_capacity_factor", {})
    if lam.get("initial") is None and (d / "capacity.json").exists():  # convergence_checks capacity
        lam = json.loads((d / "capacity.json").read_text())
    f = lambda v: "–" if v is None else f"{v:.2f}"  # noqa: E731
    eq = (f"{at.get('calcar_resorption_mm2', float('nan')):.2f} | "
          f"{at.get('lateral_corner_resorption_mm2', float('nan')):.2f} | "
          f"{at.get('interface_resorption_area_medial_mm2', float('nan')):.2f} / "
          f"{at.get('interface_resorption_area_lateral_mm2', float('nan')):.2f}") if at.get("reached") else "– | – | –"
    return (f"| {label} | {s['status']} @ {s['iterations']} | {s['time']:.0f} | "
            f"{m.get('calcar_resorption_mm2', 0):.2f} | {m.get('lateral_corner_resorption_mm2', 0):.2f} | "
            f"{irl.get('medial', 0):.2f} / {irl.get('lateral', 0):.2f} | {f(lam.get('initial'))} → "
            f"{f(lam.get('last'))} | {eq} | {s.get('clamped_lookups', 0)} | {s.get('wall_s', 0):.0f} |")


def _at_times(runs, times) -> list[str]:
    """Calcar / lateral-corner resorption and interface resorption (the ingrowth lost,
    medial + lateral; mm²) of every run at each of ``times``, and λ* where a run computed it
    at or before that time (its last value then)."""
    from hipstab.feedback.outputs.summary import metrics_at

    head = " | ".join(f"t {t:g}" for t in times)
    lines = ["", "Calcar / lateral corner / interface resorption mm² (λ*) at equal remodeling time "
             "(– : the run stopped before):", "", f"| mesh / step | {head} |", "|---|" + "---|" * len(times)]
    for label, d, s in runs:
        lam = s["metrics"].get("load_capacity_factor", {}).get("by_iteration", {})
        cells = []
        for t, a in zip(times, metrics_at(d, times)):
            if not a.get("reached"):
                cells.append("–")
                continue
            itf = a.get("interface_resorption_area_medial_mm2", float("nan")) + a.get(
                "interface_resorption_area_lateral_mm2", float("nan"))
            known = [v["factor"] for v in lam.values() if v["time"] <= t]
            cells.append(f"{a['calcar_resorption_mm2']:.3f} / {a['lateral_corner_resorption_mm2']:.3f} / "
                         f"{itf:.2f}" + (f" ({known[-1]:.1f})" if known else ""))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def table(out: Path, plan: list[tuple[str, str, float, bool]], times=()) -> str:
    from hipstab.feedback.outputs.summary import metrics_at

    lines = []
    by_case: dict[str, list] = {}
    for key, mesh, step, half in plan:
        d = out / key / f"{mesh}-{step:g}MPa{'-half' if half else ''}"
        f = d / "summary_with_wall.json"
        if f.exists():
            by_case.setdefault(key, []).append((f"{mesh} / {step:g} MPa{' / limits ½' if half else ''}", d,
                                                json.loads(f.read_text())))
    for key, runs in by_case.items():
        t_common = min(s["time"] for _, _, s in runs)
        caps = {m: json.loads((out / key / m / "capacity_start.json").read_text())["factor"]
                for m in dict.fromkeys(p[1] for p in plan) if (out / key / m / "capacity_start.json").exists()}
        lines += [f"### {key}: {CASES[key]} (common time {t_common:.0f})", "",
                  "| mesh / step | stop @ iteration | t stop | calcar mm² | lateral corner mm² | "
                  "interface resorption mm² (med / lat) | λ* first → last | calcar mm² @ common t | "
                  "corner mm² @ common t | interface resorption mm² @ common t | clamped lookups | run s |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for label, d, s in runs:
            lines.append(_row(label, s, metrics_at(d, [t_common])[0], d))
        if caps:
            lines.append("")
            lines.append("λ* of the first configuration: " + ", ".join(f"{m} {v:.2f}" for m, v in caps.items()))
        if times:
            lines += _at_times(runs, times)
        lines.append("")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "convergence")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--meshes", default="coarse,default,fine", help="mesh levels, each "
                    "LEVEL[+NAME=COUNT...] to set element counts, e.g. default+wall=8+band=8 "
                    "(the case files' own mesh_counts are not used)")
    ap.add_argument("--steps", default="5,2,1")
    ap.add_argument("--halved", default="default:1", help="MESH:STEP[,MESH:STEP] runs with halved limits ('' = none)")
    ap.add_argument("--max-iterations", type=int, default=300)
    ap.add_argument("--max-time", type=float, default=None)
    ap.add_argument("--set", action="append", default=[], help="dotted case key=value (a number, true, false or a word), e.g. "
                    "interface.end_zone_mm=5 (applied to every run)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--doc", type=Path, default=None, help="Markdown file to write the tables "
                    "into (between <!-- tables:LABEL --> markers, e.g. docs/convergence.md)")
    ap.add_argument("--label", default="study", help="marker label of the tables in --doc")
    ap.add_argument("--at-times", default="", help="T1,T2,...: also tabulate calcar and lateral "
                    "corner at these remodeling times")
    ap.add_argument("--table-only", action="store_true", help="run nothing: tabulate the "
                    "finished runs of the plan")
    ap.add_argument("--capacity", action="store_true", help="also λ* of each case's first "
                    "configuration per mesh (after the runs; Model A cases take minutes)")
    args = ap.parse_args()
    sets = tuple((k, _value(v)) for k, v in (s.split("=", 1) for s in args.set))
    plan = [(c, m, float(st), False) for c in args.cases.split(",")
            for m in args.meshes.split(",") for st in args.steps.split(",")]
    for item in filter(None, args.halved.split(",")):
        m, st = item.split(":")
        plan += [(c, m, float(st), True) for c in args.cases.split(",")]
    futures = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for key, mesh, step, half in plan:
            d = args.out / key / f"{mesh}-{step:g}MPa{'-half' if half else ''}"
            if (d / "summary_with_wall.json").exists() or args.table_only:
                continue
            futures.append(pool.submit(run_one, CASES[key], str(d), mesh, step, half,
                                       args.max_iterations, args.max_time, sets))
        if args.capacity and not args.table_only:
            for key in args.cases.split(","):
                for mesh in args.meshes.split(","):
                    futures.append(pool.submit(start_capacity, CASES[key], mesh,
                                               str(args.out / key / mesh)))
        for fut in futures:
            fut.result()
    text = (f"Runs in `{args.out.name}/`: max_iterations {args.max_iterations}, max_time "
            f"{args.max_time}, case overrides {dict(sets) or 'none'}.\n\n"
            + table(args.out, plan, [float(t) for t in filter(None, args.at_times.split(","))]))
    print(text)
    if args.doc:
        write_doc(args.doc, text, args.label)


def _value(text: str):
    """A ``--set`` value: true / false, a number, or a string."""
    if text in ("true", "false"):
        return text == "true"
    try:
        return float(text)
    except ValueError:
        return text


def write_doc(doc: Path, text: str, label: str) -> None:
    """Put ``text`` between ``<!-- tables:LABEL -->`` and ``<!-- /tables:LABEL -->`` of
    ``doc`` (appended with the markers when missing; a new file otherwise)."""
    start, end = f"<!-- tables:{label} -->", f"<!-- /tables:{label} -->"
    block = f"{start}\n{text}\n{end}"
    old = doc.read_text() if doc.exists() else ""
    if start in old and end in old:
        head, rest = old.split(start, 1)
        new = head + block + rest.split(end, 1)[1]
    else:
        new = (old.rstrip() + "\n\n" if old else "") + block + "\n"
    doc.write_text(new)


if __name__ == "__main__":
    main()
