"""What the database cache holds (``hipstab db list``) and which databases a case uses
(``hipstab db path``).

Each entry is read from the store's identity attributes and its ``done`` mask only, so
listing a cache of many databases is quick; ``hipstab db info PATH`` is the full check.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hipstab.support.errors import InputError

from .cache import cache_dir, is_complete
from .store import disk_size, open_store, read_done


def _changed_parameters(plugin: str | None, parameters: dict) -> dict:
    """The parameters that differ from the plugin's defaults (all of them if unknown)."""
    try:
        from hipstab.registry import get_registry

        default = get_registry().local_model(plugin)()
    except Exception:  # plugin not installed here: show everything stored
        return dict(parameters or {})
    return {k: v for k, v in (parameters or {}).items()
            if getattr(default, k, object()) != v}


def _changed_settings(a: dict) -> dict:
    """Remodeling law, material and local settings that differ from the defaults."""
    import attrs

    from .build import default_settings

    base = default_settings()
    out = {}
    for key, default in (("law", attrs.asdict(base.law)), ("material", attrs.asdict(base.material))):
        for k, v in (a.get(key) or {}).items():
            if default.get(k, v) != v:
                out[k] = v
    flat = {f.name: getattr(base, f.name) for f in attrs.fields(type(base))
            if f.name not in ("law", "material")}
    for k, v in (a.get("settings") or {}).items():
        if k in flat and flat[k] != v:
            out[k] = v
    return out


def describe_store(path: Path) -> dict[str, Any]:
    """plugin, wall, step, the parameters (model, law, material, local settings) that differ
    from the defaults, completeness, size, created, path."""
    entry: dict[str, Any] = {"path": str(path), "size_bytes": disk_size(path)}
    try:
        root = open_store(path)
        a = root.attrs.asdict()
        done, problems = read_done(root, path)
    except InputError as exc:
        entry.update(plugin=None, wall=None, step_MPa=None, parameters={}, complete=False,
                     done_fraction=0.0, created=None, problem=exc.reason)
        return entry
    grid = a.get("grid", {})
    entry.update(plugin=a.get("plugin"), wall=a.get("wall"), step_MPa=grid.get("step_MPa"),
                 parameters={**_changed_parameters(a.get("plugin"), a.get("parameters", {})),
                             **_changed_settings(a)},
                 law=a.get("law", {}), mesh_plan=a.get("mesh_plan"),
                 complete=bool(done.all()) and not problems,
                 done_fraction=float(done.mean()) if done.size else 0.0,
                 created=a.get("created"), problem="; ".join(problems))
    return entry


def list_databases(root: Path | None = None) -> list[dict[str, Any]]:
    """One :func:`describe_store` entry per ``*.zarr`` in the cache (sorted by name)."""
    root = cache_dir() if root is None else Path(root)
    if not root.is_dir():
        return []
    return [describe_store(p) for p in sorted(root.glob("*.zarr")) if p.is_dir()]


def human_size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n} B"


def format_table(entries: list[dict], root: Path) -> str:
    """The text ``hipstab db list`` prints."""
    if not entries:
        return f"no databases in {root}"
    rows = [("plugin", "wall", "step", "parameters", "complete", "size", "path")]
    for e in entries:
        params = ", ".join(f"{k}={v}" for k, v in e.get("parameters", {}).items()) or "defaults"
        state = "yes" if e["complete"] else f"no ({100 * e['done_fraction']:.0f}% done)"
        if e.get("problem"):
            state += " damaged"
        step = f"{e['step_MPa']:g} MPa" if e.get("step_MPa") is not None else "?"
        rows.append((str(e.get("plugin")), str(e.get("wall")), step, params, state,
                     human_size(e["size_bytes"]), Path(e["path"]).name))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r[:-1], widths)) + "  " + r[-1] for r in rows]
    return "\n".join([f"cache: {root}", *lines])


def case_database_paths(case_path: Path, local: str | None = None) -> list[dict[str, Any]]:
    """The databases the case at ``case_path`` uses, with their state in the cache and,
    when not complete, the command that builds them."""
    from hipstab.config.case import load_case
    from hipstab.database.for_case import case_databases
    from hipstab.config.resolve import resolve

    from .cache import build_command

    case = load_case(case_path)
    out = []
    for db in case_databases(resolve(case, str(case_path)), local):
        path = db["path"]
        state = "complete" if is_complete(path) else ("unfinished" if path.exists() else "missing")
        entry = {"plugin": db["plugin"], "wall": db["wall"], "step_MPa": db["step_MPa"],
                 "segments": db["segments"], "state": state, "path": str(path)}
        if state != "complete":
            entry["build"] = build_command(db["model"], db["wall"], db["settings"],
                                           db["step_MPa"], path)
        out.append(entry)
    return out
