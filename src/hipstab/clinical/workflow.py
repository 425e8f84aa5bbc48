"""``hipstab calibrate`` as a function: one run of a case (or, fitting a law parameter too,
one run per grid value), the fit, calibration.json and the calibrated case.toml
(docs/clinical.md)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import attrs

from hipstab.config.case import FieldError, loads, read_text, unstructure
from hipstab.config.resolve import resolve
from hipstab.feedback.case_analysis import build_geometry
from hipstab.feedback.outputs.summary import gruen_series
from hipstab.feedback.rundir import read_run_case
from hipstab.feedback.run import run
from hipstab.support.errors import InputError
from hipstab.support.outdir import check_writable

from .calibrate import fit_months_per_T, residuals
from .casetext import with_remodeling
from .cohort import read_cohort
from .profile import PARAMETERS, fit_profile, parameter_name, series_at

DEFAULT_GRID = {"rate_K": (0.5, 1.0, 2.0), "s0_minus": (0.8, 1.0, 1.25), "s0_plus": (0.8, 1.0, 1.25)}
"""A joint fit's default grid: these factors times the case's own value."""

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
    stored, history = read_run_case(run_dir)
    if case is not None:
        diff = _first_difference(_comparable(unstructure(stored)), _comparable(unstructure(case)))
        if diff:
            raise InputError(f"the run in {run_dir} was made from another case (differs in {diff})",
                             file=file, field=diff)
    geometry0 = build_geometry(resolve(stored, str(run_dir)))
    return gruen_series(history, geometry0)


def parse_fit(text: str | None) -> tuple[str, str | None]:
    """``--fit`` (``months_per_T`` or ``months_per_T,<param>``, K/S0-/S0+ allowed) →
    ("months_per_T", the ``[remodeling]`` key of the parameter or None); InputError otherwise."""
    parts = [p.strip() for p in (text or "months_per_T").split(",") if p.strip()]
    if not parts or parts[0] != "months_per_T" or len(parts) > 2:
        raise InputError(f"expected months_per_T or months_per_T,<one of "
                         f"{', '.join(PARAMETERS)}>, got {text!r}", field="--fit")
    try:
        return "months_per_T", parameter_name(parts[1]) if len(parts) == 2 else None
    except ValueError as exc:
        raise InputError(str(exc), field="--fit") from None


def grid_cases(case, parameter: str, grid) -> list:
    """The case at each grid value of ``parameter`` (None: :data:`DEFAULT_GRID` times its
    value), sorted; InputError naming ``--grid`` for a value the case refuses."""
    base = getattr(case.remodeling, parameter)
    values = sorted({float(v) for v in (grid or [f * base for f in DEFAULT_GRID[parameter]])})
    if len(values) < 2:
        raise InputError("needs at least two values", field="--grid")
    out = []
    for v in values:
        try:
            out.append(attrs.evolve(case, remodeling=attrs.evolve(case.remodeling, **{parameter: v})))
        except (FieldError, ValueError) as exc:
            raise InputError(f"{parameter} = {v:g}: {exc}", field="--grid") from None
    return out


def calibrate(case_path: Path, data_path: Path, out: Path, *, zones=None, run_dir: Path | None = None,
              level: float = 0.95, quiet: bool = False, increment=None, fit: str | None = None,
              grid=None) -> dict[str, Any]:
    """Fit months_per_T of ``case_path`` to the cohort ``data_path`` (on ``zones``; None: all),
    from ``run_dir`` or a run made into ``out``/run (``increment``: as for
    :func:`hipstab.feedback.run`); with ``fit`` = ``months_per_T,<param>`` jointly with that
    law parameter over runs at ``grid`` (:func:`grid_cases`) in ``out``/grid/. Writes
    ``out``/calibration.json and ``out``/case.toml and returns calibration.json's content."""
    case_path, data_path, out = Path(case_path), Path(data_path), Path(out)
    _, parameter = parse_fit(fit)
    cohort = read_cohort(data_path)
    fitted = cohort.select(zones)
    if not fitted.points:
        raise InputError(f"no point of zone(s) {', '.join(map(str, zones))} in the cohort",
                         file=str(data_path), field="zone")
    if not 0.5 <= level < 1.0:
        raise InputError(f"must lie in [0.5, 1), got {level}", field="--level")
    if parameter is not None and run_dir is not None:
        raise InputError("a joint fit makes its own runs (one per grid value): leave --run out",
                         field="--run")
    text = read_text(case_path)
    case = loads(text, str(case_path))
    resolve(case, str(case_path))
    cases = grid_cases(case, parameter, grid) if parameter else []
    for c in cases:
        resolve(c, f"{case_path} ({parameter} = {getattr(c.remodeling, parameter):g})")
    check_writable(out, "--out")
    if parameter:
        return _joint(case_path, data_path, text, cases, parameter, cohort, fitted, out, level, quiet,
                      increment)
    if run_dir is None:
        run_dir = out / "run"
        if not (run_dir / "summary.json").exists():
            run(case, run_dir, quiet=quiet, file=str(case_path), increment=increment)
    time, pct, _ = model_series(Path(run_dir), case, str(case_path))
    try:
        fit1 = fit_months_per_T(time, pct, fitted, level)
    except ValueError as exc:
        raise InputError(str(exc), file=str(data_path)) from None
    result = _result(case_path, data_path, cohort, fitted, fit1, time, pct)
    result["run"] = str(run_dir)
    _write(out, result, with_remodeling(text, {"months_per_T": fit1.value}, str(case_path)))
    return result


def _result(case_path, data_path, cohort, fitted, fit, time, pct) -> dict[str, Any]:
    return {"months_per_T": fit.as_json(), "unit": "months per T (remodeling time unit)",
            "case": str(case_path),
            "cohort": {"file": str(data_path), "name": cohort.name, "sources": cohort.sources,
                       "notes": list(cohort.comments)},
            "fitted_zones": sorted({p.zone for p in fitted.points}),
            "run_time_T": float(time[-1]),
            "residuals": residuals(time, pct, fit.value, cohort, {p.zone for p in fitted.points}),
            "fit": "months_per_T by weighted least squares (sigma: sd/sqrt(n), else half the "
                   "range, else the zone's DEXA precision) within the bounds the run gives; "
                   "profile-likelihood interval (docs/clinical.md)"}


def _joint(case_path, data_path, text, cases, parameter, cohort, fitted, out, level, quiet,
           increment) -> dict[str, Any]:
    """The joint fit: a run per grid case into ``out``/grid/<parameter>-<value>, the profile."""
    grid = [float(getattr(c.remodeling, parameter)) for c in cases]
    dirs, series = [], []
    for c, v in zip(cases, grid):
        d = out / "grid" / f"{parameter}-{v:.6g}"
        if not (d / "summary.json").exists():
            run(c, d, quiet=quiet, file=f"{case_path} ({parameter} = {v:g})", increment=increment)
        dirs.append(d)
        series.append(model_series(d, c, str(case_path))[:2])
    try:
        prof = fit_profile(parameter, grid, series, fitted, level)
    except ValueError as exc:
        raise InputError(str(exc), file=str(data_path)) from None
    time, pct = series_at(grid, series, prof.value)
    result = _result(case_path, data_path, cohort, fitted, prof.months, time, pct)
    result[parameter] = prof.as_json()
    result["months_per_T"]["note"] = f"at the best {parameter} = {prof.value:.6g} (its own interval, at that value)"
    result["grid_runs"] = [str(d) for d in dirs]
    result["fit"] += (f"; jointly with {parameter}: a run per grid value, the per-zone curves "
                      "interpolated between them, the profile of chi2 over the parameter")
    calibrated = with_remodeling(text, {"months_per_T": prof.months.value, parameter: prof.value},
                                 str(case_path))
    _write(out, result, calibrated)
    return result


def _write(out: Path, result: dict, calibrated: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "calibration.json.tmp"
    tmp.write_text(json.dumps(result, indent=2))
    (out / "case.toml").write_text(calibrated)
    tmp.replace(out / "calibration.json")
