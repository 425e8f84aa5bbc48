"""``hipstab calibrate`` as a function: one run of a case, the fit, calibration.json and the
calibrated case.toml (docs/clinical.md)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from hipstab.config.case import loads, read_text, unstructure
from hipstab.config.resolve import resolve
from hipstab.feedback.case_analysis import build_geometry
from hipstab.feedback.outputs.summary import gruen_series
from hipstab.feedback.run import load_run_case, run
from hipstab.support.errors import InputError
from hipstab.support.outdir import check_writable

from .calibrate import fit_months_per_T, residuals
from .casetext import with_months_per_T
from .cohort import read_cohort

IGNORED = (("remodeling", "months_per_T"), ("run", "report_times"), ("run", "report_times_months"))
"""Case keys a reused run may differ in: they change no remodeling step."""


def _comparable(data: dict) -> dict:
    data = json.loads(json.dumps(data))
    for table, key in IGNORED:
        data.get(table, {}).pop(key, None)
    return data


def _first_difference(a, b, path: str = "") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            d = _first_difference(a.get(k), b.get(k), f"{path}.{k}" if path else k)
            if d:
                return d
        return None
    return None if a == b else path or "(the case)"


def model_series(run_dir: Path, case=None, file: str = "<case>"):
    """(time, pct (n, 7), iterations) of the finished run in ``run_dir``
    (:func:`~hipstab.feedback.outputs.summary.gruen_series`); with ``case``, InputError if
    the run was made from another case (keys of :data:`IGNORED` aside)."""
    if not (run_dir / "summary.json").exists():
        raise InputError("not a finished run (no summary.json): finish it with hipstab resume",
                         file=str(run_dir))
    stored, history = load_run_case(run_dir)
    if case is not None:
        diff = _first_difference(_comparable(unstructure(stored)), _comparable(unstructure(case)))
        if diff:
            raise InputError(f"the run in {run_dir} was made from another case (differs in {diff})",
                             file=file, field=diff)
    geometry0 = build_geometry(resolve(stored, str(run_dir)))
    return gruen_series(history, geometry0)


def calibrate(case_path: Path, data_path: Path, out: Path, *, zones=None, run_dir: Path | None = None,
              level: float = 0.95, quiet: bool = False, increment=None) -> dict[str, Any]:
    """Fit months_per_T of ``case_path`` to the cohort ``data_path`` (on ``zones``; None: all),
    from ``run_dir`` or a run made into ``out``/run (``increment``: as for
    :func:`hipstab.feedback.run`); writes ``out``/calibration.json and ``out``/case.toml and
    returns calibration.json's content."""
    case_path, data_path, out = Path(case_path), Path(data_path), Path(out)
    cohort = read_cohort(data_path)
    fitted = cohort.select(zones)
    if not fitted.points:
        raise InputError(f"no point of zone(s) {', '.join(map(str, zones))} in the cohort",
                         file=str(data_path), field="zone")
    if not 0.5 <= level < 1.0:
        raise InputError(f"must lie in [0.5, 1), got {level}", field="--level")
    text = read_text(case_path)
    case = loads(text, str(case_path))
    resolve(case, str(case_path))
    check_writable(out, "--out")
    if run_dir is None:
        run_dir = out / "run"
        if not (run_dir / "summary.json").exists():
            run(case, run_dir, quiet=quiet, file=str(case_path), increment=increment)
    time, pct, _ = model_series(Path(run_dir), case, str(case_path))
    try:
        fit = fit_months_per_T(time, pct, fitted, level)
    except ValueError as exc:
        raise InputError(str(exc), file=str(data_path)) from None
    result = {"months_per_T": fit.as_json(), "unit": "months per T (remodeling time unit)",
              "case": str(case_path), "run": str(run_dir),
              "cohort": {"file": str(data_path), "name": cohort.name, "sources": cohort.sources,
                         "notes": list(cohort.comments)},
              "fitted_zones": sorted({p.zone for p in fitted.points}),
              "run_time_T": float(time[-1]),
              "residuals": residuals(time, pct, fit.value, cohort, {p.zone for p in fitted.points}),
              "fit": "months_per_T by weighted least squares (sigma: sd/sqrt(n), else half the "
                     "range, else the zone's DEXA precision); profile-likelihood interval "
                     "(docs/clinical.md)"}
    calibrated = with_months_per_T(text, fit.value, str(case_path))
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "calibration.json.tmp"
    tmp.write_text(json.dumps(result, indent=2))
    (out / "case.toml").write_text(calibrated)
    tmp.replace(out / "calibration.json")
    return result
