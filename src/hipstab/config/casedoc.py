"""Generate ``docs/case-file.md``, the case-file reference, from the attrs classes.

Every key of every table, with its type, unit, default, allowed range and meaning, is read
from :mod:`hipstab.config.case` (field metadata and validators), and the plugin parameters
from the registry — so the reference cannot drift from the code:
``tests/unit/core/test_casedoc.py`` fails when the file is not what this module writes.
Regenerate it with::

    python -m hipstab.config.casedoc > docs/case-file.md
"""

from __future__ import annotations

import math
import sys
import typing
from pathlib import Path

import attrs

from hipstab.config import case as C
from hipstab.config.materials import Material
from hipstab.config.units import TIME

ROOT = Path(__file__).resolve().parents[3]  # the repository (src/hipstab/config/casedoc.py)
EXAMPLE = ROOT / "cases" / "examples" / "mixed_coating.toml"

TABLES = (("(top level)", C.Case, ("title",)), ("[global]", C.GlobalSection, None),
          ("[loads]", C.Loads, None), ("[interface]", C.InterfaceSection, None),
          ("[[interface.segments]]", C.SegmentSpec, None),
          ("[remodeling]", C.RemodelingSection, None), ("[run]", C.RunSection, None),
          ("[materials.NAME]", Material, None))
RENAMES = {"from_": "from", "global_": "global"}
EXTRA_DOCS = {"title": "the case's name, shown on every figure and in the summary"}
UNIT_TEXT = {"time": TIME, "mm/time": f"mm/{TIME}", "months/time": f"months/{TIME}", "1": "–", "": ""}


def _closure(fn) -> dict:
    code = getattr(fn, "__code__", None)
    if code is None or not fn.__closure__:
        return {}
    return {name: cell.cell_contents for name, cell in zip(code.co_freevars, fn.__closure__)}


def describe_range(validator) -> str:
    """Human text of what a field's validator accepts ("" if it checks nothing known)."""
    if validator is None:
        return ""
    inner = getattr(validator, "validator", None)  # attrs' optional(...)
    if inner is not None and type(validator).__name__ == "_OptionalValidator":
        text = describe_range(inner)
        return f"{text}, or absent" if text else "or absent"
    for name in ("_validators",):  # attrs' and_(...)
        if hasattr(validator, name):
            return "; ".join(t for t in (describe_range(v) for v in getattr(validator, name)) if t)
    cells = _closure(validator)
    if "check" in cells:  # case._named(check)
        return describe_range(cells["check"])
    if hasattr(validator, "bounds"):  # case._within(lo, hi): the physically plausible range
        lo, hi = validator.bounds
        return f"{'(' if cells.get('lo_open') else '['}{lo:g}, {hi:g}{')' if cells.get('hi_open') else ']'}"
    known = {"_nonneg": "≥ 0", "_positive": "> 0", "_fraction": "0 … 1",
             "_tau_cap_ok": "(0, 1000], or \"none\"",
             "_interference_ok": "≥ 0, or [[s_fraction, value], …] with increasing s in 0 … 1"}
    if validator.__name__ in known:
        return known[validator.__name__]
    if "choices" in cells:
        return "one of " + ", ".join(f'`"{c}"`' for c in cells["choices"])
    bounds = [(op, cells.get(k)) for k, op in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤"))]
    parts = [f"{op} {b:g}" for op, b in bounds if b is not None]
    return " and ".join(parts)


def _type_text(tp) -> str:
    if isinstance(tp, str):
        return tp
    origin = typing.get_origin(tp)
    if tp is float:
        return "number"
    if tp is int:
        return "integer"
    if tp is bool:
        return "true/false"
    if tp is str:
        return "string"
    if origin is dict:
        return "table"
    if origin is tuple:
        return "array of tables" if attrs.has(typing.get_args(tp)[0]) else "array"
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if args:
        return " or ".join(dict.fromkeys(_type_text(a) for a in args))
    return getattr(tp, "__name__", str(tp))


def _default_text(field) -> str:
    d = field.default
    if d is attrs.NOTHING:
        return "required"
    if isinstance(d, attrs.Factory):  # type: ignore[arg-type]
        d = d.factory()
        return "{}" if d == {} else repr(d)
    if d is None:
        return "absent"
    if isinstance(d, bool):
        return "true" if d else "false"
    if isinstance(d, float) and math.isinf(d):
        return "∞ (no limit)"
    if isinstance(d, str):
        return f'"{d}"'
    return f"{d!r}"


def _rows(cls, only=None) -> list[str]:
    hints = typing.get_type_hints(cls)
    rows = []
    for f in attrs.fields(cls):
        if only is not None and f.name not in only:
            continue
        if attrs.has(hints.get(f.name)) and f.name not in ("segments",):
            continue  # a sub-table: documented in its own section
        key = RENAMES.get(f.name, f.name)
        unit = UNIT_TEXT.get(f.metadata.get("unit", ""), f.metadata.get("unit", ""))
        doc = f.metadata.get("doc", EXTRA_DOCS.get(f.name, "")).replace("|", "\\|")
        rng = describe_range(f.validator).replace("|", "\\|")
        rows.append(f"| `{key}` | {_type_text(hints.get(f.name))} | {unit} | {_default_text(f)} | "
                    f"{rng} | {doc} |")
    return rows


def _plugin_rows() -> list[str]:
    from hipstab.registry import get_registry, model_parameters

    reg = get_registry()
    out = []
    for kind, table, where in (("local", reg.local_models, "`params = { … }` of a segment"),
                               ("global", reg.global_models, "`[global.params]`")):
        for name, cls in sorted(table.items()):
            out += ["", f"### {kind} model `{name}` ({where})", "",
                    "| key | unit | default | meaning |", "|---|---|---|---|"]
            for p in model_parameters(cls):
                unit = UNIT_TEXT.get(p["unit"], p["unit"])
                out.append(f"| `{p['name']}` | {unit} | {p['default']!r} | "
                           f"{str(p['doc']).replace('|', chr(92) + '|')} |")
    return out


def render() -> str:
    """The full text of docs/case-file.md."""
    lines = [
        "# Case file reference",
        "",
        "<!-- generated by `python -m hipstab.config.casedoc > docs/case-file.md`; "
        "tests/unit/core/test_casedoc.py checks it is current -->",
        "",
        "A case is a TOML file. Keys carry their unit in their name; unknown keys, wrong types "
        "(`\"2.5\"` for a number, `3.9` for an integer) and values outside the range below are "
        "errors naming the file and the key (`hipstab validate CASE.toml`, exit 2). Only "
        "`[global] model` and at least one `[[interface.segments]]` are required; everything "
        "else has the default shown.",
        "",
        f"Units: mm, N, MPa, N·mm; `–` = dimensionless. Remodeling time is in {TIME}, the unit "
        f"defined by the rate constant K of the remodeling law U = K·(S − S0±) (`rate_K`, "
        f"default 1 mm/{TIME}). Compression is negative; medial is x < 0.",
        "",
        "Dotted keys (`interface.segments.0.model`, `run.max_iterations`) address these keys in "
        "sweep files (`[parameters]`) and in `hipstab.override` / `hipstab.load_case(path, "
        "changes)`; list items by 0-based index.",
    ]
    for title, cls, only in TABLES:
        lines += ["", f"## {title}", ""]
        if cls.__doc__ and cls is not C.Case:
            lines += [cls.__doc__.strip().splitlines()[0], ""]
        if cls is C.SegmentSpec:
            lines += ["Segments cover the interface from 0 (proximal end) to 1 (distal end) on each "
                      "side, without gap or overlap (`to` > `from`); `model = \"smooth\"` is a polished surface "
                      "(no ingrowth, constant f = `coulomb_f`). A segment may also carry "
                      "`params = { … }`, the local model's parameters (below).", ""]
        if cls is Material:
            lines += ["Materials named in `implant_material` besides the built-in `steel`, "
                      "`titanium`, `bone`.", ""]
        lines += ["| key | type | unit | default | range | meaning |",
                  "|---|---|---|---|---|---|", *_rows(cls, only)]
    lines += ["", "## Plugin parameters", "",
              "Each plugin validates its own parameters (`hipstab plugins` lists the installed "
              "ones)."] + _plugin_rows()
    lines += ["", "## Example", "", f"`{EXAMPLE.relative_to(ROOT)}`:", "", "```toml",
              EXAMPLE.read_text(encoding="utf-8").rstrip(), "```", ""]
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    sys.stdout.write(render())
