"""``hipstab analyze CASE.toml --out DIR``: one global analysis (rest + peak), no remodeling."""

from __future__ import annotations

from pathlib import Path


def analyze_case(case_path: Path, out: Path) -> dict:
    """Resolve the case, run the two-state analysis and write interface.csv, analysis.json,
    analysis.png and analysis.vtu into ``out``; returns the analysis.json content.

    The computation is :func:`hipstab.feedback.case_analysis.analyze_case`, which
    :func:`hipstab.analyze` also calls (loading no compiled kernel: their one-time load
    costs more than they save in one analysis). The figure is drawn and the VTU written in a
    process forked now, which imports matplotlib and meshio while this one imports the
    solver and solves (docs/contact.md, "One analysis as a whole process").
    """
    from hipstab.globalmodel.figure import preload
    from hipstab.support.forked import Forked

    with Forked(preload, "drawing analysis.png and writing analysis.vtu") as figure:
        from hipstab.config.case import load_case
        from hipstab.feedback.case_analysis import analyze_case as compute
        from hipstab.support.outdir import check_writable

        case = load_case(case_path)
        check_writable(out, "--out")  # refused before any work
        return compute(case, str(case_path)).write(out, figure_process=figure)


def headline_lines(info: dict) -> list[str]:
    """The lines ``hipstab analyze`` prints from analysis.json's content: equilibrium, peak
    pressure and where, largest micromotion, slipping length per side."""
    h = info.get("headline", {})
    lines = ["equilibrium " + ("yes" if info["equilibrium"] else f"no: {info['reason']}")]
    if h:
        at = h.get("peak_pressure_at", {})
        where = f" ({at['side']}, s = {at['s']:.2f})" if at else ""
        lines.append(f"pressure    peak {h['peak_pressure_MPa']:.3g} MPa{where}")
        lines.append(f"micromotion max {1000 * h['max_micromotion_mm']:.3g} µm")
        if "slip_length_mm" in h:
            lines.append("slipping    " + ", ".join(f"{k} {v:.3g} mm"
                                                  for k, v in h["slip_length_mm"].items()))
        else:
            lines.append("slipping    " + ", ".join(f"{k} {v} points"
                                                  for k, v in h.get("slipping_points", {}).items()))
    return lines


def _cmd_analyze(args) -> int:
    info = analyze_case(args.case, args.out)
    print(f"{args.case}: {info.get('title') or info.get('model', '')}")
    for line in headline_lines(info):
        print(line)
    print(f"wrote       interface.csv, analysis.json, analysis.png, analysis.vtu to {args.out}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("analyze", help="one global analysis (rest + peak), no remodeling",
                       description="Build the case's global model, solve the rest state "
                       "(interference only) and the peak state (interference + load) with "
                       "frictional contact, and write interface.csv (one row per interface "
                       "node), analysis.json, analysis.png and analysis.vtu (ParaView).")
    p.add_argument("case", type=Path, metavar="CASE.toml")
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.set_defaults(func=_cmd_analyze)
