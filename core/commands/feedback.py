"""``hipstab run``, ``hipstab resume`` and ``hipstab report``."""

from __future__ import annotations

import json
from pathlib import Path


def _print_summary(summary: dict) -> None:
    m = summary.get("metrics", {})
    print(f"status: {summary['status']} ({summary['reason']}) after {summary['iterations']} iterations")
    if m:
        print(json.dumps(m, indent=2))


def _cmd_run(args) -> int:
    from hipstab.core.case import load_case
    from hipstab.core.feedback import run

    case = load_case(args.case)
    summary = run(case, args.out, local=args.local, build=not args.no_build, quiet=args.quiet,
                  file=str(args.case))
    _print_summary(summary)
    return 0


def _cmd_resume(args) -> int:
    from hipstab.core.feedback import resume

    _print_summary(resume(args.dir, quiet=args.quiet))
    return 0


def _cmd_report(args) -> int:
    from hipstab.core.feedback.report import report

    _print_summary(report(args.dir))
    return 0


def register(sub) -> None:
    p = sub.add_parser("run", help="run the local-global feedback loop of a case",
                       description="Iterate global analysis → local ingrowth → friction and "
                       "outline until equilibrium, failure, distortion or max_iterations. "
                       "Writes history.zarr, summary.json, outline/smax/ingrowth/history.png "
                       "and a vtu/ series (ParaView) into DIR.")
    p.add_argument("case", type=Path, metavar="CASE.toml")
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.add_argument("--local", choices=("database", "direct"), default=None,
                   help="interface increments from databases (default: the case's run.local) "
                   "or by running the local simulation per site")
    p.add_argument("--no-build", action="store_true",
                   help="fail instead of building a missing database")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("resume", help="continue a killed run from its last whole iteration")
    p.add_argument("dir", type=Path, metavar="DIR")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_resume)

    p = sub.add_parser("report", help="re-draw the plots and summary.json of a run from its history")
    p.add_argument("dir", type=Path, metavar="DIR")
    p.set_defaults(func=_cmd_report)
