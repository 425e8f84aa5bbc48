"""A cohort file: published per-cent change of periprosthetic BMD per Gruen zone over time.

CSV with a header row; lines starting with ``#`` are comments (where the numbers come from).
Columns (docs/clinical.md):

- ``zone``: Gruen zone 1–7;
- ``months``: time after the operation (months, > 0), from the immediate post-operative scan;
- ``pct``: mean per-cent change of BMD in the zone (−100 … 1000);
- ``sd``: between-patient standard deviation of that change (per cent, > 0), or empty when
  the source gives none;
- ``n``: patients measured (integer ≥ 1), or empty;
- ``source``: the publication (not empty);
- optional ``pct_low``, ``pct_high``: where the source gives a range instead of a mean, its
  ends (``pct`` then its middle, ``pct_low`` ≤ ``pct`` ≤ ``pct_high``).

A bad row is one :class:`~hipstab.support.errors.InputError` naming file, row (the file's line
number), field and reason; nothing is read from a file with one.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import attrs
import numpy as np

from hipstab.support.errors import InputError

REQUIRED = ("zone", "months", "pct", "sd", "n", "source")
OPTIONAL = ("pct_low", "pct_high")
DEXA_PRECISION_PCT = {z: (9.0 if z == 7 else 4.0) for z in range(1, 8)}
"""DEXA precision per zone (%, coefficient of variation): 3–5 % (4 used), ≥ 9 % at the medial
neck (zone 7). Stands in for a point's uncertainty where the source gives neither sd nor a range."""


@attrs.frozen
class CohortPoint:
    """One published value: zone, months, mean per-cent change, its sd (None: not given),
    patients (None: not given), source, and the range it came from (None: a mean)."""

    zone: int
    months: float
    pct: float
    sd: float | None
    n: int | None
    source: str
    pct_range: tuple[float, float] | None = None

    @property
    def sigma(self) -> float:
        """Uncertainty (per cent) of the point as a weight of the fit: sd/√n of the mean when
        both are given (sd alone: sd), else half the range, else the zone's DEXA precision."""
        if self.sd is not None:
            return self.sd / math.sqrt(self.n) if self.n else self.sd
        if self.pct_range is not None and self.pct_range[1] > self.pct_range[0]:
            return 0.5 * (self.pct_range[1] - self.pct_range[0])
        return DEXA_PRECISION_PCT[self.zone]

    @property
    def sigma_basis(self) -> str:
        """What :attr:`sigma` is: ``sd/sqrt(n)``, ``sd``, ``half range`` or ``DEXA precision``."""
        if self.sd is not None:
            return "sd/sqrt(n)" if self.n else "sd"
        if self.pct_range is not None and self.pct_range[1] > self.pct_range[0]:
            return "half range"
        return "DEXA precision"


@attrs.frozen
class Cohort:
    """The points of one cohort file (``name``: the file's stem)."""

    name: str
    points: tuple[CohortPoint, ...]
    comments: tuple[str, ...] = ()

    def select(self, zones) -> Cohort:
        """The points of ``zones`` only (None: all)."""
        if not zones:
            return self
        return attrs.evolve(self, points=tuple(p for p in self.points if p.zone in set(zones)))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(zone, months, pct, sigma) arrays of the points."""
        p = self.points
        return (np.array([x.zone for x in p], int), np.array([x.months for x in p], float),
                np.array([x.pct for x in p], float), np.array([x.sigma for x in p], float))

    def by_months(self) -> dict[float, dict[str, float]]:
        """months → zone (text) → pct."""
        out: dict[float, dict[str, float]] = {}
        for x in self.points:
            out.setdefault(x.months, {})[str(x.zone)] = x.pct
        return dict(sorted(out.items()))

    @property
    def sources(self) -> list[str]:
        return list(dict.fromkeys(x.source for x in self.points))


def _number(text: str, kind, where, field: str, lo: float, hi: float, *, optional: bool = False):
    text = text.strip()
    if not text:
        if optional:
            return None
        raise InputError("required, but empty", file=where[0], field=f"row {where[1]}: {field}")
    try:
        value = kind(text)
    except ValueError:
        raise InputError(f"expected {'an integer' if kind is int else 'a number'}, got {text!r}",
                         file=where[0], field=f"row {where[1]}: {field}") from None
    if not (math.isfinite(value) and lo <= value <= hi):
        raise InputError(f"must lie in [{lo:g}, {hi:g}], got {text}", file=where[0],
                         field=f"row {where[1]}: {field}")
    return value


def read_cohort(path: str | Path) -> Cohort:
    """Read and check a cohort CSV (module docstring); InputError on the first bad row."""
    path = Path(path)
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {getattr(exc, 'strerror', None) or exc}", file=file) from None
    lines = text.splitlines()
    comments = tuple(ln.lstrip("#").strip() for ln in lines if ln.lstrip().startswith("#"))
    numbered = [(k + 1, ln) for k, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]
    if not numbered:
        raise InputError("no header row (zone,months,pct,sd,n,source)", file=file)
    rows = list(csv.reader([ln for _, ln in numbered]))
    header = [h.strip() for h in rows[0]]
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise InputError(f"header lacks column(s) {', '.join(missing)}", file=file,
                         field=f"row {numbered[0][0]}")
    extra = [c for c in header if c not in REQUIRED + OPTIONAL]
    if extra:
        raise InputError(f"unknown column(s) {', '.join(extra)} (known: "
                         f"{', '.join(REQUIRED + OPTIONAL)})", file=file, field=f"row {numbered[0][0]}")
    points, seen = [], {}
    for (line, _), cells in zip(numbered[1:], rows[1:]):
        where = (file, line)
        if len(cells) != len(header):
            raise InputError(f"{len(cells)} fields, the header has {len(header)}", file=file,
                             field=f"row {line}")
        v = dict(zip(header, cells))
        zone = _number(v["zone"], int, where, "zone", 1, 7)
        months = _number(v["months"], float, where, "months", 0.0, 1200.0)
        if months <= 0:
            raise InputError(f"must be > 0 (months after the operation), got {v['months'].strip()}",
                             file=file, field=f"row {line}: months")
        pct = _number(v["pct"], float, where, "pct", -100.0, 1000.0)
        sd = _number(v["sd"], float, where, "sd", 0.0, 1000.0, optional=True)
        if sd is not None and sd <= 0:
            raise InputError(f"must be > 0 or empty, got {v['sd'].strip()}", file=file, field=f"row {line}: sd")
        n = _number(v["n"], int, where, "n", 1, 10**7, optional=True)
        source = v["source"].strip()
        if not source:
            raise InputError("required, but empty (the publication)", file=file, field=f"row {line}: source")
        low = _number(v.get("pct_low", ""), float, where, "pct_low", -100.0, 1000.0, optional=True)
        high = _number(v.get("pct_high", ""), float, where, "pct_high", -100.0, 1000.0, optional=True)
        if (low is None) != (high is None):
            raise InputError("pct_low and pct_high go together", file=file,
                             field=f"row {line}: {'pct_high' if high is None else 'pct_low'}")
        if low is not None and not low <= pct <= high:
            raise InputError(f"must lie in [pct_low, pct_high] = [{low:g}, {high:g}], got {pct:g}",
                             file=file, field=f"row {line}: pct")
        key = (zone, months)
        if key in seen:
            raise InputError(f"zone {zone} at {months:g} months is also on row {seen[key]}",
                             file=file, field=f"row {line}: zone")
        seen[key] = line
        points.append(CohortPoint(zone, months, pct, sd, n, source,
                                  None if low is None else (low, high)))
    if not points:
        raise InputError("no data rows", file=file)
    return Cohort(path.stem, tuple(points), comments)
