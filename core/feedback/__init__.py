"""The local–global feedback scheduler (SPEC §6): ``run(case, out)`` and ``resume(out)``.

Modules: :mod:`.sites` (segments → interface sites, S_max, f_eff), :mod:`.loop` (one
iteration), :mod:`.state`, :mod:`.history` (zarr store, lock), :mod:`.lookups`
(database/direct increments), :mod:`.run` (driver, observers), :mod:`.metrics`,
:mod:`.summary`, :mod:`.plots`, :mod:`.vtu`.
"""

from .run import resume, run

__all__ = ["run", "resume"]
