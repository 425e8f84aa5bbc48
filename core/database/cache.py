"""Databases built on demand into a cache directory, named by a hash of their identity.

The directory is ``$HIPSTAB_CACHE`` if set, else ``~/.cache/hipstab/db``. A case run that
needs a database calls :func:`ensure_database`; with ``build=False`` (``--no-build``) a
missing or unfinished one is an :class:`InputError` that names the command to build it.
"""

from __future__ import annotations

import os
import shlex
from pathlib import Path

import attrs

from hipstab.core.database.build import CHUNK_SIGMA_Y, build_database, default_settings
from hipstab.core.database.grid import StressGrid, TimeGrid
from hipstab.core.database.identity import digest, identity
from hipstab.core.database.store import open_store, read_done
from hipstab.core.errors import InputError


def cache_dir() -> Path:
    """Where cached databases live."""
    env = os.environ.get("HIPSTAB_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "hipstab" / "db"


def database_path(model, wall: str, settings, step: float = 1.0,
                  times: TimeGrid = TimeGrid(), root: Path | None = None) -> Path:
    """The cache path of the database for this model, wall, settings and grid step."""
    grid = StressGrid(step=step)
    ident = identity(model, wall, settings, grid, times, min(CHUNK_SIGMA_Y, grid.n))
    step_txt = f"{grid.step:g}".replace(".", "p")
    return (root or cache_dir()) / f"{model.name}-{wall}-{step_txt}MPa-{digest(ident)}.zarr"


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
                    scheduler: str | None = None, progress: bool = True, simulate=None) -> Path:
    """Path of a complete database for the arguments, building it into the cache if needed.

    Raises
    ------
    InputError
        ``build=False`` and the database is missing or unfinished (the message names
        the ``hipstab db build`` command), or the cached store is damaged.
    """
    settings = default_settings() if settings is None else settings
    path = database_path(model, wall, settings, step, root=root)
    if path.exists() and is_complete(path):
        return path
    if not build:
        state = "unfinished" if path.exists() else "missing"
        raise InputError(f"ingrowth database {state}; build it with: "
                         f"{build_command(model, wall, settings, step, path)}",
                         file=str(path), field="database")
    path.parent.mkdir(parents=True, exist_ok=True)
    options = dict(wall=wall, settings=settings, step=step, workers=workers,
                   scheduler=scheduler, progress=progress, simulate=simulate)
    try:
        build_database(model, path, **options)
    except InputError as exc:
        if exc.field != "code_fingerprint":
            raise
        # an unfinished cache entry started by other code: ours to restart from scratch
        build_database(model, path, force=True, **options)
    return path
