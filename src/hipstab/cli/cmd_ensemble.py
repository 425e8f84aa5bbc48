"""``hipstab ensemble``: one run per sampled member, on dask, and their statistics
(:mod:`hipstab.runs.ensemble`)."""

from __future__ import annotations

from pathlib import Path

from hipstab.cli.cmd_sweep import add_many_runs_arguments


def print_ensemble(result: dict, out: Path) -> None:
    """The end-of-ensemble lines: outcome shares, P(failure) at the grid's end, outputs."""
    from hipstab.runs.ensemble import summary_line

    print(summary_line(result))
    comp = result.get("compare")
    if comp:
        a, b = comp["labels"]
        c = comp["outcomes"]["counts"]
        print(f"{b}: {c['failure']} mechanical failures, {c['numerical']} numerical failures "
              f"({100 * c['numerical'] / result['n_members']:.1f} %); paired on the same samples "
              f"({a} vs {b}):")
        for name, p in comp["paired"].items():
            if "p_b_better" in p:
                lo, hi = p["p_b_better_ci"]
                print(f"  P({b} better: {name}) = {p['p_b_better']:.2f} [{lo:.2f}, {hi:.2f}]")
    print(f"wrote {out / 'ensemble.json'}, {out / 'ensemble.zarr'} and the figures in {out}")


def _cmd_ensemble(args) -> int:
    from hipstab.runs.ensemble import run_ensemble

    result = run_ensemble(args.ensemble, args.out, workers=args.workers,
                          scheduler=args.scheduler, quiet=args.quiet, build=not args.no_build)
    print_ensemble(result, args.out)
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "ensemble", help="outcome probabilities: a base case over sampled inputs",
        description="Sample the [distributions] of ENSEMBLE.toml (dotted case keys; [sample] "
        "method sobol | lhs | random | saltelli, n, seed), run every member as its own "
        "feedback run in DIR/members/<k>/ (its case.toml re-runs it alone) on dask, and write "
        "DIR/ensemble.json (P(failure by t) with 95 %% intervals, quantiles with bootstrap "
        "intervals, Sobol indices for saltelli, the paired comparison of [compare]), "
        "DIR/ensemble.zarr and figures. Every member is checked before anything runs. Run the "
        "same command again to finish a killed ensemble. Example: "
        "cases/examples/ensemble_quickstart.toml; docs/ensemble.md.")
    p.add_argument("ensemble", type=Path, metavar="ENSEMBLE.toml")
    add_many_runs_arguments(p, "member")
    p.set_defaults(func=_cmd_ensemble)
