"""Ingrowth databases (docs/spec.md §4): local trajectories over a stress grid, in zarr.

Build one with :func:`build_database` (dask.distributed, resumable), look increments up
with :class:`DatabaseLookup` (vectorised over sites) or :class:`DirectLookup` (runs the
local simulation, to measure the database error), both :class:`IngrowthLookup`; a case
run gets its database from :func:`ensure_database` (built into a cache when missing).
See ``docs/database.md`` for the layout and the lookup method.
"""

from hipstab.database.build import BuildResult, build_database
from hipstab.database.cache import cache_dir, database_path, ensure_database
from hipstab.database.grid import StressGrid, TimeGrid
from hipstab.database.identity import identity
from hipstab.database.info import database_info
from hipstab.database.lookup import DatabaseLookup, DirectLookup, IncrementInfo, IngrowthLookup
from hipstab.database.store import STATUS_CODES

__all__ = [
    "BuildResult", "DatabaseLookup", "DirectLookup", "IncrementInfo", "IngrowthLookup",
    "STATUS_CODES", "StressGrid", "TimeGrid", "build_database", "cache_dir", "database_info",
    "database_path", "ensure_database", "identity",
]
