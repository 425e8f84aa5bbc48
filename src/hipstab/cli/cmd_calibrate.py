"""``hipstab calibrate``: fit calendar time (months_per_T) to a DEXA cohort (docs/clinical.md)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def _cmd_calibrate(args) -> int:
    from hipstab.clinical.workflow import calibrate

    result = calibrate(args.case, args.data, args.out, zones=args.zone, run_dir=args.run,
                       level=args.level, quiet=args.quiet, fit=args.fit, grid=args.grid)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    f = result["months_per_T"]
    high = "unbounded (the upper bound)" if f["ci_high"] is None else f"{f['ci_high']:.4g}"
    low = f"{f['ci_low']:.4g}" + (" (the lower bound)" if f["ci_low_at_bound"] else "")
    where = {"lower": " (at the lower bound)", "upper": " (at the upper bound)"}.get(f["at_bound"], "")
    print(f"months_per_T = {f['value']:.4g} months/T{where}, {100 * f['level']:g} % interval [{low}, {high}] "
          f"from {result['cohort']['file']} ({f['points']} points, zones "
          f"{', '.join(map(str, result['fitted_zones']))}; chi2 {f['chi2']:.3g}, misfit scale {f['misfit_scale']:.3g})")
    print("identifiable" if f["identifiable"] else f"not identifiable: {f['reason']}")
    print(f"bounds [{f['bounds'][0]:.4g}, {f['bounds'][1]:.4g}] months/T: {f['bounds_basis']}")
    for key in ("rate_K", "s0_minus", "s0_plus"):
        if key in result:
            p = result[key]
            lo = f"{p['ci_low']:.4g}" + (" (grid end)" if p["ci_low_at_bound"] else "")
            hi = f"{p['ci_high']:.4g}" + (" (grid end)" if p["ci_high_at_bound"] else "")
            at = {"lower": " (at the grid's lower end)", "upper": " (at the grid's upper end)"}.get(p["at_bound"], "")
            print(f"{key} = {p['value']:.4g}{at}, {100 * p['level']:g} % interval [{lo}, {hi}] over runs at "
                  f"{', '.join(f'{v:g}' for v in p['grid'])} (chi2 {p['chi2']:.3g}); "
                  + ("identifiable" if p["identifiable"] else f"not identifiable: {p['reason']}"))
            print("profile (value: months_per_T, chi2): " + "; ".join(
                f"{r['value']:.4g}: {r['months_per_T']:.4g}, {r['chi2']:.3g}" for r in p["profile"]))
    print("residuals (predicted − observed, % BMD change; * = beyond DEXA precision):")
    for r in result["residuals"]:
        pred = "beyond the run" if r["predicted_pct"] is None else f"{r['predicted_pct']:+.1f}"
        res = "" if r["residual_pct"] is None else f"{r['residual_pct']:+.1f}" + ("" if r["within_dexa_precision"] else " *")
        print(f"  zone {r['zone']} at {r['months']:g} months: observed {r['observed_pct']:+.1f}, "
              f"predicted {pred}, residual {res}" + ("" if r["fitted"] else "  (not fitted)"))
    runs = result.get("run") or f"{len(result['grid_runs'])} in {args.out / 'grid'}"
    print(f"wrote {args.out / 'calibration.json'} and {args.out / 'case.toml'} (runs: {runs})")
    return 0


def _floats(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None
    if not values or any(not v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive numbers, got {text!r}")
    return values


def register(sub) -> None:
    p = sub.add_parser("calibrate", help="fit [remodeling] months_per_T to a DEXA cohort's per-zone "
                       "bone change",
                       description="Run CASE once (or reuse --run DIR), then fit months_per_T, the "
                       "calendar months per remodeling time unit T, by weighted least squares of the "
                       "model's per-cent bone change per Gruen zone against COHORT.csv (columns zone, "
                       "months, pct, sd, n, source; docs/clinical.md). Re-scaling time re-samples the "
                       "one run, so no trial re-runs. Prints the value with its profile-likelihood "
                       "interval and the residual per zone; writes DIR/calibration.json and the "
                       "calibrated DIR/case.toml. --fit months_per_T,K (or s0_minus, s0_plus) fits that law "
                       "parameter too: one run per --grid value into DIR/grid/, the per-zone curves "
                       "interpolated between them, and the profile of chi2 over the parameter. Says "
                       "when a bound, not the data, decides a value (not identifiable).")
    p.add_argument("case", type=Path, metavar="CASE.toml", help="the case file")
    p.add_argument("--data", type=Path, required=True, metavar="COHORT.csv",
                   help="the cohort (e.g. cases/clinical/*.csv)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="where calibration.json, case.toml and (without --run) the run go")
    p.add_argument("--zone", type=int, action="append", choices=range(1, 8), metavar="Z",
                   help="fit on this Gruen zone's points only (repeatable; default: all zones); "
                   "the residuals list every point")
    p.add_argument("--fit", default="months_per_T", metavar="months_per_T[,PARAM]",
                   help="what to fit: months_per_T (default) or months_per_T with one of K (rate_K), "
                   "s0_minus, s0_plus")
    p.add_argument("--grid", type=_floats, metavar="V1,V2,...",
                   help="the parameter's values to run (2-5 advised; default: 0.5, 1, 2 times the "
                   "case's K, or 0.8, 1, 1.25 times its S0)")
    p.add_argument("--run", type=Path, metavar="RUNDIR",
                   help="reuse this finished run of CASE instead of running it into DIR/run")
    p.add_argument("--level", type=float, default=0.95, help="confidence level of the interval (0.95)")
    p.add_argument("--quiet", action="store_true", help="no live progress of the run")
    p.add_argument("--json", action="store_true", help="print calibration.json instead of text")
    p.set_defaults(func=_cmd_calibrate)
