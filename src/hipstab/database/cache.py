"""Databases built on demand into a cache directory, named by a hash of their identity.

The directory is ``$HIPSTAB_CACHE`` if set, else ``~/.cache/hipstab/db``. A case run that
needs a database calls :func:`ensure_database`; with ``build=False`` (``--no-build``) a
missing or unfinished one is an :class:`InputError` that names the command to build it.

The hash covers the code fingerprint (:func:`~hipstab.database.identity.code_fingerprint`),
so an edit of a plugin or of the local physics gives a new cache entry; a cached store is
reused only if its stored attributes agree on every
:data:`~hipstab.database.identity.REUSE_KEYS` key. A store built by other code is never
used: it is rebuilt, or (``build=False``) refused with the first difference and the
rebuild command.

Many users of one cache: a build holds ``<name>.zarr.lock`` (:func:`build_lock`), so two
processes that need the same missing database build it once and both use it; a store
counts as there only when every chunk is done (:func:`is_complete`: a reader never takes a
half-built one), and a complete store is opened read-only, so a read-only cache directory
is used as it is.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import sys
from collections.abc import Iterator
from pathlib import Path

import attrs

from hipstab.database.build import CHUNK_SIGMA_Y, build_database, default_settings, default_simulate
from hipstab.database.grid import StressGrid, TimeGrid
from hipstab.database.identity import IDENTITY_KEYS, REUSE_KEYS, build_identity, digest, first_difference
from hipstab.database.store import open_store, read_done
from hipstab.support.errors import InputError
from hipstab.support.locking import LockFile, LockTimeout


def cache_dir() -> Path:
    """Where cached databases live."""
    env = os.environ.get("HIPSTAB_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "hipstab" / "db"


def _injected(simulate):
    return None if simulate is None or simulate is default_simulate() else simulate


def cache_identity(model, wall: str, settings, step: float = 1.0, times: TimeGrid = TimeGrid(),
                   simulate=None) -> dict:
    """The identity (code fingerprint included) a cached database of these arguments has."""
    grid = StressGrid(step=step)
    return build_identity(model, wall, settings, grid, times, min(CHUNK_SIGMA_Y, grid.n),
                          _injected(simulate))


def _prefix(model, wall: str, step: float) -> str:
    return f"{model.name}-{wall}-{f'{StressGrid(step=step).step:g}'.replace('.', 'p')}MPa-"


def database_path(model, wall: str, settings, step: float = 1.0,
                  times: TimeGrid = TimeGrid(), root: Path | None = None,
                  simulate=None) -> Path:
    """The cache path of the database for this model, wall, settings, grid step and code."""
    ident = cache_identity(model, wall, settings, step, times, simulate)
    return (root or cache_dir()) / f"{_prefix(model, wall, step)}{digest(ident)}.zarr"


def stored_difference(path: Path, ident: dict) -> tuple[str, str, str] | None:
    """First (key, stored, expected) where the store at ``path`` differs on :data:`REUSE_KEYS`."""
    stored = open_store(path).attrs.asdict()
    return first_difference({k: stored.get(k, "missing") for k in REUSE_KEYS},
                            {k: ident.get(k, "missing") for k in REUSE_KEYS})


def _stale_entries(model, wall: str, step: float, ident: dict, root: Path):
    """Complete cache entries for the same model, wall and step built by other code:
    (path, first difference) pairs, the code being the only difference."""
    out = []
    for other in sorted(root.glob(f"{_prefix(model, wall, step)}*.zarr")):
        try:
            if not is_complete(other):
                continue
            diff = stored_difference(other, ident)
            stored = open_store(other).attrs.asdict()
        except InputError:
            continue
        same_physics = first_difference({k: stored.get(k) for k in IDENTITY_KEYS},
                                        {k: ident.get(k) for k in IDENTITY_KEYS}) is None
        if diff and same_physics:
            out.append((other, diff))
    return out


def build_command(model, wall: str, settings, step: float, out: Path) -> str:
    """The ``hipstab db build`` command line that builds this database at ``out``."""
    words = ["hipstab", "db", "build", model.name, "--step", f"{step:g}", "--wall", wall]
    defaults = type(model)()
    for f in attrs.fields(type(model)):
        if f.init and getattr(model, f.name) != getattr(defaults, f.name):
            words += ["--param", f"{f.name}={getattr(model, f.name)!r}"]
    base = default_settings()
    for f in attrs.fields(type(base.law)):
        if getattr(settings.law, f.name) != getattr(base.law, f.name):
            words += ["--law", f"{f.name}={getattr(settings.law, f.name)!r}"]
    for f in attrs.fields(type(base.material)):
        if getattr(settings.material, f.name) != getattr(base.material, f.name):
            words += ["--bone", f"{f.name}={getattr(settings.material, f.name)!r}"]
    for f in attrs.fields(type(base)):
        if f.name in ("law", "material"):
            continue
        value = getattr(settings, f.name)
        if value != getattr(base, f.name):
            words += ["--plan", value] if f.name == "plan" else ["--setting", f"{f.name}={value!r}"]
    return shlex.join(words + ["--out", str(out)])


def is_complete(path: Path) -> bool:
    """True if ``path`` holds a database whose every chunk is done."""
    try:
        done, problems = read_done(open_store(path), path)
    except InputError:
        return False
    return done.all() and not problems


def ensure_database(model, wall: str = "roller", settings=None, step: float = 1.0, *,
                    build: bool = True, root: Path | None = None, workers: int = 2,
                    scheduler: str | None = None, progress: bool = True, simulate=None,
                    warm_case=None) -> Path:
    """Path of a complete database for the arguments, building it into the cache if needed
    (``warm_case``: see :func:`~hipstab.database.build.build_database`).

    Raises
    ------
    InputError
        ``build=False`` and the database is missing or unfinished (the message names
        the ``hipstab db build`` command), or the cached store is damaged.
    """
    settings = default_settings() if settings is None else settings
    ident = cache_identity(model, wall, settings, step, simulate=simulate)
    root = root or cache_dir()
    path = root / f"{_prefix(model, wall, step)}{digest(ident)}.zarr"
    command = build_command(model, wall, settings, step, path)
    force = False
    if path.exists() and is_complete(path):
        diff = stored_difference(path, ident)
        if diff is None:
            return path
        key, have, want = diff
        if not build:
            raise InputError(f"cached database built by other code ({key} = {have}, this code "
                             f"has {want}); rebuild it with: {command} --force",
                             file=str(path), field=key)
        force = True
        if progress:
            print(f"hipstab: {path}: built by other code ({key} = {have}, this code has "
                  f"{want}): rebuilding", file=sys.stderr)
    elif not build:
        stale = _stale_entries(model, wall, step, ident, root) if root.is_dir() else []
        if stale:
            other, (key, have, want) = stale[0]
            raise InputError(f"the cached database {other.name} was built by other code "
                             f"({key} = {have}, this code has {want}); build one for this "
                             f"code with: {command}", file=str(path), field=key)
        state = "unfinished" if path.exists() else "missing"
        raise InputError(f"ingrowth database {state}; build it with: {command}",
                         file=str(path), field="database")
    options = dict(wall=wall, settings=settings, step=step, workers=workers,
                   scheduler=scheduler, progress=progress, simulate=simulate, warm_case=warm_case)
    with build_lock(path, progress):
        if is_complete(path) and stored_difference(path, ident) is None:
            return path  # built by another process while this one waited for the lock
        try:
            build_database(model, path, force=force, **options)
        except InputError as exc:
            if exc.field not in ("code_fingerprint", "simulate"):
                raise
            # an unfinished cache entry started by other code: ours to restart from scratch
            build_database(model, path, force=True, **options)
    return path


@contextlib.contextmanager
def build_lock(path: Path, progress: bool = True) -> Iterator[None]:
    """Hold ``<path>.lock`` (waiting for another process that builds ``path``): two runs,
    processes or dask workers that need the same missing database build it once.

    Raises
    ------
    InputError
        The cache directory cannot be written (a read-only cache holds only complete
        databases, which are used without this lock).
    """
    lock = LockFile(path.with_name(path.name + ".lock"), timeout=0)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            lock.acquire()
        except LockTimeout:
            if progress:
                print(f"hipstab: {path.name}: another process is building it; waiting",
                      file=sys.stderr)
            lock.timeout = None
            lock.acquire()
    except OSError as exc:
        raise InputError(f"cannot build the database here: {exc.strerror} (set HIPSTAB_CACHE "
                         f"to a writable directory, or build it with 'hipstab db build')",
                         file=str(path.parent), field="database") from None
    try:
        yield
    finally:
        lock.release()
