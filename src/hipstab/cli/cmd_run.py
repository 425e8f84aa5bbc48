"""``hipstab run``, ``hipstab resume`` and ``hipstab report``."""

from __future__ import annotations

import json
from pathlib import Path


def _print_summary(summary: dict, out, as_json: bool = False) -> None:
    """The end-of-run summary on stdout: human lines, or summary.json's content with --json."""
    from hipstab.feedback.outputs.describe import describe_summary

    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        print(describe_summary(summary, out))


def _cmd_run(args) -> int:
    from hipstab.config.case import load_case
    from hipstab.feedback import run

    case = load_case(args.case)
    summary = run(case, args.out, local=args.local, build=not args.no_build, quiet=args.quiet,
                  file=str(args.case))
    _print_summary(summary, args.out, args.json)
    return 0


def _cmd_resume(args) -> int:
    from hipstab.feedback import resume

    _print_summary(resume(args.dir, quiet=args.quiet), args.dir, args.json)
    return 0


def _cmd_report(args) -> int:
    from hipstab.runs.ensemble import is_ensemble_dir

    if is_ensemble_dir(args.dir):  # an ensemble's directory: its statistics and figures
        from hipstab.cli.cmd_ensemble import print_ensemble
        from hipstab.runs.ensemble import report_ensemble

        result = report_ensemble(args.dir)
        if args.json:
            print(json.dumps(result, indent=2))
        else:
            print_ensemble(result, args.dir)
        return 0
    from hipstab.feedback.outputs.report import report

    _print_summary(report(args.dir), args.dir, args.json)
    if args.compare:
        from hipstab.feedback.outputs.compare import compare

        paths = compare([args.dir, *args.compare], args.out)
        print("compared: " + ", ".join(str(p) for p in paths.values()))
    return 0


def _output_options(p, progress: bool = True) -> None:
    if progress:
        p.add_argument("--quiet", action="store_true",
                       help="no live progress (on a terminal a bar; otherwise a line every few "
                       "seconds on stderr)")
    p.add_argument("--json", action="store_true",
                   help="print the end-of-run summary as JSON (summary.json) instead of text")


def register(sub) -> None:
    p = sub.add_parser("run", help="run the local-global feedback loop of a case",
                       description="Iterate global analysis → local ingrowth → friction and "
                       "outline until equilibrium, failure, distortion or max_iterations. "
                       "Writes history.zarr, summary.json, outline/smax/ingrowth/history.png "
                       "and a vtu/ series (ParaView) into DIR, showing live progress on stderr "
                       "and a short summary at the end (status, metrics, outputs, databases).")
    p.add_argument("case", type=Path, metavar="CASE.toml",
                   help="the case file (every key: docs/case-file.md)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="run directory to create (one that holds a run of the same case is "
                   "resumed, of another case refused)")
    p.add_argument("--local", choices=("database", "direct"), default=None,
                   help="interface increments from databases (default: the case's run.local) "
                   "or by running the local simulation per site")
    p.add_argument("--no-build", action="store_true",
                   help="fail instead of building a missing database")
    _output_options(p)
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("resume", help="continue a killed or stopped run from its last whole "
                       "iteration (or start it, if it was stopped before its first)")
    p.add_argument("dir", type=Path, metavar="DIR")
    _output_options(p)
    p.set_defaults(func=_cmd_resume)

    p = sub.add_parser("report", help="re-draw the plots and summary.json of a run from its "
                       "history; --compare draws runs side by side",
                       description="Re-draw summary.json, outline.png, smax.png, ingrowth.png "
                       "and history.png of run DIR from its history.zarr (on an ensemble's DIR: "
                       "ensemble.json, ensemble.zarr and its figures from its members). With --compare DIR2 "
                       "[DIR3 ...] also draw compare_outline.png (outlines with one common "
                       "magnification, close-ups of calcar and lateral corner) and "
                       "compare_metrics.png (summary metrics as bars, mean ingrowth over "
                       "remodeling time) into DIR or --out.")
    p.add_argument("dir", type=Path, metavar="DIR")
    p.add_argument("--compare", type=Path, nargs="+", metavar="DIR2",
                   help="other run directories to draw beside DIR")
    p.add_argument("--out", type=Path, metavar="OUTDIR",
                   help="where the compare_*.png go (default: DIR)")
    _output_options(p, progress=False)
    p.set_defaults(func=_cmd_report)
