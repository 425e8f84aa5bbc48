"""Databases opened once per process: the lookup of a store that has not changed since.

A dask worker runs many ensemble members, each of which would find its database in the cache
(:func:`~hipstab.database.cache.ensure_database`: the completeness and identity checks) and
load it (:meth:`~hipstab.database.lookup.DatabaseLookup.open`) again — 0.3 s a member on the
quick-start case's 5 MPa database, against 1.9 s of its global analyses and lookups.
:func:`reopened` hands back the lookup loaded before if the store is unchanged: the same
directory, ``zarr.json`` and ``done`` chunk files (inode and modification time each; every
rebuild or repair of a chunk rewrites its ``done`` chunk last, and a rebuild from scratch makes
a new directory). A lookup is read-only, so one object serves every run of the process.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from pathlib import Path

from hipstab.database.lookup import DatabaseLookup

__all__ = ["open_lookup", "reopened", "MAX_OPEN"]

MAX_OPEN = 8
"""Lookups kept per process (least recently used dropped first)."""

_OPENED: OrderedDict[str, tuple[tuple, DatabaseLookup]] = OrderedDict()


def _signature(path: Path) -> tuple | None:
    """(inode, mtime) of the store directory, its zarr.json and every ``done`` chunk file;
    None if the store is not there."""
    try:
        parts = [(str(p), p.stat().st_ino, p.stat().st_mtime_ns) for p in (path, path / "zarr.json")]
        for top, _, names in os.walk(path / "done"):
            for n in names:
                st = os.stat(os.path.join(top, n))
                parts.append((os.path.join(top, n), st.st_ino, st.st_mtime_ns))
    except OSError:
        return None
    return tuple(sorted(parts))


def reopened(path: Path | str) -> DatabaseLookup | None:
    """The lookup :func:`open_lookup` loaded from ``path`` in this process, if the store has
    not changed since; else None."""
    key = str(Path(path).resolve())
    hit = _OPENED.get(key)
    if hit is None or hit[0] != _signature(Path(key)):
        return None
    _OPENED.move_to_end(key)
    return hit[1]


def open_lookup(path: Path | str) -> DatabaseLookup:
    """:meth:`DatabaseLookup.open` of ``path`` (its checks: complete, undamaged), kept for
    :func:`reopened`."""
    key = str(Path(path).resolve())
    signature = _signature(Path(key))
    lookup = DatabaseLookup.open(path)
    _OPENED[key] = (signature, lookup)
    _OPENED.move_to_end(key)
    while len(_OPENED) > MAX_OPEN:
        _OPENED.popitem(last=False)
    return lookup
