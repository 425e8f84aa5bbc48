"""What a database depends on, as JSON attributes, and the check that a store fits a case.

Everything that changes a stored trajectory is pinned down: the plugin (name, version,
parameters), the wall condition, the local settings (remodeling law, bone material, mesh
plan, sampling depth, step and tolerance controls), the hipstab code version and the
grid. ``created`` is recorded but never compared.

>>> a = {"plugin": "screw", "wall": "roller"}
>>> first_difference(a, {"plugin": "screw", "wall": "fixed"})
('wall', "'roller'", "'fixed'")
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import json
import math
import sys
from pathlib import Path
from typing import Any

import attrs

from hipstab.version import __version__
from hipstab.database.grid import StressGrid, TimeGrid
from hipstab.support.errors import InputError

FORMAT = "hipstab-ingrowth-db"
FORMAT_VERSION = 1

IDENTITY_KEYS = ("format", "format_version", "plugin", "plugin_version", "parameters", "wall",
                 "material", "law", "mesh_plan", "sampling_depth_mm", "settings", "code_version",
                 "grid")
"""Attributes that must agree between a store and the case (or build) that uses it."""

REUSE_KEYS = IDENTITY_KEYS + ("code_fingerprint", "simulate")
"""What a cached or resumed store must also agree on: the code that computed it
(``simulate`` is recorded only for an injected trajectory function)."""


def jsonable(value: Any) -> Any:
    """``value`` as plain JSON data (attrs → dict, tuples → lists, inf/nan → strings)."""
    if attrs.has(type(value)):
        return {f.name: jsonable(getattr(value, f.name)) for f in attrs.fields(type(value))}
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if hasattr(value, "item"):  # numpy scalar
        return jsonable(value.item())
    if callable(value):
        return f"{getattr(value, '__module__', '?')}.{getattr(value, '__qualname__', repr(value))}"
    return repr(value)


def identity(model, wall: str, settings, grid: StressGrid, times: TimeGrid,
             chunk_y: int) -> dict[str, Any]:
    """The identity attributes of the database for this model, wall, settings and grid."""
    return jsonable({
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "plugin": model.name,
        "plugin_version": str(model.version),
        "parameters": attrs.asdict(model),
        "wall": wall,
        # the settings docs/spec.md names, repeated at the top for readers of the attributes
        "material": settings.material,
        "law": settings.law,
        "mesh_plan": settings.plan,
        "sampling_depth_mm": settings.sampling_depth_mm,
        "settings": settings,
        "code_version": __version__,
        "grid": {
            "sigma_min_MPa": grid.sigma_min, "sigma_max_MPa": grid.sigma_max,
            "step_MPa": grid.step, "n_sigma": grid.n,
            "h_init_mm": list(model.initial_ingrowths),
            "time": {"kind": "0 + geometric", "t_min": times.t_min, "t_max": times.t_max,
                     "n_geometric": times.n_geometric},
            "chunk_sigma_y": chunk_y,
        },
    })


PHYSICS_MODULES = ("hipstab.local", "hipstab.engines.bem", "hipstab.science.remodeling", "hipstab.config.materials", "hipstab.science.stimuli",
                   "hipstab.protocols", "hipstab.science.friction")


def code_fingerprint(model, simulate=None) -> str:
    """Hash of the source of the local physics a build runs: the package of the model class,
    :data:`PHYSICS_MODULES` and the module of an injected trajectory function ``simulate``.

    Part of the cache key and of every reuse check (:data:`REUSE_KEYS`): a store computed by
    other code is never reused or resumed; ``code_version`` alone does not change with
    every edit.
    """
    files: set[Path] = set()
    simulate = inspect.unwrap(simulate) if simulate is not None else None
    for obj in (type(model), simulate):
        module = sys.modules.get(getattr(obj, "__module__", None) or "")
        if obj is not None and getattr(module, "__file__", None):
            files |= set(Path(module.__file__).parent.glob("*.py"))
    for name in PHYSICS_MODULES:
        try:
            path = Path(importlib.import_module(name).__file__)
        except ImportError:
            continue
        files |= set(path.parent.glob("*.py")) if path.name == "__init__.py" else {path}
    h = hashlib.sha256()
    for f in sorted(files):
        h.update(f"{f.parent.name}/{f.name}\n".encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def build_identity(model, wall: str, settings, grid: StressGrid, times: TimeGrid, chunk_y: int,
                   simulate=None) -> dict[str, Any]:
    """:func:`identity` plus what a build records about its code: ``code_fingerprint``,
    ``settings_type`` and, for an injected trajectory function, ``simulate`` (its name)."""
    ident = identity(model, wall, settings, grid, times, chunk_y)
    ident["code_fingerprint"] = code_fingerprint(model, simulate)
    ident["settings_type"] = jsonable(type(settings))
    if simulate is not None:  # a wrapper (``__wrapped__``) counts as the function it wraps
        ident["simulate"] = jsonable(inspect.unwrap(simulate))
    return ident


def digest(ident: dict[str, Any]) -> str:
    """A short stable hash of the identity attributes and the code fingerprint (names cache
    entries: other code, another entry)."""
    text = json.dumps({k: ident[k] for k in REUSE_KEYS if k in ident}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def first_difference(have: Any, want: Any, prefix: str = "") -> tuple[str, str, str] | None:
    """The first (dotted key, stored value, expected value) where two JSON trees differ."""
    if isinstance(have, dict) and isinstance(want, dict):
        for key in sorted(set(have) | set(want)):
            name = f"{prefix}.{key}" if prefix else key
            if key not in have:
                return name, "missing", repr(want[key])
            if key not in want:
                return name, repr(have[key]), "missing"
            found = first_difference(have[key], want[key], name)
            if found:
                return found
        return None
    if have != want:
        return prefix, repr(have), repr(want)
    return None


def check_matches(stored: dict[str, Any], expected: dict[str, Any], path: str,
                  keys: tuple[str, ...] = IDENTITY_KEYS) -> None:
    """Raise :class:`InputError` naming the first attribute where ``stored`` differs."""
    diff = first_difference({k: stored.get(k, "missing") for k in keys},
                            {k: expected.get(k, "missing") for k in keys})
    if diff:
        key, have, want = diff
        raise InputError(f"database built for {key} = {have}, the case needs {want}",
                         file=str(path), field=key)
