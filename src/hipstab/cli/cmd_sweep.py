"""``hipstab sweep``: a base case plus a parameter grid, one run per case (:mod:`hipstab.runs.sweep`)."""

from __future__ import annotations

from pathlib import Path


def _cmd_sweep(args) -> int:
    from hipstab.runs.sweep import run_sweep

    summaries = run_sweep(args.sweep, args.out, workers=args.workers, scheduler=args.scheduler,
                          quiet=args.quiet, build=not args.no_build)
    for k, s in enumerate(summaries):
        print(f"case{k:03d}: {s['status']} after {s['iterations']} iterations")
    print(f"wrote {Path(args.out) / 'sweep.csv'}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "sweep", help="run a base case over a parameter grid",
        description="Run every combination of the [parameters] of SWEEP.toml (dotted case keys "
        "→ lists of values, applied to the base case) as its own feedback run in DIR/caseNNN/, "
        "in parallel on dask, and tabulate parameters, status and summary metrics in "
        "DIR/sweep.csv. Every case is checked before anything runs. Run the same command again "
        "to finish a killed sweep. Example: cases/examples/sweep_stem_material.toml.")
    p.add_argument("sweep", type=Path, metavar="SWEEP.toml")
    add_many_runs_arguments(p, "case")
    p.set_defaults(func=_cmd_sweep)


def add_many_runs_arguments(p, item: str) -> None:
    """--out, --scheduler, --workers, --no-build, --quiet of a command that runs many cases
    (``item``: what one of them is called in the help)."""
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.add_argument("--scheduler", metavar="ADDR", help="a running dask scheduler, tcp://host:port")
    p.add_argument("--workers", type=int, default=2, metavar="N",
                   help=f"local cluster workers (default 2; 0 = one {item} after the other in this "
                   "process)")
    p.add_argument("--no-build", action="store_true",
                   help="fail instead of building a missing database")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
