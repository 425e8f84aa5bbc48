"""Ensembles (issue 32): one feedback run per sampled member, on dask, and their statistics.

``run_ensemble(file, DIR)`` reads the ensemble file (:mod:`hipstab.runs.ensemble_file`:
every member checked first), builds the ingrowth databases once, writes
``DIR/members/<k>/case.toml`` (and ``DIR/compare/<k>/case.toml`` for design B), runs every
member as a task of :mod:`hipstab.runs.tasks` (in dask workers, no figures or VTU unless
asked) into that directory, then :func:`collect` reads the members' summaries and histories
and writes

- ``DIR/ensemble.json``: ``n_members``, ``outcomes`` (counts and shares of each outcome class,
  :mod:`hipstab.runs.statistics`), ``members`` (in member order: ``name``, ``inputs``,
  ``status``, ``outcome``, ``reason``, ``iterations``, ``time``, the summary ``metrics``),
  ``times`` (the common remodeling-time grid), ``p_failure`` (P(mechanical failure by t) with
  its 95 % interval), ``quantiles`` (``series``: the history's series metrics on the grid;
  ``final``: the summary metrics at each member's end; each with bootstrap intervals), for a
  Saltelli design ``sobol`` (first- and total-order indices with intervals, per output), and
  with ``[compare]`` ``compare`` (design B's members, outcomes, P(failure), quantiles and, per
  metric, the paired comparison);
- ``DIR/ensemble.zarr``: the per-member series on the grid (``series/<metric>``, members × times),
  inputs, outcome codes and stop times (B's under ``compare/``);
- ``DIR/timings.json``: per member its summary ``timings`` and task wall time (not part of
  ``ensemble.json``, which a re-run after a kill reproduces exactly);
- the figures of :mod:`hipstab.runs.ensemble_plots`.

A series value of a member that stopped at equilibrium holds its last value after its stop
(nothing changes any more); after any other stop it is missing (NaN).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from hipstab.config.case import unstructure
from hipstab.support.errors import InputError
from hipstab.support.outdir import check_writable

from . import statistics as S
from .ensemble_file import Ensemble, load_ensemble, member_case_toml
from .sampling import saltelli_problem
from .tasks import atomic_write, build_databases, dispatch, finished, run_timed

__all__ = ["run_ensemble", "collect", "report_ensemble", "is_ensemble_dir", "PLAN", "GRID_POINTS",
           "FINAL_METRICS"]

PLAN = "ensemble-plan.json"
GRID_POINTS = 31
"""Points of the default time grid, 0 … the base's max_time (or the longest member's time)."""

FINAL_METRICS = ("calcar_resorption_mm2", "lateral_corner_resorption_mm2",
                 "interface_resorption_area_mm2", "interface_resorbed_length_mm",
                 "interface_detached_length_mm", "interface_shear_capacity_N.last",
                 "load_capacity_factor.initial", "load_capacity_factor.last",
                 "periosteal_hump_mm", "bone_area_change_mm2_by_gruen_zone",
                 "bone_change_pct_by_gruen_zone", "time", "time_months")
"""Summary metrics whose quantiles ``ensemble.json`` gives (a name stands for itself and its
nested entries, ``interface_resorbed_length_mm`` for ``….medial`` and ``….lateral``); only the
ones the members' summaries have are reported."""


def is_ensemble_dir(out: str | Path) -> bool:
    """Whether ``out`` is an ensemble's output directory."""
    return (Path(out) / PLAN).is_file()


def _member_dirs(out: Path, plan: dict) -> tuple[list[Path], list[Path] | None]:
    names = [m["name"] for m in plan["members"]]
    a = [out / "members" / n for n in names]
    b = [out / "compare" / n for n in names] if plan.get("labels") else None
    return a, b


def run_ensemble(path: str | Path, out: str | Path, *, workers: int = 2,
                 scheduler: str | None = None, quiet: bool = False, build: bool = True) -> dict:
    """Run the ensemble of file ``path`` into ``out``; returns ``ensemble.json``'s content.

    ``workers`` local dask workers (0: in this process, one member after the other) unless
    ``scheduler`` names a running one. Running it again after a kill keeps the finished
    members, resumes the unfinished ones and gives the same ``ensemble.json``. A directory
    that holds another ensemble is refused.
    """
    ens = load_ensemble(path)
    out = Path(out)
    check_writable(out, "--out")
    plan = json.loads(json.dumps(ens.plan()))
    previous = out / PLAN
    if previous.exists() and json.loads(previous.read_text()) != plan:
        raise InputError(f"holds another ensemble ({PLAN} differs); use a new directory",
                         file=str(out))
    resolved = [m.resolved for m in ens.members] + [m.resolved_b for m in ens.members
                                                    if m.resolved_b is not None]
    build_databases(resolved, None, quiet, build)  # a refusal leaves out untouched
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(previous, json.dumps(plan, indent=2))
    args = _task_args(ens, out)
    results = dispatch(args, workers, scheduler, quiet, label="ensemble members", task=run_timed,
                       describe=lambda a, r: f"{Path(a[1]).parent.name}/{Path(a[1]).name} "
                                             f"{r[0]['status']}")
    atomic_write(out / "timings.json", json.dumps(
        {str(Path(a[1]).relative_to(out)): {"task_wall_s": wall, **s.get("timings", {})}
         for a, (s, wall) in zip(args, results)}, indent=2))
    return report_ensemble(out, quiet=quiet)


def _task_args(ens: Ensemble, out: Path) -> list[tuple]:
    """Each member's case.toml written (once) and its task's arguments."""
    args = []
    designs = [("members", "case")] + ([("compare", "case_b")] if ens.labels else [])
    for folder, attr in designs:
        for m in ens.members:
            case = getattr(m, attr)
            d = out / folder / m.name
            d.mkdir(parents=True, exist_ok=True)
            text = member_case_toml(case)
            if not (d / "case.toml").is_file() or (d / "case.toml").read_text() != text:
                atomic_write(d / "case.toml", text)
            args.append((json.dumps(unstructure(case)), str(d), None,
                         str(d / "case.toml"), ens.figures, True))
    return args


def report_ensemble(out: str | Path, *, quiet: bool = True) -> dict:
    """Collect the finished members of the ensemble in ``out`` into ``ensemble.json``,
    ``ensemble.zarr`` and the figures (what ``hipstab report DIR`` does on an ensemble)."""
    from .ensemble_plots import draw_ensemble

    out = Path(out)
    plan = json.loads((out / PLAN).read_text())
    result, arrays = collect(out, plan)
    _write_zarr(out, arrays)
    atomic_write(out / "ensemble.json", json.dumps(result, indent=2))
    draw_ensemble(out, result)
    return result


def _grid(plan: dict, summaries: list[dict]) -> list[float]:
    if plan.get("times"):
        return list(plan["times"])
    end = plan.get("max_time") or max((s["time"] for s in summaries), default=0.0)
    return np.linspace(0.0, float(end), GRID_POINTS).tolist()


def _flat(prefix: str, value: Any, out: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        out[prefix] = float(value)


def _finals(summary: dict) -> dict[str, float]:
    """A summary's numeric metrics, flattened with ``.``, plus its ``time`` (and
    ``time_months`` where the summary has it)."""
    flat: dict[str, float] = {}
    met = {k: v for k, v in summary.get("metrics", {}).items()
           if k not in ("at_times", "load_capacity_factor")}
    _flat("", met, flat)
    lcf = summary.get("metrics", {}).get("load_capacity_factor", {})
    for k in ("initial", "last"):
        if isinstance(lcf.get(k), (int, float)):
            flat[f"load_capacity_factor.{k}"] = float(lcf[k])
    for k in ("time", "time_months"):
        if isinstance(summary.get(k), (int, float)):
            flat[k] = float(summary[k])
    return flat


def _wanted(name: str) -> bool:
    return any(name == w or name.startswith(w + ".") for w in FINAL_METRICS)


def _design(dirs: list[Path], plan: dict, times: list[float] | None) -> dict[str, Any]:
    """One design's members read back: summaries, outcomes, finals, series on the grid."""
    from hipstab.feedback.outputs.summary import metrics_at

    summaries = []
    for d in dirs:
        s = finished(d)
        if s is None:
            raise InputError("member not finished: run the ensemble command again to finish it",
                             file=str(d))
        summaries.append(s)
    grid = times if times is not None else _grid(plan, summaries)
    outcomes = [S.classify(s["status"], s["reason"]) for s in summaries]
    finals = [_finals(s) for s in summaries]
    series: dict[str, np.ndarray] = {}
    for k, (d, s) in enumerate(zip(dirs, summaries)):
        rows = metrics_at(d, grid)
        hold = metrics_at(d, [s["time"]])[0] if s["status"] == "equilibrium" else {}
        for j, row in enumerate(rows):
            src = row if row.get("reached") else hold
            for name, v in src.items():
                if name in ("time", "reached", "iteration") or not isinstance(v, float):
                    continue
                arr = series.setdefault(name, np.full((len(dirs), len(grid)), np.nan))
                arr[k, j] = v
    return {"summaries": summaries, "outcomes": outcomes, "finals": finals, "series": series,
            "times": grid}


def _outcome_counts(outcomes: list[str]) -> dict[str, Any]:
    n = len(outcomes)
    counts = {o: outcomes.count(o) for o in S.OUTCOMES}
    return {"counts": counts, "shares": {o: (c / n if n else None) for o, c in counts.items()}}


def _final_matrix(finals: list[dict], names: list[str]) -> np.ndarray:
    return np.array([[f.get(n, np.nan) for n in names] for f in finals], float).reshape(
        len(finals), len(names))


def _statistics(design: dict, names: list[str]) -> dict[str, Any]:
    summaries, outcomes = design["summaries"], design["outcomes"]
    statuses = [s["status"] for s in summaries]
    t_stop = [float(s["time"]) for s in summaries]
    fin = _final_matrix(design["finals"], names)
    final_q = {}
    for j, name in enumerate(names):
        q = S.quantiles(fin[:, j:j + 1])
        final_q[name] = {**q, **{k: q[k][0] for k in ("value", "ci_low", "ci_high", "n")}}
    return {"n_members": len(summaries), "outcomes": _outcome_counts(outcomes),
            "p_failure": S.failure_probability(outcomes, statuses, t_stop, design["times"]),
            "quantiles": {"series": {k: S.quantiles(v) for k, v in sorted(design["series"].items())},
                          "final": final_q}}


def _members(plan: dict, design: dict) -> list[dict]:
    return [{"name": m["name"], "inputs": m["inputs"], "status": s["status"], "outcome": o,
             "reason": s["reason"], "iterations": s["iterations"], "time": s["time"],
             "metrics": s.get("metrics", {})}
            for m, s, o in zip(plan["members"], design["summaries"], design["outcomes"])]


def collect(out: Path, plan: dict) -> tuple[dict, dict]:
    """(``ensemble.json`` content, arrays for ``ensemble.zarr``) of the finished members."""
    dirs_a, dirs_b = _member_dirs(out, plan)
    a = _design(dirs_a, plan, None)
    b = _design(dirs_b, plan, a["times"]) if dirs_b else None
    names = sorted({k for f in a["finals"] + (b["finals"] if b else []) for k in f if _wanted(k)})
    stats = _statistics(a, names)
    result: dict[str, Any] = {
        "title": plan["title"], "file": plan["file"], "base": plan["base"],
        "sample": {"method": plan["method"], "n": plan["n"], "seed": plan["seed"]},
        "distributions": plan["distributions"], "n_members": stats["n_members"],
        "outcomes": stats["outcomes"], "times": a["times"], "members": _members(plan, a),
        "p_failure": stats["p_failure"], "quantiles": stats["quantiles"]}
    keys = [d["key"] for d in plan["distributions"]]
    if plan["method"] == "saltelli":
        problem = saltelli_problem(keys)
        fin = _final_matrix(a["finals"], names)
        outputs = {"failed": np.array([o == "failure" for o in a["outcomes"]], float)}
        outputs.update({n: fin[:, j] for j, n in enumerate(names)})
        result["sobol"] = {"design": "Saltelli (SALib), no second-order terms",
                           "outputs": {n: S.sobol_indices(problem, y) for n, y in outputs.items()}}
    arrays = {"": _arrays(plan, a, keys)}
    if b is not None:
        sb = _statistics(b, names)
        fa, fb = _final_matrix(a["finals"], names), _final_matrix(b["finals"], names)
        paired = {n: S.paired_comparison(fa[:, j], fb[:, j], n) for j, n in enumerate(names)}
        failed = [np.array([o == "failure" for o in d["outcomes"]], float) for d in (a, b)]
        paired["failed"] = S.paired_comparison(*failed, "failed")
        result["compare"] = {"labels": plan["labels"], "outcomes": sb["outcomes"],
                             "members": _members(plan, b), "p_failure": sb["p_failure"],
                             "quantiles": sb["quantiles"], "paired": paired}
        arrays["compare"] = _arrays(plan, b, keys)
    return result, arrays


def _arrays(plan: dict, design: dict, keys: list[str]) -> dict[str, Any]:
    arrays: dict[str, Any] = {"times": np.asarray(design["times"], float),
                              "outcome": np.array([S.OUTCOMES.index(o) for o in design["outcomes"]],
                                                  np.int8),
                              "t_stop": np.array([s["time"] for s in design["summaries"]], float)}
    for name, values in design["series"].items():
        arrays[f"series/{name}"] = values
    for key in keys:
        col = [m["inputs"][key] for m in plan["members"]]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in col):
            arrays[f"inputs/{key}"] = np.asarray(col, float)
    return arrays


def _write_zarr(out: Path, arrays: dict[str, dict[str, Any]]) -> None:
    """``ensemble.zarr`` written under a temporary name and renamed into place."""
    import zarr

    final, tmp = out / "ensemble.zarr", out / "ensemble.zarr.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    root = zarr.open_group(str(tmp), mode="w")
    root.attrs.update({"outcome_codes": list(S.OUTCOMES),
                       "series_unit": "as the history's scalars/<name>; axis 0 members, axis 1 "
                                      "times"})
    for prefix, group in arrays.items():
        for name, data in group.items():
            path = f"{prefix}/{name}" if prefix else name
            root.create_array(path, data=np.asarray(data))
    shutil.rmtree(final, ignore_errors=True)
    tmp.rename(final)


def summary_line(result: dict) -> str:
    """The one-line outcome summary the command prints (shares of each outcome class)."""
    n = result["n_members"]
    c = result["outcomes"]["counts"]
    p = result["p_failure"]
    last = next((i for i in range(len(p["p"]) - 1, -1, -1) if p["p"][i] is not None), None)
    text = (f"{n} members: {c['failure']} mechanical failures, {c['numerical']} numerical "
            f"failures ({100 * c['numerical'] / n:.1f} %), {c['distortion']} distortion stops, "
            f"{c['survived']} survived")
    if last is not None:
        text += (f"; P(failure by t = {p['times'][last]:g}) = {p['p'][last]:.3f} "
                 f"[{p['ci_low'][last]:.3f}, {p['ci_high'][last]:.3f}]")
    return text

