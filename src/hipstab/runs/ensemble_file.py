"""The ensemble file: a base case, a sampler, distributions over dotted case keys, an optional
paired comparison — read and turned into member cases, every one checked before anything runs.

::

    title = "Table 7 case 1 over the unknown inputs"   # optional
    base = "../table7/case1.toml"        # relative to this file, as in a sweep file
    local = "database"                   # optional: database | direct (else the base's)
    times = [0, 500, 1000, 2000, 3000]   # optional: the common remodeling-time grid

    [overrides]                          # optional: fixed dotted keys of every member
    "run.max_time" = 3000.0

    [sample]
    method = "sobol"                     # sobol | lhs | random | saltelli
    n = 64
    seed = 1

    [distributions]                      # dotted case keys → distributions (sampling.py)
    "interface.interference_mm" = { dist = "uniform", low = 0.005, high = 0.02 }
    "materials.bone.E_MPa" = { dist = "normal", mean = 18000, sd = 2000 }

    [members]                            # optional
    figures = false                      # PNG plots and vtu/ of every member (default false)
    capacity_every = 0                   # λ* at the first and last iteration (the default)

    [compare]                            # optional: design B on the same samples
    labels = ["screws", "beads"]         # names of A (the base) and B
    base = "../table7/case2.toml"        # B's base case, or:
    overrides = { "interface.segments.0.model" = "bead" }   # B = A's base with these keys

A key under ``materials.<name>`` of a built-in material (``bone``, ``titanium``, …) that the
base case does not define starts from the built-in values. A sampled value for a key whose
base value is an integer is rounded to the nearest integer.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
from pathlib import Path
from typing import Any

import attrs

from hipstab.config.case import Case, _clip, load_case, read_text, structure, unstructure
from hipstab.config.materials import BUILTIN_MATERIALS
from hipstab.support.errors import InputError

from .sampling import Distribution, n_members, parse_distribution, unit_samples
from .sweep import set_dotted

__all__ = ["Ensemble", "Member", "load_ensemble", "member_case_toml", "ENSEMBLE_KEYS"]

ENSEMBLE_KEYS = ("title", "base", "local", "times", "overrides", "sample", "distributions",
                 "members", "compare")
"""Top-level keys of an ensemble file."""
SAMPLE_KEYS = ("method", "n", "seed")
MEMBERS_KEYS = ("figures", "capacity_every")
COMPARE_KEYS = ("labels", "base", "overrides")
DEFAULT_LABELS = ("A", "B")


@attrs.frozen
class Member:
    """One member: its directory name, sampled inputs, its case (and design B's, with a
    comparison) and their resolutions."""

    name: str
    inputs: tuple[tuple[str, Any], ...]
    case: Case
    resolved: Any = attrs.field(eq=False, repr=False)
    case_b: Case | None = None
    resolved_b: Any = attrs.field(default=None, eq=False, repr=False)


@attrs.frozen
class Ensemble:
    """A read ensemble file: settings, distributions and every member."""

    file: str
    title: str
    base: str
    local: str | None
    method: str
    n: int
    seed: int
    distributions: tuple[Distribution, ...]
    members: tuple[Member, ...]
    times: tuple[float, ...] | None
    figures: bool
    capacity_every: int
    labels: tuple[str, str] | None

    @property
    def keys(self) -> list[str]:
        return [d.key for d in self.distributions]

    def plan(self) -> dict[str, Any]:
        """The JSON-able identity of the ensemble (``DIR/ensemble-plan.json``): what a re-run
        must agree on, and what ``hipstab report`` needs to collect the results again."""
        return {"title": self.title, "file": self.file, "base": self.base, "local": self.local,
                "method": self.method, "n": self.n, "seed": self.seed,
                "distributions": [{"key": d.key, "dist": d.describe()} for d in self.distributions],
                "times": list(self.times) if self.times is not None else None,
                "max_time": _max_time(self.members[0].case),
                "labels": list(self.labels) if self.labels else None,
                "cases_sha256": self.cases_digest(),
                "members": [{"name": m.name, "inputs": dict(m.inputs)} for m in self.members]}

    def cases_digest(self) -> str:
        """SHA-256 of every member's case (A and B): another base, override or comparison
        is another ensemble, even with the same samples."""
        cases = [[unstructure(m.case), unstructure(m.case_b) if m.case_b else None]
                 for m in self.members]
        return hashlib.sha256(json.dumps(cases, sort_keys=True).encode()).hexdigest()


def _max_time(case: Case) -> float | None:
    t = case.run.max_time
    return float(t) if math.isfinite(t) else None


def _read(path: Path) -> dict:
    try:
        return tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", file=str(path)) from None


def _table(raw: dict, name: str, keys: tuple[str, ...], file: str, required: bool) -> dict:
    value = raw.get(name)
    if value is None and not required:
        return {}
    if not isinstance(value, dict):
        raise InputError("required: a table" if value is None else "must be a table", file=file,
                         field=name)
    for key in value:
        if key not in keys:
            raise InputError(f"unknown key (expected one of {', '.join(keys)})", file=file,
                             field=f"{name}.{key}")
    return value


def _base(path: Path, value: Any, file: str, field: str) -> tuple[Path, dict]:
    if not isinstance(value, str):
        raise InputError("required: a case file (a string path)", file=file, field=field)
    base = (path.parent / value).resolve()
    if not base.is_file():
        raise InputError(f"base case not found: {base}", file=file, field=field)
    return base, unstructure(load_case(base))


def _get(data: Any, key: str) -> Any:
    """The value at dotted ``key`` of ``data`` (None where there is none)."""
    for part in key.split("."):
        if isinstance(data, list) and part.isdigit() and int(part) < len(data):
            data = data[int(part)]
        elif isinstance(data, dict) and part in data:
            data = data[part]
        else:
            return None
    return data


def _seed_material(data: dict, key: str) -> None:
    """A ``materials.<name>.…`` key of a built-in material the case does not define: start it
    from the built-in values."""
    parts = key.split(".")
    if len(parts) >= 3 and parts[0] == "materials" and parts[1] in BUILTIN_MATERIALS:
        mats = data.setdefault("materials", {})
        if parts[1] not in mats:
            mats[parts[1]] = attrs.asdict(BUILTIN_MATERIALS[parts[1]])


def _apply(data: dict, key: str, value: Any, file: str, field: str) -> None:
    _seed_material(data, key)
    now = _get(data, key)
    if isinstance(now, int) and not isinstance(now, bool) and isinstance(value, float):
        value = int(round(value))
    set_dotted(data, key, value, file, field)


def _times(raw: dict, file: str) -> tuple[float, ...] | None:
    t = raw.get("times")
    if t is None:
        return None
    ok = (isinstance(t, list) and t and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                            and math.isfinite(x) and x >= 0 for x in t))
    if not ok or any(b <= a for a, b in zip(t, t[1:])):
        raise InputError("must be a non-empty, increasing list of remodeling times ≥ 0",
                         file=file, field="times")
    return tuple(float(x) for x in t)


def load_ensemble(path: str | Path) -> Ensemble:
    """The :class:`Ensemble` of file ``path``; every member (and design B) structured and
    resolved before anything runs.

    Raises
    ------
    InputError
        One line naming the file (and member) and the key: an unknown key, a bad sampler,
        distribution or comparison, a key the base case does not have, a value it refuses.
    """
    from hipstab.config.resolve import resolve

    path = Path(path)
    file = str(path)
    raw = _read(path)
    for key in raw:
        if key not in ENSEMBLE_KEYS:
            raise InputError(f"unknown key (expected one of {', '.join(ENSEMBLE_KEYS)})",
                             file=file, field=key)
    local = raw.get("local")
    if local not in (None, "database", "direct"):
        raise InputError(f"must be 'database' or 'direct', got {_clip(local)}", file=file,
                         field="local")
    title = raw.get("title", "")
    if not isinstance(title, str):
        raise InputError("must be a string", file=file, field="title")
    base_path, base = _base(path, raw.get("base"), file, "base")
    fixed = raw.get("overrides", {})
    if not isinstance(fixed, dict):
        raise InputError("must be a table of dotted case keys → values", file=file,
                         field="overrides")
    for key, value in fixed.items():
        _apply(base, key, value, file, f"overrides.{key}")
    sample = _table(raw, "sample", SAMPLE_KEYS, file, required=True)
    method, n, seed = sample.get("method", "sobol"), sample.get("n"), sample.get("seed", 0)
    dist_table = raw.get("distributions")
    if not isinstance(dist_table, dict) or not dist_table:
        raise InputError("required: a table of dotted case keys → distributions", file=file,
                         field="distributions")
    dists = tuple(parse_distribution(k, v, file) for k, v in dist_table.items())
    members_opt = _table(raw, "members", MEMBERS_KEYS, file, required=False)
    figures = members_opt.get("figures", False)
    if not isinstance(figures, bool):
        raise InputError("must be true or false", file=file, field="members.figures")
    every = members_opt.get("capacity_every", 0)
    if isinstance(every, bool) or not isinstance(every, int) or every < -1:
        raise InputError("must be an integer ≥ -1 (0: first and last iteration; -1: never)",
                         file=file, field="members.capacity_every")
    compare = _table(raw, "compare", COMPARE_KEYS, file, required=False)
    labels, base_b = _compare(path, compare, base, file, fixed)
    for key in compare.get("overrides") or {}:
        if key in dist_table:
            raise InputError("is also sampled in [distributions]: B would not differ there",
                             file=file, field=f"compare.overrides.{key}")
    u = unit_samples(method, n, len(dists), seed, file)
    assert len(u) == n_members(method, n, len(dists))
    columns = [d.ppf(u[:, j]) for j, d in enumerate(dists)]
    width = max(3, len(str(len(u) - 1)))
    members = []
    for k in range(len(u)):
        inputs = tuple((d.key, columns[j][k]) for j, d in enumerate(dists))
        name = f"{k:0{width}d}"
        label = f"{file} (member {name}: " + ", ".join(f"{key}={v!r}" for key, v in inputs) + ")"
        case = _member_case(base, inputs, local, every, file, label)
        case_b = resolved_b = None
        if base_b is not None:
            label_b = f"{file} (member {name}, design {labels[1]})"
            case_b = _member_case(base_b, inputs, local, every, file, label_b)
            resolved_b = resolve(case_b, label_b)
        members.append(Member(name, inputs, case, resolve(case, label), case_b, resolved_b))
    return Ensemble(file=file, title=title, base=str(base_path), local=local, method=method,
                    n=n, seed=seed, distributions=dists, members=tuple(members),
                    times=_times(raw, file), figures=figures, capacity_every=every,
                    labels=labels)


def _member_case(base: dict, inputs, local: str | None, every: int, file: str, label: str) -> Case:
    data = copy.deepcopy(base)
    for key, value in inputs:
        _apply(data, key, value, file, f"distributions.{key}")
    data.setdefault("run", {})["capacity_every"] = every
    if local is not None:
        data["run"]["local"] = local
    return structure(data, label)


def _compare(path: Path, compare: dict, base: dict, file: str, fixed: dict):
    """(labels, design B's base data) of a ``[compare]`` table (B's own base with the
    ensemble's ``fixed`` overrides, or A's base with ``compare.overrides``); (None, None)
    without one."""
    if not compare:
        return None, None
    labels = compare.get("labels", list(DEFAULT_LABELS))
    if (not isinstance(labels, list) or len(labels) != 2
            or not all(isinstance(x, str) and x for x in labels) or labels[0] == labels[1]):
        raise InputError("must be two different names [A, B]", file=file, field="compare.labels")
    has_base, has_over = "base" in compare, "overrides" in compare
    if has_base == has_over:
        raise InputError("give either base (B's case file) or overrides (dotted keys → values)",
                         file=file, field="compare")
    if has_base:
        data = _base(path, compare["base"], file, "compare.base")[1]
        for key, value in fixed.items():
            _apply(data, key, value, file, f"overrides.{key}")
        return tuple(labels), data
    over = compare["overrides"]
    if not isinstance(over, dict) or not over:
        raise InputError("must be a non-empty table of dotted case keys → values", file=file,
                         field="compare.overrides")
    data = copy.deepcopy(base)
    for key, value in over.items():
        _apply(data, key, value, file, f"compare.overrides.{key}")
    return tuple(labels), data


def member_case_toml(case: Case) -> str:
    """The TOML text of a member's case (``members/<k>/case.toml``): ``hipstab run`` on it
    gives the member's result."""
    import tomli_w

    return tomli_w.dumps(unstructure(case))
