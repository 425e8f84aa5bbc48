"""docs/clinical.md: hipstab's per-zone bone change next to published DEXA cohorts.

    python examples/clinical.py [--runs runs/clinical] [--jobs 2] [--iterations 120]
                                [--calibrate-on cls_acta2010] [--zone 7] [--out docs/clinical.md]

Runs (or reuses, when ``RUNS/<name>/summary.json`` exists) the Table 8 cases of :data:`CASES` —
model B, fully (100 %) and proximally (38 %) coated stems with screw threads or beads — at the
settings of :func:`settings` (coarse mesh, 5 MPa databases, ``--iterations``), calibrates
months_per_T on one cohort with the fully coated case (:mod:`hipstab.clinical.calibrate`, the
fit of ``hipstab calibrate``), predicts every case's per-cent change per Gruen zone at
:data:`MONTHS` and writes the comparison with every shipped cohort (``cases/clinical/*.csv``)
at DEXA precision; runs the ensemble :data:`ENSEMBLE` (reused when ``RUNS/ensemble`` holds it)
and sets its members' 5-95 % and 25-75 % bands next to each cohort's points
(:mod:`hipstab.clinical.bands`). Writes ``--out`` (figures in ``docs/clinical/``) and the
numbers into ``docs/clinical/clinical.json``. Every number of docs/clinical.md comes from these
runs, so the page is regenerated, never edited, when the model changes.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import attrs
import numpy as np

from hipstab.clinical.bands import bands
from hipstab.clinical.calibrate import fit_months_per_T, predict, residuals
from hipstab.clinical.cohort import DEXA_PRECISION_PCT, read_cohort
from hipstab.clinical.workflow import model_series
from hipstab.config.case import load_case

ROOT = Path(__file__).resolve().parents[1]
CASES = {"t8c1": ("cases/table8/case1.toml", "fully coated (Table 8 case 1: screw threads, 100 %)"),
         "t8c2": ("cases/table8/case2.toml", "fully coated, no abductor moment (Table 8 case 2: screw threads, 100 %, M2 = 0)"),
         "t8c3": ("cases/table8/case3.toml", "proximally coated (Table 8 case 3: screw threads, 38 %)"),
         "t8c4": ("cases/table8/case4.toml", "fully coated with beads (Table 8 case 4: beads, 100 %)"),
         "t8c5": ("cases/table8/case5.toml", "proximally coated with beads (Table 8 case 5: beads, 38 %)")}
"""The cases compared: name → (case file, label); the shipped Table 8 (model B) cases."""
MONTHS = (3.0, 12.0, 24.0, 60.0)
"""Calendar times of the prediction table (months)."""
CALIBRATION_CASE = "t8c1"
ENSEMBLE = "cases/clinical/ensemble_t8c1.toml"
"""The ensemble of the bands: Table 8 case 1 over interference, initial ingrowth and friction."""


def settings(case, iterations: int):
    """The run settings of this study: coarse mesh (its own element counts), 5 MPa databases,
    no load-capacity bisections, ``iterations`` iterations at most."""
    return attrs.evolve(case, global_=attrs.evolve(case.global_, mesh="coarse", mesh_counts={}),
                        run=attrs.evolve(case.run, database_step_MPa=5.0, capacity_every=-1,
                                         max_iterations=iterations))


def _run_one(args) -> str:
    from hipstab.feedback import run

    name, path, out, iterations = args
    if (out / "summary.json").exists():
        return f"{name}: reused {out}"
    case = settings(load_case(ROOT / path), iterations)
    s = run(case, out, quiet=True, file=str(path))
    return f"{name}: {s['status']} after {s['iterations']} iterations, t = {s['time']:.4g} T"


def run_cases(runs: Path, jobs: int, iterations: int) -> dict[str, Path]:
    """Each case of :data:`CASES` run into ``runs``/<name> (finished runs reused)."""
    todo = [(k, p, runs / k, iterations) for k, (p, _) in CASES.items()]
    with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        for line in pool.map(_run_one, todo):
            print(line, flush=True)
    return {k: runs / k for k in CASES}


def run_ensemble_members(runs: Path, jobs: int) -> list[Path]:
    """The members of :data:`ENSEMBLE` run into ``runs``/ensemble (``hipstab ensemble``;
    finished members reused), their run directories in member order."""
    from hipstab.runs.ensemble import run_ensemble

    out = runs / "ensemble"
    if not (out / "ensemble.json").exists():
        run_ensemble(ROOT / ENSEMBLE, out, workers=max(1, jobs), quiet=True)
    result = json.loads((out / "ensemble.json").read_text())
    print(f"ensemble: {result['n_members']} members, outcomes {result['outcomes']['counts']}", flush=True)
    return [out / "members" / m["name"] for m in result["members"]]


def cohorts() -> dict:
    return {p.stem: read_cohort(p) for p in sorted((ROOT / "cases" / "clinical").glob("*.csv"))}


def study(runs: dict[str, Path], calibrate_on: str, zones, members: list[Path], iterations: int) -> dict:
    """The numbers of docs/clinical.md: the fit, each case's predictions, each comparison, the
    ensemble's bands at every cohort's points."""
    cos = cohorts()
    series = {k: model_series(p)[:2] for k, p in runs.items()}
    cal = cos[calibrate_on].select(zones)
    time, pct = series[CALIBRATION_CASE]
    fit = fit_months_per_T(time, pct, cal)
    c = fit.value
    out = {"calibration": {"case": CALIBRATION_CASE, "cohort": calibrate_on, "zones": sorted({p.zone for p in cal.points}),
                           **fit.as_json(),
                           "residuals": residuals(time, pct, c, cos[calibrate_on], {p.zone for p in cal.points})},
           "cases": {}, "comparisons": [], "iterations": iterations}
    for k, (t, p) in series.items():
        zones_all = np.arange(1, 8)
        table = {}
        for m in MONTHS:
            pred = predict(t, p, c, zones_all, np.full(7, m))
            table[f"{m:g}"] = {str(z): (None if not np.isfinite(v) else float(v)) for z, v in zip(zones_all, pred)}
        summary = json.loads((runs[k] / "summary.json").read_text())
        out["cases"][k] = {"label": CASES[k][1], "case": CASES[k][0], "status": summary["status"],
                           "iterations": summary["iterations"], "time_T": float(t[-1]),
                           "time_months": float(t[-1] * c), "pct": table}
        for name, co in cos.items():
            for r in residuals(t, p, c, co):
                out["comparisons"].append({"case": k, "cohort": name, **r})
    member_series = [model_series(d)[:2] for d in members]
    out["_member_series"] = member_series
    ens = json.loads((members[0].parent.parent / "ensemble.json").read_text()) if members else {}
    out["ensemble"] = {"file": ENSEMBLE, "n_members": len(members),
                       "outcomes": ens.get("outcomes", {}).get("counts", {}),
                       "time_T": [float(t[-1]) for t, _ in member_series],
                       "bands": {name: bands(member_series, c, co) for name, co in cos.items()}}
    return out


def _fmt(v, signed=True) -> str:
    return "–" if v is None else (f"{v:+.1f}" if signed else f"{v:.1f}")


def render(data: dict, figures: dict[str, str]) -> str:
    """docs/clinical.md from :func:`study`'s numbers (the fixed text is this function's)."""
    cal = data["calibration"]
    hi = "unbounded (the upper bound)" if cal["ci_high"] is None else f"{cal['ci_high']:.3g}"
    lo = f"{cal['ci_low']:.3g}" + (" (the lower bound)" if cal["ci_low_at_bound"] else "")
    lines = ["# Clinical read-out: hipstab next to DEXA cohorts", "",
             "Generated by `python examples/clinical.py` from runs of the shipped cases; do not edit "
             "by hand (the numbers change with the model: rerun the script).", "",
             "## What hipstab reports", "",
             "- `bone_change_pct_by_gruen_zone` (summary.json `metrics`, every `at_times` / "
             "`at_months` row, the per-iteration `bone_change_pct_by_gruen_zone_series`, the "
             "figure `gruen.png`): per Gruen zone, the change of bone area over the zone's "
             "initial bone area, in per cent. At constant tissue density this is the 2-D "
             "analogue of the per-cent change of areal bone mineral density (BMD) that DEXA "
             "studies report: a 2-D model moves the bone's outline (resorption, apposition), "
             "it has no density inside the bone that could change. Zones: lateral 1-3 and "
             "medial 7-5 from proximal to distal in thirds of the embedded stem, 4 below the "
             "tip; the axisymmetric model has zones 1-4 (per cent of the r-z section's area), "
             "the 3-D model per cent of the zone's bone volume.",
             "- Calendar time: remodeling time is counted in T, a unit set by the rate constant "
             "K, not in months. `[remodeling] months_per_T` states how many months one T is; "
             "with it every output gives `time_months` beside `time` (history scalar, "
             "`at_times` rows, summary, a months scale on every time axis) and "
             "`[run] report_times_months` reports at calendar times. Without it every output "
             "says that time is in T only.",
             "- `hipstab calibrate CASE.toml --data COHORT.csv --out DIR [--zone Z] [--run RUNDIR]`: "
             "runs the case once (or reuses a finished run), fits months_per_T by weighted least "
             "squares of the model's per-zone change at the cohort's months against the cohort "
             "(re-scaling time re-samples the one run's curve), prints the value with its "
             "profile-likelihood interval (χ²_min + χ²₁ quantile × max(1, χ²_min/(N−1))) and the "
             "residual per zone, and writes `DIR/calibration.json` and the calibrated "
             "`DIR/case.toml`. The fit is bounded by the run itself: the cohort's last time must "
             "fall inside the run (months_per_T ≥ last months / run end) and its first time at or "
             "after the run's first step (months_per_T ≤ first months / first step); "
             "`calibration.json` states these bounds (`bounds`, `bounds_basis`) and whether the "
             "data determine the value (`identifiable`; `at_bound` when the best fit is a bound, "
             "`ci_low_at_bound` / `ci_high_at_bound` when the interval reaches one, `reason`), "
             "and so does the printed line.",
             "- `hipstab calibrate ... --fit months_per_T,K` (or `s0_minus`, `s0_plus`) "
             "`[--grid V1,V2,...]`: fits that law parameter too. Each grid value (default 0.5, "
             "1, 2 × the case's K, or 0.8, 1, 1.25 × its S0) is a real run of the case into "
             "`DIR/grid/`; between them the per-zone curves are interpolated in the parameter "
             "(monotone cubic in its logarithm, on each run's fraction of its end time, the end "
             "interpolated too, so runs differing only in time scale interpolate exactly), and "
             "the 1-D months_per_T fit at each value gives the profile χ²_min(θ). "
             "`calibration.json` has the parameter's value, profile-likelihood interval, "
             "profile at the runs and interpolated, and the same identifiability keys. K and "
             "months_per_T should be one parameter for a database-driven run: the law is linear "
             "in K and every step limit is a length, so the run at K is the run at 1 on a time "
             "axis divided by K and only months_per_T/K is determined; the fit then reports a flat "
             "profile and `identifiable: false` (argued from the law's form and checked on a pure "
             "time-scaling family in the unit tests; no pair of database runs at two K was made "
             "here). With closed-form interface increments that do not scale with K (the system "
             "test) both are determined. S0± change where and how much bone remodels, not only "
             "when.",
             "- `hipstab.feedback.outputs.summary.metrics_at(run_dir, times)` gives "
             "`bone_change_pct_by_gruen_zone` in every reached row, and `sweep.csv` has one column "
             "per zone at each report time (`at_times.<t>.bone_change_pct_by_gruen_zone.<zone>`).", "",
             "## Cohort files", "",
             "CSV, `#` lines are comments (the source and how the numbers were encoded), header "
             "`zone,months,pct,sd,n,source` and optionally `pct_low,pct_high`:", "",
             "| column | meaning |", "|---|---|",
             "| `zone` | Gruen zone 1-7 |", "| `months` | months after the operation (> 0) |",
             "| `pct` | mean per-cent change of BMD from the immediate post-operative scan |",
             "| `sd` | between-patient standard deviation (per cent), empty if not given |",
             "| `n` | patients, empty if not given |", "| `source` | the publication |",
             "| `pct_low`, `pct_high` | where a source gives a range: its ends (`pct` its middle) |", "",
             "A point weighs in the fit by 1/σ² with σ = sd/√n (sd alone: sd), else half the "
             "range, else the zone's DEXA precision (4 %, 9 % in zone 7). A bad row is one error "
             "line naming file, row, field and reason. Shipped in `cases/clinical/` (only the "
             "numbers hipstab issue 33 quotes" + ("; none gives an sd" if all(
                 p.sd is None for c in cohorts().values() for p in c.points) else "") + "):", ""]
    for name, co in cohorts().items():
        pts = ", ".join(f"zone {p.zone} {p.pct:+g} % at {p.months:g} mo"
                        + (f" (range {p.pct_range[0]:g} to {p.pct_range[1]:g})" if p.pct_range else "")
                        for p in co.points)
        lines.append(f"- `{name}.csv` — {'; '.join(co.sources)}: {pts}.")
    lines += ["", "## Runs", "",
              "The shipped Table 8 cases (model B: side plate with trochanter and abductor, "
              "titanium stem) at this study's settings, not the shipped ones: the coarse mesh "
              "(its own element counts, the cases' `[global.mesh_counts]` dropped), 5 MPa "
              f"databases, at most {data['iterations']} iterations, no load-capacity bisections "
              "(`examples/clinical.py` `settings`). The numbers show what these settings give; "
              "the shipped settings (default mesh, 1 MPa databases, 300 iterations) would change "
              "them.", "",
              "| case | stop | iterations | run end [T] | run end [months] |", "|---|---|---|---|---|"]
    for k, v in data["cases"].items():
        lines.append(f"| {k}: {v['label']} | {v['status']} | {v['iterations']} | {v['time_T']:.4g} | "
                     f"{v['time_months']:.3g} |")
    lines += ["", "## Calibration", "",
              "One calibration of T for the model (same bone, same law): fitted with the fully coated "
              "run and used for every case and ensemble member. The default cohort is the CLS one, the only shipped "
              "cohort with a time course (zone 7 at 3 and 60 months).", "",
              f"months_per_T fitted on `{cal['cohort']}` (zones {', '.join(map(str, cal['zones']))}) with "
              f"the {data['cases'][cal['case']]['label']} run: **{cal['value']:.4g} months/T**, "
              f"{100 * cal['level']:g} % interval [{lo}, {hi}] (χ²_min {cal['chi2']:.3g} on "
              f"{cal['points']} points, misfit scale {cal['misfit_scale']:.3g}).", "",
              "| zone | months | fitted | observed [%] | predicted [%] | residual [%] | σ | within DEXA precision |",
              "|---|---|---|---|---|---|---|---|"]
    for r in cal["residuals"]:
        lines.append(f"| {r['zone']} | {r['months']:g} | {'yes' if r['fitted'] else 'no'} | "
                     f"{_fmt(r['observed_pct'])} | {_fmt(r['predicted_pct'])} | "
                     f"{_fmt(r['residual_pct'])} | {r['sigma_pct']:.2g} ({r['sigma_basis']}) | "
                     f"{'yes' if r['within_dexa_precision'] else 'no'} |")
    lines += ["", f"Bounds of the fit: [{cal['bounds'][0]:.4g}, {cal['bounds'][1]:.4g}] months/T "
              f"({cal['bounds_basis']}). "
              + ("**Identifiable**: the minimum and the interval lie inside them." if cal["identifiable"] else
                 f"**Not identifiable**: {cal['reason']}."
                 + (" The value above is that bound, not a measurement of T: every calendar time "
                    "below rests on it." if cal["at_bound"] else ""))]
    if cal["at_bound"] == "lower":
        lines += ["", "The model's losses grow with time and stay smaller than the observed ones, so "
                  "the fit can only stretch the run over the whole cohort (its last time at the "
                  "run's end); smaller predictions fit the data almost as well, so the interval "
                  "reaches the upper bound too."]
    lines += ["", "## Predicted per-zone change", "",
              f"With months_per_T = {cal['value']:.4g}; – where the run ends earlier or the zone has no bone.", ""]
    for k, v in data["cases"].items():
        lines += [f"**{v['label']}**", "", "| months | " + " | ".join(f"zone {z}" for z in range(1, 8)) + " |",
                  "|---" * 8 + "|"]
        for m, row in v["pct"].items():
            lines.append(f"| {m} | " + " | ".join(_fmt(row[str(z)]) for z in range(1, 8)) + " |")
        if k in figures:
            lines += ["", f"![{v['label']}]({figures[k]})"]
        lines.append("")
    lines += ["## Against every cohort", "",
              "Residual = predicted − observed, percentage points; *agrees* when |residual| ≤ DEXA "
              "precision (4 %, 9 % in zone 7), a smaller difference being no difference.", "",
              "| case | cohort | zone | months | observed | predicted | residual | verdict |",
              "|---|---|---|---|---|---|---|---|"]
    agree = {}
    for r in data["comparisons"]:
        verdict = ("not reached" if r["residual_pct"] is None else
                   "agrees" if r["within_dexa_precision"] else "differs")
        agree.setdefault((r["case"], r["zone"]), []).append(verdict)
        lines.append(f"| {r['case']} | {r['cohort']} | {r['zone']} | {r['months']:g} | {_fmt(r['observed_pct'])} | "
                     f"{_fmt(r['predicted_pct'])} | {_fmt(r['residual_pct'])} | {verdict} |")
    lines += ["", "Agreement per case and zone over all cohorts:", "",
              "| case | " + " | ".join(f"zone {z}" for z in range(1, 8)) + " |", "|---" * 8 + "|"]
    for k in data["cases"]:
        cells = []
        for z in range(1, 8):
            v = agree.get((k, z), [])
            cells.append(f"{v.count('agrees')}/{len(v)}" if v else "–")
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    lines += ["", *ensemble_section(data, figures)]
    lines += ["", "## What agrees, what does not", "", *findings(data), "",
              "## What the model cannot match, and what would", "", *LIMITS, ""]
    return "\n".join(lines)


def ensemble_section(data: dict, figures: dict[str, str]) -> list[str]:
    """The bands: the ensemble's quantiles at every cohort point next to the cohort."""
    e = data["ensemble"]
    t = np.array(e["time_T"])
    c = data["calibration"]["value"]
    lines = ["## Ensemble bands", "",
             f"`{e['file']}`: {e['n_members']} members of Table 8 case 1 (a Latin hypercube over "
             "interference 0.005-0.025 mm, initial ingrowth 0.30-0.48 mm and Coulomb friction "
             "0.2-0.5, at the settings above), each mapped to months by the one calibration "
             f"above (months_per_T = {c:.4g}). Outcomes: "
             + ", ".join(f"{k} {v}" for k, v in e["outcomes"].items() if v) +
             f"; the runs end at {t.min():.4g}-{t.max():.4g} T ({t.min() * c:.3g}-{t.max() * c:.3g} "
             "months). Per cohort point: the cohort's mean (± sd where the source gives one, "
             "else ± DEXA precision) next to the members' 5-95 % and 25-75 % quantiles (n: "
             "members whose run reaches the time: the members stop, mostly by mesh distortion, "
             "before or after the calibration run's end, which the calibration put at the "
             "cohort's last time). With a few dozen members the 5 % and 95 % quantiles lie close to the "
             "least and largest value. Verdict: *in 25-75* / *in 5-95* when the mean "
             "lies inside that band, *overlaps* when only mean ± spread meets the 5-95 % band, "
             "*outside* otherwise. The figure draws the bands over time where at least half the "
             "members' runs reach.", "",
             "| cohort | zone | months | observed | n | 5-95 % | 25-75 % | median | verdict |",
             "|---|---|---|---|---|---|---|---|---|"]
    counts: dict[str, int] = {}
    for name, rows in e["bands"].items():
        for r in rows:
            spread = f" ± {r['sd_pct']:.2g}" if r["sd_pct"] is not None else ""
            if r["n"] == 0:
                verdict, b1, b2, med = "not reached", "–", "–", "–"
            else:
                verdict = ("in 25-75" if r["inside_25_75"] else "in 5-95" if r["inside_5_95"] else
                           "overlaps" if r["overlaps_5_95"] else "outside")
                b1 = f"{r['q5']:+.1f} to {r['q95']:+.1f}"
                b2 = f"{r['q25']:+.1f} to {r['q75']:+.1f}"
                med = f"{r['q50']:+.1f}"
            counts[verdict] = counts.get(verdict, 0) + 1
            lines.append(f"| {name} | {r['zone']} | {r['months']:g} | {r['observed_pct']:+.1f}{spread} | "
                         f"{r['n']} | {b1} | {b2} | {med} | {verdict} |")
    lines += ["", "Of " + str(sum(counts.values())) + " cohort points: "
              + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) + ". The bands' width is "
              "what the unknown press fit, ingrowth and friction make of one stem; a cohort mean "
              "outside them is a difference the inputs sampled here do not explain."]
    if "bands" in figures:
        lines += ["", f"![ensemble bands]({figures['bands']})"]
    return lines


def findings(data: dict) -> list[str]:
    """Statements read off :func:`study`'s numbers (nothing here is typed in by hand)."""
    out = []
    comps = data["comparisons"]
    for k, v in data["cases"].items():
        mine = [r for r in comps if r["case"] == k and r["residual_pct"] is not None]
        ok = [r for r in mine if r["within_dexa_precision"]]
        at60 = v["pct"]["60"]
        losses = {z: x for z, x in at60.items() if x is not None}
        agree = (f"- {k} ({v['label']}): {len(ok)} of {len(mine)} cohort values agree within DEXA "
                 f"precision (" + (", ".join(f"zone {r['zone']} of {r['cohort']}" for r in ok) or "none") + ")")
        if not losses:  # the run stopped before 60 months of the calibrated calendar
            out.append(agree + "; no prediction at 60 months: the run stopped before it.")
            continue
        worst = min(losses, key=losses.get)
        gain = max(losses, key=losses.get)
        out.append(agree + f". At 60 months its largest loss is {losses[worst]:+.1f} % (zone {worst}), its "
                   f"largest gain {losses[gain]:+.1f} % (zone {gain}); zones 2 and 5 change by "
                   f"{_fmt(at60['2'])} and {_fmt(at60['5'])} %.")
    obs = [r["observed_pct"] for r in comps if r["case"] == CALIBRATION_CASE]
    pred = [r["predicted_pct"] for r in comps if r["case"] == CALIBRATION_CASE and r["predicted_pct"] is not None]
    trivial = [r for r in comps if r["within_dexa_precision"] and abs(r["observed_pct"]) <= DEXA_PRECISION_PCT[r["zone"]]]
    agreeing = [r for r in comps if r["within_dexa_precision"]]
    out.append(f"- Of the {len(agreeing)} agreements, {len(trivial)} are of cohort values within DEXA "
               "precision of zero: there the data say 'no measurable change', and a model that "
               "barely changes the zone agrees without showing that it is right.")
    proximal = all((v["pct"]["60"][z] or 0.0) < 0 for v in data["cases"].values() for z in ("1", "7")
                   if v["pct"]["60"][z] is not None)
    for full, prox in (("t8c1", "t8c3"), ("t8c4", "t8c5")):
        if full not in data["cases"] or prox not in data["cases"]:
            continue
        a, b = data["cases"][full]["pct"], data["cases"][prox]["pct"]
        common = [m for m in a if all(a[m][z] is not None and b[m][z] is not None for z in ("1", "7"))]
        if not common:
            out.append(f"- {full} vs {prox} (fully vs proximally coated): no calendar time both runs reach.")
            continue
        m = common[-1]
        diff = {z: a[m][z] - b[m][z] for z in a[m] if a[m][z] is not None and b[m][z] is not None}
        big = [z for z, d in diff.items() if abs(d) > DEXA_PRECISION_PCT[int(z)]]
        out.append(f"- {full} vs {prox} (fully vs proximally coated) at {m} months, fully minus "
                   "proximally coated: " + ", ".join(f"zone {z} {d:+.1f}" for z, d in diff.items())
                   + " percentage points; " + (f"beyond DEXA precision in zone(s) {', '.join(big)}."
                   if big else "no zone differs by more than DEXA precision: a DEXA study could "
                   "not tell these two coatings apart."))
    out.append(f"- Observed changes span {min(obs):+.1f} to {max(obs):+.1f} %, predicted ones "
               f"{min(pred):+.1f} to {max(pred):+.1f} %. "
               + ("Zones 1 and 7 lose bone at 60 months in every case, as in every cohort: the "
                  "proximal pattern's sign agrees, its magnitude does not." if proximal else
                  "Zones 1 and 7 do not both lose bone at 60 months in every case."))
    return out


LIMITS = [
    "- **Magnitude.** Clinical losses of 10-28 % (zones 1 and 7 at 5 years, every zone at 3 "
    "months for the CLS stem) are losses of *density* throughout the zone's bone. hipstab's 2-D "
    "bone loses area only where its outline moves — the calcar and the lateral corner at the "
    "bone top, the interface — so a zone's per-cent change is the resorbed area over the whole "
    "cortex section of the zone. No months_per_T can scale that up: calendar time re-times the "
    "curve, it does not change its height. Matching it needs internal (density) remodeling, "
    "an apparent density per element driven by the same stimulus (the adaptive-elasticity "
    "laws of the Huiskes/Weinans type), so that a zone's BMD can fall inside the cortex.",
    "- **Zones 2 and 5 cortical thickening** (+11 % with the tapered rectangular stem). Distal "
    "load transfer thickens the diaphyseal cortex. hipstab's periosteal surfaces can deposit "
    "(humps near the stem tip), but the side-plate walls are idealised plates of constant "
    "thickness with the deposition threshold S0+ of the law, and their mid-stem stretch changes "
    "by a few per cent at most (the zones 2 and 5 numbers above). A femur with its real cortical geometry and endosteal "
    "surfaces that remodel (not only the periosteal ones), or a lower S0+, would let them.",
    "- **The early (3-month) loss and its recovery** (CLS). The post-operative loss of every zone "
    "is largely the biological response to surgery and unloading, not adaptation to the stem's "
    "load transfer that the strain-rate law models; recovery follows return to full load. "
    "Neither is in a law driven by the implanted state alone; a time-varying load (partial weight "
    "bearing, then full) and a surgical-trauma term would be needed.",
    "- **Stem design.** The cohorts' stems (tapered rectangular, ABG-I, Unique, CLS) are not the "
    "dissertation's idealised side-plate stem; only the pattern (proximal medial loss largest, "
    "zone 4 small) can be compared, not the numbers of a particular design.",
    "- **DEXA is a projection** of a 3-D femur; the 2-D model is a frontal section, the "
    "axisymmetric one a tube: per-cent area change equals per-cent areal BMD change only at "
    "constant density and uniform thickness out of the plane.",
]


def figures(data: dict, runs: dict[str, Path], out_dir: Path) -> dict[str, str]:
    """docs/clinical/gruen_<case>.png: predicted bars at :data:`MONTHS` with the 60-month
    values of the cohorts that give per-zone numbers."""
    from hipstab.feedback.outputs.gruen_plot import draw_gruen

    out_dir.mkdir(parents=True, exist_ok=True)
    co = [(f"{name} at {m:g} mo", vals) for name, c in cohorts().items() for m, vals in c.by_months().items()
          if m == 60.0]
    paths = {}
    for k, v in data["cases"].items():
        panels = [(f"{m} months", {z: x for z, x in row.items() if x is not None}) for m, row in v["pct"].items()]
        path = out_dir / f"gruen_{k}.png"
        draw_gruen(path, panels, cohorts=co, title=f"{v['label']}: predicted bone change per Gruen zone "
                   f"(months_per_T = {data['calibration']['value']:.3g}) and DEXA cohorts at 5 years")
        paths[k] = f"clinical/{path.name}"
    return paths


def band_figure(data: dict, out_dir: Path) -> str:
    """docs/clinical/bands.png: per Gruen zone the ensemble's 5-95 % and 25-75 % bands and
    median over calendar time, every cohort's points with ± sd (± DEXA precision without one)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hipstab.clinical.bands import QUANTILES

    c = data["calibration"]["value"]
    series = data["_member_series"]
    months = np.linspace(0.5, 60.0, 60)
    fig, axes = plt.subplots(2, 4, figsize=(13, 6.5), sharex=True)
    markers = dict(zip(cohorts(), "osD^v"))
    for z, ax in zip(range(1, 8), axes.flat):
        pred = np.array([predict(t, p, c, np.full(len(months), z), months) for t, p in series])
        ok = np.isfinite(pred).sum(axis=0) >= max(2, len(series) // 2)
        if ok.any():
            q = np.full((len(QUANTILES), len(months)), np.nan)
            q[:, ok] = np.nanpercentile(pred[:, ok], QUANTILES, axis=0)
            ax.fill_between(months, q[0], q[4], color="C0", alpha=0.2, lw=0, label="5-95 %")
            ax.fill_between(months, q[1], q[3], color="C0", alpha=0.45, lw=0, label="25-75 %")
            ax.plot(months, q[2], color="C0", lw=1.2, label="median")
        p = DEXA_PRECISION_PCT[z]
        ax.axhspan(-p, p, color="0.93", zorder=0)
        for k, (name, co) in enumerate(cohorts().items()):
            pts = [x for x in co.points if x.zone == z]
            if pts:
                ax.errorbar([x.months + 0.8 * k for x in pts], [x.pct for x in pts],
                            yerr=[x.sd if x.sd is not None else DEXA_PRECISION_PCT[z] for x in pts],
                            fmt=markers[name], color=f"C{k + 1}", ms=5, capsize=2, lw=0.8, label=name)
        ax.axhline(0, color="0.3", lw=0.5)
        ax.set_title(f"zone {z}", fontsize=10)
        ax.grid(alpha=0.3)
    axes.flat[7].axis("off")
    handles = {}
    for ax in axes.flat[:7]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    axes.flat[7].legend(handles.values(), handles.keys(), loc="center", fontsize=8, frameon=False)
    for ax in axes[1]:
        ax.set_xlabel("months")
    for ax in axes[:, 0]:
        ax.set_ylabel("bone change [%]")
    fig.suptitle(f"{data['ensemble']['n_members']} members of {data['ensemble']['file']} "
                 f"(months_per_T = {c:.3g}) next to the DEXA cohorts (mean; bars: sd, or DEXA "
                 "precision where none is given; grey: DEXA precision)", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    out_dir.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_dir / "bands.png", dpi=110)
    plt.close(fig)
    return "clinical/bands.png"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=Path, default=ROOT / "runs" / "clinical")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--iterations", type=int, default=120)
    p.add_argument("--calibrate-on", default="cls_acta2010")
    p.add_argument("--zone", type=int, action="append", help="fit on these zones only (default: 7)")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "clinical.md")
    a = p.parse_args(argv)
    runs = run_cases(a.runs, a.jobs, a.iterations)
    members = run_ensemble_members(a.runs, a.jobs)
    data = study(runs, a.calibrate_on, a.zone or [7], members, a.iterations)
    fig = figures(data, runs, a.out.parent / "clinical")
    fig["bands"] = band_figure(data, a.out.parent / "clinical")
    data.pop("_member_series")
    (a.out.parent / "clinical" / "clinical.json").write_text(json.dumps(data, indent=2))
    a.out.write_text(render(data, fig))
    print(f"wrote {a.out}; months_per_T = {data['calibration']['value']:.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
