"""The public Python API: the same operations as the ``hipstab`` command, on objects.

Example (docs/api.md has a longer one that tests/unit/core/test_api.py runs)::

    import hipstab
    case = hipstab.load_case("cases/examples/mixed_coating.toml",
                             {"interface.coulomb_f": 0.2, "run.max_iterations": 5})
    case.interface.coulomb_f, case.run.max_iterations   # (0.2, 5)

Functions
---------
:func:`load_case` (a TOML file, optionally with dotted-key overrides), :func:`override`
(dotted keys, the syntax of sweep files), :func:`analyze` (= ``hipstab analyze``),
:func:`run` (= ``hipstab run``), :func:`open_run` (a run directory as arrays with units).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import attrs
import numpy as np

from hipstab.config.case import Case

__all__ = ["load_case", "override", "analyze", "run", "resume", "open_run", "RunData"]


def override(case: Case, changes: Mapping[str, Any], file: str = "<override>") -> Case:
    """A copy of ``case`` with dotted keys changed, e.g. ``{"global.implant_material":
    "steel", "interface.segments.0.model": "bead"}`` (list items by 0-based index).

    The keys are those of the case file and of a sweep's ``[parameters]``; the result is
    checked like a case file (an :class:`~hipstab.support.errors.InputError` names the key).
    """
    import copy

    from hipstab.config.case import structure, unstructure
    from hipstab.runs.sweep import set_dotted

    data = copy.deepcopy(unstructure(case))
    for key, value in changes.items():
        set_dotted(data, key, value, file, field=key)
    return structure(data, file)


def load_case(path: str | Path, changes: Mapping[str, Any] | None = None) -> Case:
    """Read a case file (strictly typed, as ``hipstab validate``), then apply ``changes``
    (dotted keys, see :func:`override`)."""
    from hipstab.config.case import load_case as _load

    case = _load(path)
    return override(case, changes, f"{path} (overrides)") if changes else case


def analyze(case: Case, out: str | Path | None = None):
    """One global analysis (rest + peak, no remodeling): what ``hipstab analyze`` computes.

    Returns a :class:`~hipstab.feedback.case_analysis.CaseAnalysis`: ``.equilibrium``,
    ``.reason``, ``.interface`` (the columns of interface.csv as arrays), ``.units``,
    ``.result`` (the full global result). With ``out`` the same files as the CLI are written.
    """
    from hipstab.feedback.case_analysis import analyze_case

    analysis = analyze_case(case, "<api>")
    if out is not None:
        analysis.write(out)
    return analysis


def run(case: Case, out: str | Path, *, local: str | None = None, build: bool = True,
        quiet: bool = False) -> RunData:
    """Run the feedback loop into directory ``out`` (= ``hipstab run``); returns
    :func:`open_run` of it. ``local`` overrides ``[run] local``; ``build=False`` refuses
    to build a missing database; ``quiet`` hides the progress display (stderr)."""
    from hipstab.feedback import run as _run

    _run(case, out, local=local, build=build, quiet=quiet, file="<api>")
    return open_run(out)


def resume(out: str | Path, *, quiet: bool = False) -> RunData:
    """Continue a killed run (= ``hipstab resume``); returns :func:`open_run` of it."""
    from hipstab.feedback import resume as _resume

    _resume(out, quiet=quiet)
    return open_run(out)


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.flags.writeable = False
    return a


@attrs.frozen(eq=False)
class RunData:
    """A run directory read back: its case, summary and history as read-only arrays.

    ``time``/``dt`` (n,) in T (see ``time_unit``); ``sites[name]`` (n, m) per iteration and
    interface site, ``side``/``s`` per site; ``surfaces[name][field]`` (n, k[, 2]);
    ``scalars[name]`` (n,); ``units`` maps ``"sites.h"``, ``"scalars.time"``,
    ``"surfaces.U"``, … to their unit (also stored on every zarr array as ``unit``).
    """

    path: Path
    case: Case
    summary: dict
    status: str
    time_unit: str
    iterations: int
    time: np.ndarray
    dt: np.ndarray
    side: np.ndarray
    s: np.ndarray
    sites: dict[str, np.ndarray]
    surfaces: dict[str, dict[str, np.ndarray]]
    scalars: dict[str, np.ndarray]
    units: dict[str, str]

    def unit(self, key: str) -> str:
        """Unit of ``"sites.h"``, ``"scalars.dt"``, ``"surfaces.U"``, ``"time"`` …"""
        return self.units[key]


def open_run(out: str | Path) -> RunData:
    """Read a run directory (history.zarr, summary.json) into a :class:`RunData`."""
    import json

    from hipstab.config.case import structure
    from hipstab.support.errors import InputError
    from hipstab.feedback.history import SURFACE_FIELDS, History, scalar_names, site_fields
    from hipstab.feedback.run import HISTORY
    from hipstab.config.units import SCALAR_UNITS, SITE_UNITS, SURFACE_UNITS, TIME

    out = Path(out)
    if not (out / HISTORY).exists():
        raise InputError(f"no {HISTORY}: not a run directory", file=str(out))
    history = History.open(out / HISTORY, mode="r")
    a = history.attrs
    n = history.n_committed
    summary_path = out / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    site_names, scalars = site_fields(history.dim), scalar_names(history.dim)   # 3-D: z, volumes
    units = {f"sites.{k}": SITE_UNITS[k] for k in site_names}
    units.update({f"scalars.{k}": SCALAR_UNITS[k] for k in scalars})
    units.update({f"surfaces.{k}": SURFACE_UNITS[k] for k in SURFACE_FIELDS})
    units.update(time=TIME, dt=TIME, s="1")
    return RunData(
        path=out, case=structure(json.loads(a["case_json"]), str(out / HISTORY)),
        summary=summary, status=a.get("final_status", "running"),
        time_unit=a.get("time_unit", summary.get("time_unit", TIME)), iterations=n,
        time=_frozen(history.scalar("time")), dt=_frozen(history.scalar("dt")),
        side=_frozen(np.asarray(a["site_side"])), s=_frozen(np.asarray(a["site_s"], float)),
        sites={k: _frozen(history.site(k)) for k in site_names},
        surfaces={name: {f: _frozen(history.surface(name, f)) for f in SURFACE_FIELDS}
                  for name in a.get("surfaces", {})},
        scalars={k: _frozen(history.scalar(k)) for k in scalars}, units=units)
