"""Parametric sweeps (docs/spec.md §9, §10): a base case plus a parameter grid, run on dask.

A sweep file (TOML)::

    title = "stem material × coating"            # optional
    base = "../table7/case01.toml"               # the base case, relative to this file
    local = "database"                           # optional: database | direct (else the case's)

    [parameters]                                 # dotted case keys → the values to try
    "global.implant_material" = ["steel", "titanium", "bone"]
    "interface.segments.0.model" = ["screw", "bead"]

Every combination of the listed values (the Cartesian product, in file order, the last key
varying fastest) is one case. A key is a dotted path into the case file's structure; list
items (``interface.segments``) are addressed by their 0-based index. Every case is built and
checked (types, plugins, materials, …) before anything runs or is written, so a bad value
stops the sweep with one line naming the sweep file, the case and the field.

Output ``DIR/``: ``sweep.json`` (the cases and their parameter values), one run directory per
case ``DIR/case000/`` … (a normal ``hipstab run`` directory: history, summary, plots, vtu)
and ``sweep.csv`` (one row per case: its parameter values, status, reason, iterations and
the summary metrics, nested keys joined by ``.``). Cases run as dask tasks — a local cluster
by default, a running scheduler by address — each writing its own run directory; only the
summaries come back. The ingrowth databases the cases need are built first, in the client, so
no two tasks build the same one. Running the same command again after a kill skips finished
cases and resumes unfinished ones (``hipstab resume`` semantics); the result is that of an
uninterrupted sweep.
"""

from __future__ import annotations

import copy
import csv
import io
import itertools
import json
import tomllib
from pathlib import Path
from typing import Any

import attrs

from hipstab.config.case import Case, _clip, load_case, read_text, structure, unstructure
from hipstab.support.errors import InputError
from hipstab.support.outdir import check_writable

from .tasks import atomic_write, build_databases, dispatch

__all__ = ["SweepCase", "load_sweep", "run_sweep", "SWEEP_KEYS"]

SWEEP_KEYS = ("title", "base", "local", "parameters")
"""Top-level keys of a sweep file."""


@attrs.frozen
class SweepCase:
    """One case of a sweep: its directory name, parameter values, the case and its
    resolution (plugins, models, materials)."""

    name: str
    values: tuple[tuple[str, Any], ...]
    case: Case
    resolved: Any = attrs.field(eq=False, repr=False)


def set_dotted(data: dict, key: str, value: Any, file: str, field: str | None = None) -> None:
    """Set dotted ``key`` in the TOML-shaped ``data`` (list items by 0-based index).

    The one implementation of dotted case keys (sweeps and :func:`hipstab.override`);
    errors name ``field`` (default ``parameters.<key>``, the sweep file's key).
    """
    field = f"parameters.{key}" if field is None else field
    parts = key.split(".")
    cur: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = ".".join(parts[:depth + 1])
        if isinstance(cur, list):
            if not part.isdigit() or int(part) >= len(cur):
                raise InputError(f"{where!r}: index out of range (the base case has {len(cur)} "
                                 f"items there)", file=file, field=field)
            idx: Any = int(part)
        elif isinstance(cur, dict):
            if part not in cur and not last:
                raise InputError(f"{where!r} is not a table of the base case", file=file,
                                 field=field)
            idx = part
        else:
            raise InputError(f"{'.'.join(parts[:depth])!r} is a value, not a table", file=file,
                             field=field)
        if last:
            cur[idx] = value
        else:
            cur = cur[idx]


def _read(path: Path) -> dict:
    text = read_text(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", file=str(path)) from None


def load_sweep(path: str | Path) -> tuple[dict, list[SweepCase]]:
    """(sweep settings, cases) of a sweep file; every case structured and resolved.

    Raises
    ------
    InputError
        Naming the sweep file (and the case) and the field: unknown top-level key, missing
        or unreadable base, a parameter that is not a non-empty list, a key the case does
        not have, a value the case refuses.
    """
    from hipstab.config.resolve import resolve

    path = Path(path)
    file = str(path)
    raw = _read(path)
    for key in raw:
        if key not in SWEEP_KEYS:
            raise InputError(f"unknown key (expected one of {', '.join(SWEEP_KEYS)})", file=file,
                             field=key)
    if not isinstance(raw.get("base"), str):
        raise InputError("required: the base case file (a string path)", file=file, field="base")
    local = raw.get("local")
    if local not in (None, "database", "direct"):
        raise InputError(f"must be 'database' or 'direct', got {_clip(local)}", file=file,
                         field="local")
    params = raw.get("parameters")
    if not isinstance(params, dict) or not params:
        raise InputError("required: a table of dotted case keys → lists of values", file=file,
                         field="parameters")
    for key, values in params.items():
        if not isinstance(values, list) or not values:
            raise InputError("must be a non-empty list of values", file=file,
                             field=f"parameters.{key}")
    base_path = (path.parent / raw["base"]).resolve()
    if base_path.is_dir():
        raise InputError(f"{base_path} is a directory, expected a case file", file=file,
                         field="base")
    if not base_path.is_file():
        raise InputError(f"base case not found: {base_path}", file=file, field="base")
    base = unstructure(load_case(base_path))
    keys = list(params)
    cases = []
    for index, combo in enumerate(itertools.product(*(params[k] for k in keys))):
        data = copy.deepcopy(base)
        for key, value in zip(keys, combo):
            set_dotted(data, key, value, file)
        label = f"{file} (case {index}: " + ", ".join(f"{k}={v!r}" for k, v in zip(keys, combo)) + ")"
        case = structure(data, label)
        cases.append(SweepCase(f"case{index:03d}", tuple(zip(keys, combo)), case,
                               resolve(case, label)))
    settings = {"title": raw.get("title", ""), "base": str(base_path), "local": local,
                "keys": keys, "file": file}
    return settings, cases


def _flat(prefix: str, value: Any, out: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(f"{prefix}.{k}" if prefix else str(k), v, out)
    else:
        out[prefix] = value


def sweep_table(settings: dict, cases: list[SweepCase], summaries: list[dict]) -> str:
    """The CSV text of ``sweep.csv``: one row per case, a column per summary metric (dotted
    names: ``at_times.<t>.bone_change_pct_by_gruen_zone.<zone>`` is the per-cent bone change of
    a zone at a report time); per-iteration series (lists) stay in summary.json."""
    rows = []
    for sc, summary in zip(cases, summaries):
        row: dict[str, Any] = {"case": sc.name}
        row.update({k: v for k, v in sc.values})
        row.update(status=summary["status"], reason=summary["reason"],
                   iterations=summary["iterations"], time=summary.get("time"))
        flat: dict[str, Any] = {}
        _flat("", summary.get("metrics", {}), flat)
        row.update({k: v for k, v in flat.items() if not isinstance(v, list)})
        rows.append(row)
    columns = list(dict.fromkeys(k for row in rows for k in row))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def run_sweep(path: str | Path, out: str | Path, *, workers: int = 2, scheduler: str | None = None,
              quiet: bool = False, build: bool = True) -> list[dict]:
    """Run every case of sweep file ``path`` into ``out``; returns the summaries (case order).

    ``workers`` local dask workers (0: in this process, one case after the other) unless
    ``scheduler`` names a running one. ``build=False`` turns a missing database into an
    InputError naming the command that builds it.
    """
    settings, cases = load_sweep(path)
    out = Path(out)
    check_writable(out, "--out")
    table = {"title": settings["title"], "base": settings["base"], "local": settings["local"],
             "cases": [{"name": c.name, "values": dict(c.values)} for c in cases]}
    previous = out / "sweep.json"
    if previous.exists() and json.loads(previous.read_text()) != table:
        raise InputError("holds another sweep (sweep.json differs); use a new directory",
                         file=str(out))
    local = settings["local"]
    # into the cache; a refusal leaves out untouched
    build_databases((c.resolved for c in cases), local, quiet, build)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(previous, json.dumps(table, indent=2))
    args = [(json.dumps(unstructure(c.case)), str(out / c.name), local,
             f"{settings['file']} ({c.name})") for c in cases]
    summaries = _dispatch(args, workers, scheduler, quiet)
    atomic_write(out / "sweep.csv", sweep_table(settings, cases, summaries))
    return summaries


def _dispatch(args: list[tuple], workers: int, scheduler: str | None, quiet: bool) -> list[dict]:
    """Run the cases; the progress display counts finished cases and names the last one."""
    return dispatch(args, workers, scheduler, quiet, label="sweep cases",
                    describe=lambda a, s: f"{Path(a[1]).name} {s['status']}, "
                                          f"{s['iterations']} iterations")
