"""Which ingrowth databases a case uses: one per (local model, wall) of its coated segments.

Shared by ``hipstab db path`` (before a run), the run (recorded in its history and printed
in its summary) and sweeps (databases built first, once each).
"""

from __future__ import annotations

from pathlib import Path

from hipstab.config.resolve import ResolvedCase, local_settings
from hipstab.database.cache import database_path


def case_databases(resolved: ResolvedCase, local: str | None = None) -> list[dict]:
    """One entry per distinct database of ``resolved``: plugin, wall, step, settings, model,
    path (in the cache) and the indices of the segments that use it.

    Empty when the case runs in direct mode (``local`` overrides ``case.run.local``).
    """
    case = resolved.case
    if (local or case.run.local) != "database":
        return []
    settings = local_settings(case)
    step = case.run.database_step_MPa
    found: dict[tuple, dict] = {}
    for seg in resolved.segments:
        if seg.model is None:
            continue
        key = (repr(seg.model), seg.spec.wall)
        if key not in found:
            found[key] = {"plugin": seg.model.name, "wall": seg.spec.wall, "step_MPa": step,
                          "model": seg.model, "settings": settings,
                          "path": Path(database_path(seg.model, seg.spec.wall, settings, step)),
                          "segments": []}
        found[key]["segments"].append(seg.index)
    return list(found.values())


def database_records(resolved: ResolvedCase, local: str | None = None) -> list[dict]:
    """JSON-able :func:`case_databases` (plugin, wall, step_MPa, path, segments)."""
    return [{k: (str(v) if k == "path" else v) for k, v in d.items()
             if k not in ("model", "settings")} for d in case_databases(resolved, local)]
