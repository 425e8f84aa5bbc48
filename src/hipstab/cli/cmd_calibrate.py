"""``hipstab calibrate``: fit calendar time (months_per_T) to a DEXA cohort (docs/clinical.md)."""

from __future__ import annotations

import json
from pathlib import Path


def _cmd_calibrate(args) -> int:
    from hipstab.clinical.workflow import calibrate

    result = calibrate(args.case, args.data, args.out, zones=args.zone, run_dir=args.run,
                       level=args.level, quiet=args.quiet)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    f = result["months_per_T"]
    high = "unbounded" if f["ci_high"] is None else f"{f['ci_high']:.4g}"
    low = f"{f['ci_low']:.4g}" + (" (the search's lower bound: the run's end)" if f["ci_low_at_search_bound"] else "")
    print(f"months_per_T = {f['value']:.4g} months/T, {100 * f['level']:g} % interval [{low}, {high}] "
          f"from {result['cohort']['file']} ({f['points']} points, zones "
          f"{', '.join(map(str, result['fitted_zones']))}; chi2 {f['chi2']:.3g}, misfit scale {f['misfit_scale']:.3g})")
    print("residuals (predicted − observed, % BMD change; * = beyond DEXA precision):")
    for r in result["residuals"]:
        pred = "beyond the run" if r["predicted_pct"] is None else f"{r['predicted_pct']:+.1f}"
        res = "" if r["residual_pct"] is None else f"{r['residual_pct']:+.1f}" + ("" if r["within_dexa_precision"] else " *")
        print(f"  zone {r['zone']} at {r['months']:g} months: observed {r['observed_pct']:+.1f}, "
              f"predicted {pred}, residual {res}" + ("" if r["fitted"] else "  (not fitted)"))
    print(f"wrote {args.out / 'calibration.json'} and {args.out / 'case.toml'} (run: {result['run']})")
    return 0


def register(sub) -> None:
    p = sub.add_parser("calibrate", help="fit [remodeling] months_per_T to a DEXA cohort's per-zone "
                       "bone change",
                       description="Run CASE once (or reuse --run DIR), then fit months_per_T, the "
                       "calendar months per remodeling time unit T, by weighted least squares of the "
                       "model's per-cent bone change per Gruen zone against COHORT.csv (columns zone, "
                       "months, pct, sd, n, source; docs/clinical.md). Re-scaling time re-samples the "
                       "one run, so no trial re-runs. Prints the value with its profile-likelihood "
                       "interval and the residual per zone; writes DIR/calibration.json and the "
                       "calibrated DIR/case.toml. Fits months_per_T only (S0± and K: not yet).")
    p.add_argument("case", type=Path, metavar="CASE.toml", help="the case file")
    p.add_argument("--data", type=Path, required=True, metavar="COHORT.csv",
                   help="the cohort (e.g. cases/clinical/*.csv)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="where calibration.json, case.toml and (without --run) the run go")
    p.add_argument("--zone", type=int, action="append", choices=range(1, 8), metavar="Z",
                   help="fit on this Gruen zone's points only (repeatable; default: all zones); "
                   "the residuals list every point")
    p.add_argument("--fit", choices=("months_per_T",), default="months_per_T",
                   help="what to fit (months_per_T; S0± and K are not fitted yet)")
    p.add_argument("--run", type=Path, metavar="RUNDIR",
                   help="reuse this finished run of CASE instead of running it into DIR/run")
    p.add_argument("--level", type=float, default=0.95, help="confidence level of the interval (0.95)")
    p.add_argument("--quiet", action="store_true", help="no live progress of the run")
    p.add_argument("--json", action="store_true", help="print calibration.json instead of text")
    p.set_defaults(func=_cmd_calibrate)
